#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::pack {

struct VerifyProblem {
    std::string file;  ///< relative to the pack
    std::string what;
};

struct VerifyReport {
    std::vector<VerifyProblem> problems;
    int frames_checked = 0;
    std::uint64_t bytes = 0;
};

/// Checks a pack against its manifest: every listed frame file exists with its size and SHA-256,
/// decodes (header, zstd checksum, label values) to its content hash and class counts; variant
/// totals agree with their frames; no file is there that the manifest does not list (leftover
/// temporary files included). Never throws for a damaged pack: every problem is reported.
VerifyReport VerifyPack(const std::filesystem::path& dir, int threads = 0);

/// How ignored voxels (train id 255) are written by ExportSemanticKitti.
enum class ExportLayout {
    /// raw 0 with the .invalid bit set: for loaders that read .invalid and set its voxels to 255
    /// (LMSCNet, MonoScene, ProtoOcc, the official evaluator); a loader that reads only .label
    /// sees them as empty.
    kSemanticKitti,
    /// raw 1 ("outlier") with the .invalid bit set: SCPNet's loader reads only .label, through
    /// the completion LUT (raw ids that learning_map sends to 0, but raw 0, become 255), so the
    /// voxels stay ignored there too; the other loaders read them as before (the same LUT).
    kScpnet,
};

/// "semantickitti" | "scpnet"; throws occ::Error naming the choices otherwise.
ExportLayout ParseExportLayout(const std::string& name);

/// Writes a variant in SemanticKITTI's voxel layout, OUT/sequences/XX/voxels/NNNNNN.label (raw
/// uint16 ids, learning_map_inv of the train ids) and .invalid, so the data loaders of LMSCNet,
/// MonoScene or ProtoOcc read it unchanged. Voxels with train id 255 are written as `layout`
/// says, always with the invalid bit set. With `dataset_root`, the
/// input occupancy (.bin) and .occluded of each frame are copied from the dataset's voxels/.
/// Each OUT/sequences/XX/voxels/ is written all at once (io::StagedOutput, record export.json);
/// one that exists is refused unless it is an earlier export and `force`. Returns the frames
/// written.
int ExportSemanticKitti(const Pack& pack, const std::string& variant,
                        const std::filesystem::path& out, const ClassTable& classes,
                        const std::filesystem::path& dataset_root = {},
                        const std::vector<std::string>& sequences = {}, bool force = false,
                        ExportLayout layout = ExportLayout::kSemanticKitti);

/// Voxel transitions between two variants over their common frames: counts[a][b], slots 0..19 and
/// 20 (= 255).
struct Transition {
    TransitionCounts counts{};
    int frames = 0;
    int only_a = 0;  ///< frames in a but not b
    int only_b = 0;
};
Transition DiffVariants(const Pack& a, const std::string& variant_a, const Pack& b,
                        const std::string& variant_b, int threads = 0);

/// A noisy variant's refined -> variant transitions per split (VariantEntry::transitions): the
/// manifest's, or, for a pack built before they were recorded, counted from its frames (then
/// `*computed` is set). Throws for a variant that is not noisy.
std::map<std::string, TransitionCounts> VariantTransitions(const Pack& pack,
                                                           const std::string& variant,
                                                           int threads = 0,
                                                           bool* computed = nullptr);

/// "PACK:VARIANT" or PACK/VARIANT (a variant directory inside a pack) -> (pack dir, variant).
std::pair<std::filesystem::path, std::string> ParseVariantRef(const std::string& text);

}  // namespace occ::pack
