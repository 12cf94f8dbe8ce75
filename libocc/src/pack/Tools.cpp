#include "occ/pack/Tools.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "common/GridJson.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::pack {

namespace fs = std::filesystem;

VerifyReport VerifyPack(const fs::path& dir, int threads) {
    VerifyReport report;
    Manifest m;
    try {
        m = Pack::Open(dir, false).GetManifest();
    } catch (const Error& e) {
        report.problems.push_back({"manifest.json", e.what()});
        return report;
    }
    struct Item {
        const FrameEntry* entry;
        std::string problem;
    };
    std::vector<Item> items;
    std::set<std::string> listed = {"manifest.json", "build.json", "source-fingerprint.json"};
    for (const std::string& p : ManifestProblems(m))
        report.problems.push_back({"manifest.json", p});
    for (const VariantEntry& v : m.variants)
        for (const auto& [seq, frames] : v.frames)
            for (const FrameEntry& f : frames) {
                items.push_back({&f, {}});
                listed.insert(f.file);
            }
    const GridSpec& grid = m.recipe.grid;
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, items.size(), [&](std::size_t i) {
            Item& it = items[i];
            const FrameEntry& e = *it.entry;
            const fs::path path = dir / e.file;
            std::error_code ec;
            if (!fs::exists(path, ec)) {
                it.problem = "missing";
                return;
            }
            const std::vector<std::uint8_t> bytes = io::ReadBytes(path);
            if (bytes.size() != e.bytes) {
                it.problem = Str(bytes.size(), " bytes, the manifest says ", e.bytes,
                                 bytes.size() < e.bytes ? " (truncated)" : "");
                return;
            }
            if (Sha256::Hex(bytes.data(), bytes.size()) != e.sha256) {
                it.problem = "SHA-256 differs from the manifest (corrupted)";
                return;
            }
            try {
                const PackFrame f = DecodeFrame(bytes, grid, e.file);
                if (ContentHash(f) != e.content_sha256)
                    it.problem = "content hash differs from the manifest";
                else if (CountClasses(f.labels) != e.counts)
                    it.problem = "class counts differ from the manifest";
            } catch (const Error& ex) {
                it.problem = ex.what();
            }
        });
    });
    for (const Item& it : items) {
        if (!it.problem.empty()) report.problems.push_back({it.entry->file, it.problem});
        report.bytes += it.entry->bytes;
    }
    report.frames_checked = static_cast<int>(items.size());
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
        if (e.is_directory()) continue;
        const std::string rel = fs::relative(e.path(), dir).generic_string();
        if (rel.rfind("journal/", 0) == 0) continue;  // the build's own record (Builder.cpp)
        if (listed.count(rel) == 0)
            report.problems.push_back({rel, "extra file: not in the manifest"});
    }
    std::sort(report.problems.begin(), report.problems.end(),
              [](const VerifyProblem& a, const VerifyProblem& b) { return a.file < b.file; });
    return report;
}

namespace {

// --dataset DIR gives each frame's .bin and .occluded: DIR must be the dataset the pack was built
// from (each sequence's recorded identity) and hold both files of every frame exported.
void CheckExportDataset(const Pack& pack, const VariantEntry& v, const std::set<std::string>& want,
                        const fs::path& root) {
    std::error_code ec;
    if (!fs::is_directory(root / "sequences", ec))
        Fail(root.string(),
             ": not a SemanticKITTI root (no sequences/); --dataset gives the "
             "voxels' .bin and .occluded");
    for (const auto& [seq, frames] : v.frames) {
        if (!want.empty() && want.count(seq) == 0) continue;
        const fs::path dir = root / "sequences" / seq;
        const auto recorded = pack.GetManifest().sequence_ids.find(seq);
        if (recorded != pack.GetManifest().sequence_ids.end()) {
            const io::KittiSequence s = io::KittiSequence::Open(dir);
            if (s.Identity() != recorded->second)
                Fail(dir.string(), ": not the sequence the pack was built from (", s.Identity(),
                     "; the pack records ", recorded->second, ")");
        }
        for (const FrameEntry& e : frames) {
            for (const char* ext : {".bin", ".occluded"}) {
                const fs::path src = dir / "voxels" / (io::FrameName(e.frame) + ext);
                if (!fs::is_regular_file(src, ec))
                    Fail(io::ShortPath(src, 4),
                         ": missing (--dataset copies every exported frame's "
                         ".bin and .occluded)");
            }
        }
    }
}

}  // namespace

