#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/labels/Refiner.hpp"

namespace occ::pack {

/// What a pack variant holds (docs/pack-format.md).
enum class VariantKind {
    kRefined,     ///< the released-style (mild) labels with the trails of moving objects removed
    kAsymmetric,  ///< occupancy-asymmetric noise at `rate` on the refined labels
    kTrailing     ///< the labels of a trailing preset (mild = the dataset's voxels/ as released)
};

struct VariantSpec {
    std::string name;  ///< directory name, e.g. "asym-50"
    VariantKind kind = VariantKind::kRefined;
    double rate = 0.0;                ///< kAsymmetric: eta
    std::string preset;               ///< kTrailing: mild | moderate | severe
    std::vector<std::string> splits;  ///< "train", "valid": which sequences get this variant
};

/// A pack recipe (benchmark/packs/*.yaml): everything that decides a pack's bytes.
struct Recipe {
    std::string name;
    int version = 1;
    std::uint64_t seed = 0;
    GridSpec grid;
    std::vector<std::string> train;  ///< sequences, two digits ("00")
    std::vector<std::string> valid;
    labels::RefineConfig refine;
    int zstd_level = 3;
    std::vector<VariantSpec> variants;
    std::string source;  ///< the file it came from

    /// The sequences of a variant, sorted.
    std::vector<std::string> SequencesOf(const VariantSpec& v) const;
    const VariantSpec& Variant(const std::string& name) const;
    /// "occnl-v1".
    std::string Label() const { return name + "-v" + std::to_string(version); }
};

/// Parses a recipe; throws occ::Error naming the file and key on unknown keys, missing or
/// ill-typed values, duplicate variant names, rates outside [0, 1] or unknown presets.
Recipe LoadRecipe(const std::filesystem::path& path);

const char* ToString(VariantKind kind);

}  // namespace occ::pack
