#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/eval/GroundTruth.hpp"
#include "occ/labels/Noise.hpp"
#include "occ/pack/FrameFile.hpp"
#include "occ/pack/Recipe.hpp"

namespace occ::pack {

namespace fs = std::filesystem;

/// One frame file of a variant, as the manifest records it.
struct FrameEntry {
    int frame = 0;
    std::string file;            ///< relative to the pack: "asym-50/00/000000.occ"
    std::uint64_t bytes = 0;     ///< file size
    std::string sha256;          ///< of the file
    std::string content_sha256;  ///< of the decompressed content (see ContentHash)
    ClassCounts counts{};        ///< voxels per train id (index 20: 255)
    labels::NoiseStats noise;    ///< asymmetric variants: flips against the refined frame
    /// Noisy variants (asymmetric, trailing): refined -> this frame's voxel transitions, while a
    /// build assembles its manifest (not written per frame; see VariantEntry::transitions).
    std::shared_ptr<const TransitionCounts> transitions;
};

struct VariantEntry {
    VariantSpec spec;
    std::map<std::string, std::vector<FrameEntry>> frames;  ///< sequence -> frames, sorted
    ClassCounts counts{};
    labels::NoiseStats noise;
    /// Noisy variants: the realised refined -> noisy transitions per split ("train", "valid") of
    /// the sequences the variant has, summed over their frames. Empty for the refined variant and
    /// in packs built before transitions were recorded.
    std::map<std::string, TransitionCounts> transitions;
    std::uint64_t bytes = 0;
    std::size_t NumFrames() const;
};

/// A pack's manifest.json (docs/pack-format.md).
struct Manifest {
    int format_version = kFormatVersion;
    std::string pack_id;
    Recipe recipe;
    std::string tool;
    std::string source_fingerprint;  ///< SHA-256 over the inputs read (see SourceFingerprint)
    std::uint64_t source_files = 0;
    std::uint64_t source_bytes = 0;
    std::string class_table;  ///< SHA-256 of the class table file
    /// Each built sequence's identity (io::KittiSequence::Identity: scans and poses.txt's
    /// SHA-256), so that a dataset given later (export --dataset) is known to be the same. Empty
    /// in packs written before it was recorded.
    std::map<std::string, std::string> sequence_ids;
    std::vector<VariantEntry> variants;

    const VariantEntry& Variant(const std::string& name) const;
};

/// Whether a variant's labels are noisy (asymmetric or trailing), with transitions recorded.
bool IsNoisy(const VariantSpec& v);

/// The split ("train" or "valid") a sequence belongs to in `recipe`.
std::string SplitOf(const Recipe& recipe, const std::string& sequence);

/// A split's transitions as the manifest records them (JSON text): "matrix" (20 x 20, clean rows,
/// noisy columns, over the voxels evaluated on both sides), "clean_only" and "noisy_only" (per
/// class, the voxels ignored on the other side), "both_ignored".
std::string TransitionJsonText(const TransitionCounts& t);

/// The recipe as the manifest records it, as compact JSON (keys sorted): what the pack id hashes.
std::string RecipeJsonText(const Recipe& recipe);

/// What disagrees within a manifest: a variant's totals with its frames, a split's transitions
/// with the class counts of its frames (and of the refined frames). Empty when consistent.
std::vector<std::string> ManifestProblems(const Manifest& m);

/// The manifest as JSON text, and back. FromJson throws occ::Error naming `what`.
std::string ManifestJson(const Manifest& m);
Manifest ParseManifest(const std::string& text, const std::string& what);

/// An opened pack: its manifest and its frames.
class Pack {
  public:
    /// Reads DIR/manifest.json; throws occ::Error when it is missing or malformed. With
    /// `check_totals` (every reader but `pack verify`), also when its totals or transitions
    /// disagree with its frames' counts.
    static Pack Open(const fs::path& dir, bool check_totals = true);
    const fs::path& Dir() const { return dir_; }
    const Manifest& GetManifest() const { return manifest_; }
    const GridSpec& Grid() const { return manifest_.recipe.grid; }
    /// Reads and decodes a frame, checking its content hash against the manifest.
    PackFrame ReadFrame(const std::string& variant, const std::string& sequence, int frame) const;
    const FrameEntry& Entry(const std::string& variant, const std::string& sequence,
                            int frame) const;

  private:
    fs::path dir_;
    Manifest manifest_;
};

/// A pack variant as evaluation ground truth (default: the refined labels): the frames of
/// `sequences`, target = the pack's train ids (255 not evaluated).
std::unique_ptr<eval::GroundTruth> OpenPackGroundTruth(const fs::path& dir,
                                                       const std::vector<std::string>& sequences,
                                                       const std::string& variant = "refined");

/// True if DIR holds a pack (a manifest.json that says so).
bool IsPack(const fs::path& dir);

/// What a manifest records of a class table: "built-in", or the SHA-256 of its file.
std::string ClassTableId(const ClassTable& classes);
/// Throws occ::Error("PACK: built with class table X, --classes gives Y ...") when `classes` is not
/// the table the pack was built with (train ids would be read under another mapping).
void CheckClassTable(const Pack& pack, const ClassTable& classes);

}  // namespace occ::pack