ExportLayout ParseExportLayout(const std::string& name) {
    if (name == "semantickitti") return ExportLayout::kSemanticKitti;
    if (name == "scpnet") return ExportLayout::kScpnet;
    Fail("export layout '", name, "': expected semantickitti or scpnet");
}

int ExportSemanticKitti(const Pack& pack, const std::string& variant, const fs::path& out,
                        const ClassTable& classes, const fs::path& dataset_root,
                        const std::vector<std::string>& sequences, bool force,
                        ExportLayout layout) {
    // SCPNet's LUT sends raw 1 ("outlier", learning_map 0) to 255; raw 0 stays empty.
    const std::uint16_t ignored_raw = layout == ExportLayout::kScpnet ? 1 : 0;
    const VariantEntry& v = pack.GetManifest().Variant(variant);
    const GridSpec& grid = pack.Grid();
    std::set<std::string> want;
    for (const std::string& s : sequences) want.insert(io::NormalizeSequence(s));
    // Every sequence's voxels/ is checked before the first file, and staged: the export appears
    // when all of it is written (io/OutputDir).
    io::CheckOutsideInputs(out, {pack.Dir(), dataset_root});
    if (!dataset_root.empty()) CheckExportDataset(pack, v, want, dataset_root);
    std::vector<std::pair<std::string, std::unique_ptr<io::StagedOutput>>> staged;
    for (const auto& entry : v.frames) {
        const std::string& seq = entry.first;
        if (!want.empty() && want.count(seq) == 0) continue;
        staged.emplace_back(seq, std::make_unique<io::StagedOutput>(
                                     out / "sequences" / seq / "voxels", io::ExportOutput(),
                                     std::vector<fs::path>{pack.Dir(), dataset_root}, force));
    }
    int frames = 0;
    try {
        for (const auto& [seq, stage] : staged) {
            const fs::path dir = stage->Dir();
            std::vector<int> numbers;
            for (const FrameEntry& e : v.frames.at(seq)) {
                const PackFrame f = pack.ReadFrame(variant, seq, e.frame);
                std::vector<std::uint16_t> raw(f.labels.size());
                std::vector<std::uint8_t> invalid(f.labels.size());
                for (std::size_t i = 0; i < raw.size(); ++i) {
                    const bool ignored = f.labels[i] == ClassTable::kIgnore;
                    raw[i] = ignored ? ignored_raw : classes.RawOfTrain(f.labels[i]);
                    invalid[i] = ignored || f.invalid[i] != 0 ? 1 : 0;
                }
                const std::string name = io::FrameName(e.frame);
                io::WriteVoxelLabels(dir / (name + ".label"), raw, grid);
                io::WriteVoxelBits(dir / (name + ".invalid"), invalid, grid);
                if (!dataset_root.empty()) {
                    for (const char* ext : {".bin", ".occluded"}) {
                        const fs::path src =
                            dataset_root / "sequences" / seq / "voxels" / (name + ext);
                        io::WriteAtomic(dir / (name + ext), io::ReadBytes(src));
                    }
                }
                numbers.push_back(e.frame);
                ++frames;
            }
            const nlohmann::json info = {
                {"exported_from", pack.GetManifest().pack_id},
                {"variant", variant},
                {"layout", layout == ExportLayout::kScpnet ? "scpnet" : "semantickitti"},
                {"frames", numbers},
                {"grid", detail::GridToJson(grid)}};
            io::WriteAtomic(dir / "export.json", info.dump(2) + "\n");
        }
        if (frames == 0)
            Fail("pack export: no frames of variant ", variant, " in the sequences asked for");
        for (const auto& entry : staged) entry.second->Commit();
    } catch (const Error& e) {
        std::string message = e.what();
        for (const auto& entry : staged) message = entry.second->Public(message);
        throw Error(message);
    }
    return frames;
}

namespace {

// The transitions a:va -> b:vb summed over `frames` (sequence, frame), read in parallel.
TransitionCounts CountFrames(const Pack& a, const std::string& va, const Pack& b,
                             const std::string& vb,
                             const std::vector<std::pair<std::string, int>>& frames, int threads) {
    TransitionCounts total{};
    std::mutex mutex;
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t i) {
            const PackFrame fa = a.ReadFrame(va, frames[i].first, frames[i].second);
            const PackFrame fb = b.ReadFrame(vb, frames[i].first, frames[i].second);
            TransitionCounts local{};
            CountTransitions(fa.labels, fb.labels, local);
            std::lock_guard<std::mutex> lock(mutex);
            for (std::size_t x = 0; x < kCountSlots; ++x)
                for (std::size_t y = 0; y < kCountSlots; ++y) total[x][y] += local[x][y];
        });
    });
    return total;
}

}  // namespace

std::map<std::string, TransitionCounts> VariantTransitions(const Pack& pack,
                                                           const std::string& variant, int threads,
                                                           bool* computed) {
    const Manifest& m = pack.GetManifest();
    const VariantEntry& v = m.Variant(variant);
    if (!IsNoisy(v.spec))
        Fail("pack ", m.pack_id, ": ", variant, " is the clean side, not a noisy variant");
    if (computed != nullptr) *computed = v.transitions.empty();
    if (!v.transitions.empty()) return v.transitions;
    std::string refined;
    for (const VariantEntry& e : m.variants)
        if (e.spec.kind == VariantKind::kRefined) refined = e.spec.name;
    if (refined.empty())
        Fail("pack ", m.pack_id, ": no refined variant to compare ", variant, " with");
    std::map<std::string, std::vector<std::pair<std::string, int>>> by_split;
    for (const auto& [seq, list] : v.frames)
        for (const FrameEntry& f : list)
            by_split[SplitOf(m.recipe, seq)].emplace_back(seq, f.frame);
    std::map<std::string, TransitionCounts> out;
    for (const auto& [split, frames] : by_split)
        out[split] = CountFrames(pack, refined, pack, variant, frames, threads);
    return out;
}

Transition DiffVariants(const Pack& a, const std::string& va, const Pack& b, const std::string& vb,
                        int threads) {
    if (a.Grid() != b.Grid()) Fail("pack diff: the packs have different grids");
    const VariantEntry& ea = a.GetManifest().Variant(va);
    const VariantEntry& eb = b.GetManifest().Variant(vb);
    std::vector<std::pair<std::string, int>> common;
    Transition t;
    std::set<std::pair<std::string, int>> in_b;
    for (const auto& [seq, list] : eb.frames) {
        for (const FrameEntry& f : list) in_b.insert({seq, f.frame});
    }
    for (const auto& [seq, list] : ea.frames) {
        for (const FrameEntry& f : list) {
            if (in_b.erase({seq, f.frame}) != 0)
                common.emplace_back(seq, f.frame);
            else
                ++t.only_a;
        }
    }
    t.only_b = static_cast<int>(in_b.size());
    if (common.empty()) Fail("pack diff: ", va, " and ", vb, " have no frame in common");
    t.counts = CountFrames(a, va, b, vb, common, threads);
    t.frames = static_cast<int>(common.size());
    return t;
}

std::pair<fs::path, std::string> ParseVariantRef(const std::string& text) {
    const auto colon = text.rfind(':');
    if (colon != std::string::npos && colon > 0)
        return {text.substr(0, colon), text.substr(colon + 1)};
    fs::path p = fs::path(text).lexically_normal();
    if (p.has_filename() == false) p = p.parent_path();
    if (IsPack(p.parent_path())) return {p.parent_path(), p.filename().string()};
    Fail("'", text,
         "': expected PACK_DIR:VARIANT or PACK_DIR/VARIANT (a variant directory of a pack)");
}

}  // namespace occ::pack
