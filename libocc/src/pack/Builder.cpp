#include "occ/pack/Builder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Noise.hpp"
#include "occ/labels/Refiner.hpp"
#include "occ/labels/TrainIds.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::pack {

namespace fs = std::filesystem;
using nlohmann::json;

std::pair<int, int> ParseShard(const std::string& text) {
    const auto slash = text.find('/');
    int i = -1, n = 0;
    try {
        if (slash == std::string::npos) throw std::invalid_argument("no slash");
        std::size_t used = 0;
        i = std::stoi(text.substr(0, slash), &used);
        if (used != slash) throw std::invalid_argument("junk");
        n = std::stoi(text.substr(slash + 1), &used);
        if (used != text.size() - slash - 1) throw std::invalid_argument("junk");
    } catch (const std::exception&) {
        Fail("--shard '", text, "': expected I/N, e.g. 0/4");
    }
    if (n < 1 || i < 0 || i >= n) Fail("--shard ", text, ": need 0 <= I < N");
    return {i, n};
}

namespace {

std::string HashFile(const fs::path& path) {
    const std::vector<std::uint8_t> bytes = io::ReadBytes(path);
    return Sha256::Hex(bytes.data(), bytes.size());
}

std::int64_t MtimeNs(const fs::path& p) {
    return static_cast<std::int64_t>(fs::last_write_time(p).time_since_epoch().count());
}

// The build journal: one line "FILE SHA256" per frame file, appended right after the file is
// renamed into place, one journal per process (shards may share OUT). A reused file must have the
// bytes its line records; a file without a line (a build killed between the two) is built again.
class Journal {
  public:
    explicit Journal(const fs::path& out_dir) : dir_(out_dir / "journal") {
        io::MakeDirectories(dir_);
        path_ = dir_ / (io::ProcessTag() + ".log");
    }
    std::map<std::string, std::string> Load() const {
        std::map<std::string, std::string> lines;
        std::error_code ec;
        for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec)) {
            if (e.path().extension() != ".log") continue;
            const std::string text = io::ReadText(e.path());
            std::size_t at = 0;
            while (at < text.size()) {
                const std::size_t end = text.find('\n', at);
                if (end == std::string::npos) break;  // a line cut by a kill is not a record
                const std::string line = text.substr(at, end - at);
                at = end + 1;
                const auto space = line.rfind(' ');
                if (space == std::string::npos || line.size() - space - 1 != 64) continue;
                lines[line.substr(0, space)] = line.substr(space + 1);
            }
        }
        return lines;
    }
    void Append(const std::string& rel, const std::string& sha256) {
        const std::string line = rel + " " + sha256 + "\n";
        std::lock_guard<std::mutex> lock(mutex_);
        const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd < 0) Fail(path_.string(), ": cannot write (", std::strerror(errno), ")");
        const ::ssize_t n = ::write(fd, line.data(), line.size());
        ::close(fd);
        if (n != static_cast<::ssize_t>(line.size()))
            Fail(path_.string(), ": write failed (disk full?)");
    }

  private:
    fs::path dir_, path_;
    std::mutex mutex_;
};

// The names `pack build` writes at the top of OUT: its records and the variants' directories.
bool IsBuildOwned(const fs::path& out_dir, const std::string& name) {
    static const std::set<std::string> records = {"build.json", "manifest.json",
                                                  "source-fingerprint.json", "journal"};
    if (records.count(name) != 0 || io::ParseTempName(name)) return true;
    std::error_code ec;
    if (!fs::is_directory(out_dir / name, ec)) return false;
    // A variant: SEQ/NNNNNN.occ only.
    for (auto it = fs::recursive_directory_iterator(out_dir / name, ec);
         it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const std::string n = it->path().filename().string();
        const bool ok = it.depth() == 0 ? it->is_directory() && n.size() == 2
                                        : io::ParseTempName(n) ||
                                              (it->path().extension() == ".occ" && n.size() == 10);
        if (!ok) return false;
    }
    return true;
}

// OUT before a build: not the dataset, and empty or a build's own (the same build resumes; another
// one is replaced only with --force: then true). A build killed before build.json was written has
// left only names a build writes, and is taken up again.
bool CheckBuildOutput(const fs::path& root, const fs::path& out_dir, const std::string& guard_text,
                      bool force) {
    io::CheckOutsideInputs(out_dir, {root});
    std::error_code ec;
    if (!fs::exists(out_dir, ec)) return false;
    if (!fs::is_directory(out_dir, ec)) Fail(out_dir.string(), ": exists and is not a directory");
    const fs::path guard = out_dir / "build.json";
    const bool has_guard = fs::exists(guard, ec);
    for (const fs::directory_entry& e : fs::directory_iterator(out_dir)) {
        if (IsBuildOwned(out_dir, e.path().filename().string())) continue;
        if (!has_guard)
            Fail(out_dir.string(),
                 ": not empty and not written by occnl pack build (no build.json); choose a new or "
                 "empty directory");
        Fail(io::ShortPath(e.path(), 2),
             ": not written by occnl pack build; a pack directory holds only the build's own "
             "files (move this one away)");
    }
    if (!has_guard || guard_text.empty() || io::ReadText(guard) == guard_text) return false;
    if (!force)
        Fail(out_dir.string(), ": holds a build of another recipe, source or class table (",
             io::ReadText(guard).substr(0, 60),
             "...); --force replaces it, or choose a new directory");
    return true;  // --force: replaced whole once the new build is complete
}

// --force over another build: the new pack is built beside OUT, under a name of its pack id (so
// that shards and a resumed build find it), and exchanged with OUT when it is complete. Until then
// OUT is the earlier pack, whole.
fs::path RebuildDir(const fs::path& out_dir, const std::string& pack_id) {
    fs::path out = fs::absolute(out_dir).lexically_normal();
    if (out.filename().empty()) out = out.parent_path();
    return out.parent_path() / ("." + out.filename().string() + ".occnl-rebuild-" + pack_id);
}

// One atomic step (renameat2 RENAME_EXCHANGE): OUT becomes the new pack and the rebuild directory
// the earlier one, which is then removed. Shards that finish together exchange once: the lock and
// the guard re-read under it decide. Where the file system cannot exchange, two renames.
void ExchangeRebuilt(const fs::path& staging, const fs::path& out_dir,
                     const std::string& guard_text) {
    const int fd = ::open(staging.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) Fail(staging.string(), ": cannot open (", std::strerror(errno), ")");
    ::flock(fd, LOCK_EX);
    std::error_code ec;
    if (io::ReadText(out_dir / "build.json") != guard_text) {
        if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, out_dir.c_str(), RENAME_EXCHANGE) !=
            0) {
            const int err = errno;
            if (err != EINVAL && err != ENOSYS) {
                ::close(fd);
                Fail(out_dir.string(), ": cannot put the rebuilt pack in place (",
                     std::strerror(err), "); it is complete in ", staging.string());
            }
            const fs::path old = staging.string() + "-earlier";
            fs::rename(out_dir, old);
            fs::rename(staging, out_dir);
            fs::rename(old, staging);
        }
    }
    ::close(fd);
    if (fs::exists(staging / "build.json", ec) &&
        io::ReadText(staging / "build.json") != guard_text)
        fs::remove_all(staging, ec);  // the earlier pack, the build's own files only
}

}  // namespace

SourceFingerprint FingerprintSources(const fs::path& root,
                                     const std::vector<std::string>& sequences,
                                     const fs::path& cache_file, int threads) {
    std::vector<std::string> files;  // relative to root
    for (const std::string& seq : sequences) {
        const fs::path dir = root / "sequences" / seq;
        for (const char* name : {"calib.txt", "poses.txt", "times.txt"}) {
            std::error_code ec;
            if (fs::exists(dir / name, ec)) files.push_back("sequences/" + seq + "/" + name);
        }
        for (const char* sub : {"velodyne", "labels", "voxels"}) {
            std::error_code ec;
            if (!fs::is_directory(dir / sub, ec)) continue;
            for (const fs::directory_entry& e : fs::directory_iterator(dir / sub)) {
                const std::string ext = e.path().extension().string();
                const bool wanted = std::string(sub) == "voxels"
                                        ? (ext == ".label" || ext == ".invalid")
                                        : (ext == ".bin" || ext == ".label");
                if (wanted && e.is_regular_file())
                    files.push_back("sequences/" + seq + "/" + sub + "/" +
                                    e.path().filename().string());
            }
        }
    }
    std::sort(files.begin(), files.end());
    json cache = json::object();
    std::error_code ec;
    if (fs::exists(cache_file, ec)) {
        try {
            cache = json::parse(io::ReadText(cache_file));
        } catch (const json::exception&) {
            cache = json::object();  // a damaged cache is only a cache
        }
    }
    struct Entry {
        std::uint64_t size = 0;
        std::int64_t mtime = 0;
        std::string sha256;
    };
    std::vector<Entry> entries(files.size());
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, files.size(), [&](std::size_t i) {
            const fs::path p = root / files[i];
            Entry& e = entries[i];
            e.size = fs::file_size(p);
            e.mtime = MtimeNs(p);
            const auto it = cache.find(files[i]);
            if (it != cache.end() && it->value("size", std::uint64_t{0}) == e.size &&
                it->value("mtime_ns", std::int64_t{0}) == e.mtime) {
                e.sha256 = it->value("sha256", std::string());
            }
            if (e.sha256.size() != 64) e.sha256 = HashFile(p);
        });
    });
    Sha256 all;
    SourceFingerprint fp;
    json out = json::object();
    for (std::size_t i = 0; i < files.size(); ++i) {
        const std::string line =
            files[i] + " " + std::to_string(entries[i].size) + " " + entries[i].sha256 + "\n";
        all.Update(line.data(), line.size());
        fp.bytes += entries[i].size;
        out[files[i]] = {{"size", entries[i].size},
                         {"mtime_ns", entries[i].mtime},
                         {"sha256", entries[i].sha256}};
    }
    fp.files = files.size();
    fp.sha256 = all.HexDigest();
    fp.cache_text = out.dump() + "\n";
    return fp;
}

namespace {

// Train ids of a voxel frame (shared/spec/protocol.md).
PackFrame ToTrain(const VoxelFrame& v, const ClassTable& classes) {
    PackFrame f;
    f.labels = labels::TrainIds(v.labels, v.invalid, classes);
    f.invalid = v.invalid;
    return f;
}

struct Unit {
    std::string sequence;
    int frame = 0;
};

// Everything a build needs about one sequence.
struct SequenceData {
    io::KittiSequence seq;
    fs::path voxels;
    std::vector<int> frames;
    std::vector<Eigen::Matrix4f> scpnet_poses;  // read once, for a recipe refining with scpnet
};

std::string RelFile(const VariantSpec& v, const std::string& seq, int frame) {
    return v.name + "/" + seq + "/" + io::FrameName(frame) + ".occ";
}

// What this run knows about a frame file it wrote.
FrameEntry EntryOf(const std::vector<std::uint8_t>& bytes, const PackFrame& f, int frame,
                   const std::string& rel) {
    FrameEntry e;
    e.frame = frame;
    e.file = rel;
    e.bytes = bytes.size();
    e.sha256 = Sha256::Hex(bytes.data(), bytes.size());
    e.content_sha256 = ContentHash(f);
    e.counts = CountClasses(f.labels);
    return e;
}

labels::NoiseStats Flips(const PackFrame& clean, const PackFrame& noisy);

// What a noisy variant's frame records against its clean (refined) frame: the voxel transitions,
// and for an asymmetric variant the flips.
void NoiseAgainstClean(const VariantSpec& v, const PackFrame& clean, const PackFrame& noisy,
                       FrameEntry& e) {
    auto t = std::make_shared<TransitionCounts>();
    CountTransitions(clean.labels, noisy.labels, *t);
    e.transitions = std::move(t);
    if (v.kind == VariantKind::kAsymmetric) e.noise = Flips(clean, noisy);
}

labels::NoiseStats Flips(const PackFrame& clean, const PackFrame& noisy) {
    labels::NoiseStats s;
    for (std::size_t v = 0; v < clean.labels.size(); ++v) {
        const std::uint8_t c = clean.labels[v];
        if (c == ClassTable::kIgnore) continue;
        const bool changed = noisy.labels[v] != c;
        if (c == 0) {
            ++s.empty;
            s.empty_flipped += changed ? 1 : 0;
        } else {
            ++s.occupied;
            s.occupied_flipped += changed ? 1 : 0;
            s.to_empty += changed && noisy.labels[v] == 0 ? 1 : 0;
        }
    }
    return s;
}

// Phase 1. The recipe restricted to what is asked for: it is what the manifest records.
// Noisy variants bring the refined one along: noise is applied to the refined labels, and every
// noisy variant's realised rates and transitions are measured against them.
Recipe RestrictRecipe(const Recipe& full, const BuildOptions& opt) {
    Recipe recipe = full;
    if (!opt.variants.empty()) {
        std::set<std::string> want(opt.variants.begin(), opt.variants.end());
        bool noisy = false;
        for (const std::string& v : opt.variants)  // Variant() throws for unknown names
            noisy = noisy || IsNoisy(full.Variant(v));
        for (const VariantSpec& v : full.variants) {
            if (noisy && v.kind == VariantKind::kRefined) want.insert(v.name);
        }
        recipe.variants.clear();
        for (const VariantSpec& v : full.variants) {
            if (want.count(v.name) != 0) recipe.variants.push_back(v);
        }
    }
    if (!opt.sequences.empty()) {
        std::set<std::string> want;
        for (const std::string& s : opt.sequences) want.insert(io::NormalizeSequence(s));
        const auto keep = [&](std::vector<std::string>& list) {
            list.erase(std::remove_if(list.begin(), list.end(),
                                      [&](const std::string& s) { return want.count(s) == 0; }),
                       list.end());
        };
        keep(recipe.train);
        keep(recipe.valid);
    }
    const VariantSpec* refined = nullptr;
    for (const VariantSpec& v : recipe.variants)
        if (v.kind == VariantKind::kRefined) refined = &v;
    for (const VariantSpec& v : recipe.variants) {
        if (!IsNoisy(v)) continue;
        if (refined == nullptr)
            Fail(recipe.source, ": ", v.name,
                 " needs a refined variant in the recipe (its clean side)");
        for (const std::string& split : v.splits)
            if (std::find(refined->splits.begin(), refined->splits.end(), split) ==
                refined->splits.end())
                Fail(recipe.source, ": ", v.name, " is built for the ", split, " split, but ",
                     refined->name, " (its clean side) is not");
    }
    return recipe;
}

std::set<std::string> SequencesToBuild(const Recipe& recipe) {
    std::set<std::string> names;
    for (const VariantSpec& v : recipe.variants) {
        for (const std::string& s : recipe.SequencesOf(v)) names.insert(s);
    }
    if (names.empty()) Fail("pack build: no sequence to build (check --sequences and --variants)");
    return names;
}

// Phase 2. One sequence, opened and checked before any work.
SequenceData OpenSequence(const fs::path& root, const Recipe& recipe, const std::string& s,
                          bool allow_shifted_voxels) {
    const fs::path dir = root / "sequences" / s;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
        Fail(dir.string(), ": missing; the recipe ", recipe.Label(), " builds sequence ", s,
             " (--sequences limits the build to the sequences you have)");
    }
    SequenceData d{io::KittiSequence::Open(dir), dir / "voxels", {}, {}};
    if (!fs::is_directory(d.voxels, ec)) {
        Fail(d.voxels.string(),
             ": missing; packs are built from the dataset's voxel labels "
             "(make them with `occnl voxelize ",
             dir.string(), " OUT` and move OUT to ", d.voxels.string(), ")");
    }
    if (!d.seq.HasLabels())
        Fail(io::ShortPath(dir / "labels", 2),
             ": missing; refinement and trailing need point labels");
    io::CheckVoxelsOfSequence(d.voxels, d.seq);  // voxels voxelized from another sequence
    const GridSpec g = io::GridOfVoxelDir(d.voxels);
    if (g != recipe.grid)
        Fail(d.voxels.string(), ": grid ", g.Describe(), " is not the recipe's ",
             recipe.grid.Describe());
    d.frames = io::ListFrames(d.voxels, ".label");
    if (recipe.refine.mode == labels::RefineMode::kScpnet)
        d.scpnet_poses = labels::ScpnetPoses(d.seq);
    if (d.frames.empty()) Fail(d.voxels.string(), ": no voxel frames");
    for (const int f : d.frames) {
        if (f >= d.seq.NumScans())
            Fail(io::ShortPath(d.voxels / (io::FrameName(f) + ".label")), ": frame ", f,
                 " but the sequence has ", d.seq.NumScans(), " scans");
    }
    fusion::RefuseShiftedVoxels(d.seq, d.voxels, allow_shifted_voxels);
    return d;
}

// Phase 3. The manifest's identity: the pack id from the recipe as recorded, the source and the
// class table.
Manifest StartManifest(const Recipe& recipe, const SourceFingerprint& fp,
                       const ClassTable& classes) {
    Manifest manifest;
    manifest.recipe = recipe;
    manifest.tool = ToolString("occnl");
    manifest.source_fingerprint = fp.sha256;
    manifest.source_files = fp.files;
    manifest.source_bytes = fp.bytes;
    manifest.class_table = ClassTableId(classes);
    const std::string key = RecipeJsonText(recipe) + "\n" + fp.sha256 + "\n" + manifest.class_table;
    manifest.pack_id = recipe.Label() + "-" + Sha256::Hex(key.data(), key.size()).substr(0, 12);
    return manifest;
}

// A resumed build must be the same build: build.json records the pack id and the source. Another
// build in OUT is replaced only with --force, by a build beside it (RebuildDir). Returns the
// directory this build writes.
fs::path GuardBuild(const fs::path& root, const fs::path& out_dir, const Manifest& manifest,
                    bool force) {
    const fs::path guard = out_dir / "build.json";
    const std::string guard_text =
        json{{"pack_id", manifest.pack_id}, {"source", manifest.source_fingerprint}}.dump() + "\n";
    const fs::path staging = RebuildDir(out_dir, manifest.pack_id);
    std::error_code ec;
    if (fs::exists(guard, ec) && CheckBuildOutput(root, out_dir, guard_text, force)) {
        io::MakeDirectories(staging);
        if (!fs::exists(staging / "build.json", ec)) {
            io::WriteAtomic(staging / "build.json", guard_text);
        } else if (io::ReadText(staging / "build.json") != guard_text) {
            Fail(staging.string(), ": holds another build; move it away");
        }
        return staging;
    }
    if (!fs::exists(guard, ec)) io::WriteAtomic(guard, guard_text);
    // Killed between the exchange and the removal of the earlier pack: that is what is left.
    if (fs::exists(out_dir / "manifest.json", ec) && fs::exists(staging / "build.json", ec) &&
        io::ReadText(staging / "build.json") != guard_text)
        fs::remove_all(staging, ec);
    return out_dir;
}

// Phase 4. Work units: every frame of every sequence, this shard's share.
std::vector<Unit> ShardUnits(const std::map<std::string, SequenceData>& data,
                             const BuildOptions& opt) {
    std::vector<Unit> units;
    std::size_t u = 0;
    for (const auto& [s, d] : data) {
        for (const int f : d.frames) {
            if (static_cast<int>(u++ % static_cast<std::size_t>(opt.shard_count)) ==
                opt.shard_index)
                units.push_back({s, f});
        }
    }
    return units;
}

// The fusion settings of the trailing presets other than mild (mild is the dataset's voxels/).
struct TrailingPresets {
    std::map<std::string, fusion::FusionConfig> configs;
    int max_past = 0;
};

TrailingPresets PresetsOf(const Recipe& recipe) {
    TrailingPresets p;
    for (const VariantSpec& v : recipe.variants) {
        if (v.kind != VariantKind::kTrailing || v.preset == "mild") continue;
        fusion::FusionConfig base;
        base.grid = recipe.grid;
        p.configs[v.preset] = fusion::TrailingPreset(v.preset, base);
        p.max_past = std::max(p.max_past, p.configs[v.preset].past);
    }
    return p;
}

// What every frame of a build shares.
struct BuildContext {
    fs::path out_dir;
    const Recipe& recipe;
    const ClassTable& classes;
    const TrailingPresets& presets;
    Journal& journal;
    const std::map<std::string, std::string>& journaled;  // at the start of this run

    // A frame file is complete when it exists and `lines` (by default the journal lines at the
    // start of this run) has its line.
    bool Complete(const std::string& rel,
                  const std::map<std::string, std::string>* lines = nullptr) const {
        return fs::exists(out_dir / rel) && (lines ? *lines : journaled).count(rel) != 0;
    }
};

// Phase 5. The variants of one frame of one sequence, each made from what it needs: the dataset's
// voxels (mild), the refined labels (refined, asymmetric) or a fused window (moderate, severe).
// Intermediate results are made once per frame and shared by the variants that use them.
class FrameBuilder {
  public:
    FrameBuilder(const BuildContext& ctx, const SequenceData& d, fusion::ScanStore& store,
                 const std::string& seq_name, int frame)
        : ctx_(ctx), d_(d), store_(store), seq_name_(seq_name), frame_(frame) {
        const std::string name = io::FrameName(frame);
        mild_ = io::ReadVoxelFrame(d.voxels, name, ctx.recipe.grid, {"bin", "occluded"});
        io::CheckVoxelLabels(mild_.labels, ctx.classes, d.voxels / (name + ".label"),
                             ctx.recipe.grid);
    }

    void Build(const VariantSpec& v) {
        switch (v.kind) {
            case VariantKind::kRefined:
                Emit(v, Refined());
                break;
            case VariantKind::kAsymmetric:
                Emit(v, Asymmetric(v));
                break;
            case VariantKind::kTrailing:
                Emit(v, Trailing(v));
                break;
        }
    }

    std::map<std::string, FrameEntry>& Made() { return made_; }

  private:
    const PackFrame& Refined() {
        if (refined_) return *refined_;
        const Recipe& recipe = ctx_.recipe;
        VoxelFrame r = mild_;
        if (recipe.refine.mode == labels::RefineMode::kScpnet) {
            // SCPNet's own points: raw scans, no filter (labels/Scpnet.hpp).
            labels::RefineScpnet(r, d_.seq, frame_, recipe.grid, ctx_.classes, recipe.refine,
                                 d_.scpnet_poses);
        } else {
            std::vector<std::shared_ptr<const fusion::FilteredScan>> held;
            std::vector<const fusion::FilteredScan*> scans;
            std::vector<Eigen::Matrix4f> transforms;
            const int last = std::min(d_.seq.NumScans() - 1, frame_ + recipe.refine.mask_scans);
            for (int t = frame_; t <= last; ++t) {
                held.push_back(store_.Get(t));
                scans.push_back(held.back().get());
                transforms.push_back(fusion::AnchorTransform(d_.seq.Pose(frame_), d_.seq.Pose(t)));
            }
            labels::Refine(r, scans, transforms, recipe.grid, ctx_.classes, recipe.refine);
        }
        refined_ = ToTrain(r, ctx_.classes);
        return *refined_;
    }

    PackFrame Asymmetric(const VariantSpec& v) {
        PackFrame noisy = Refined();
        labels::ApplyAsymmetricNoise(noisy.labels.data(), noisy.labels.size(), v.rate,
                                     ctx_.recipe.seed, std::stoi(seq_name_), frame_);
        return noisy;
    }

    PackFrame Trailing(const VariantSpec& v) {
        if (v.preset == "mild") return ToTrain(mild_, ctx_.classes);
        const fusion::FusionConfig& c = ctx_.presets.configs.at(v.preset);
        // Moderate and severe share one fusion: severe is its dilation.
        const std::pair<int, int> key{c.past, c.future};
        if (fused_.count(key) == 0) {
            fusion::FusionConfig undilated = c;
            undilated.dilate = 0;
            std::optional<fusion::FrameResult> r =
                fusion::VoxelizeFrame(d_.seq, store_, frame_, undilated, ctx_.classes);
            if (!r) {
                Fail(io::ShortPath(d_.voxels / (io::FrameName(frame_) + ".label")), ": the ",
                     v.preset,
                     " window has no labelled future point, so the official rule skips this "
                     "frame; the dataset's voxels/ should not have it");
            }
            fused_[key] = std::move(r->voxels);
        }
        VoxelFrame vf = fused_.at(key);
        fusion::DilateFrame(vf, ctx_.recipe.grid, ctx_.classes, c.dilate);
        return ToTrain(vf, ctx_.classes);
    }

    // Writes the frame file atomically, then its journal line.
    void Emit(const VariantSpec& v, const PackFrame& f) {
        const std::string rel = RelFile(v, seq_name_, frame_);
        const std::vector<std::uint8_t> bytes =
            EncodeFrame(f, ctx_.recipe.grid, ctx_.recipe.zstd_level);
        io::WriteAtomic(ctx_.out_dir / rel, bytes);
        FrameEntry& e = made_[rel] = EntryOf(bytes, f, frame_, rel);
        ctx_.journal.Append(rel, e.sha256);
        if (IsNoisy(v)) NoiseAgainstClean(v, Refined(), f, e);
    }

    const BuildContext& ctx_;
    const SequenceData& d_;
    fusion::ScanStore& store_;
    const std::string& seq_name_;
    const int frame_;
    VoxelFrame mild_;
    std::optional<PackFrame> refined_;
    std::map<std::pair<int, int>, VoxelFrame> fused_;  // (past, future) -> frame
    std::map<std::string, FrameEntry> made_;           // relative file -> entry
};

// Phase 6. Manifest assembly, once every frame file of every variant exists and is journaled.
// Files from earlier runs or other shards are verified against their journal lines, then decoded,
// hashed and counted.
std::vector<VariantEntry> AssembleVariants(const BuildContext& ctx,
                                           const std::map<std::string, SequenceData>& data,
                                           const std::map<std::string, FrameEntry>& written,
                                           const std::map<std::string, std::string>& journal,
                                           tbb::task_arena& arena) {
    const Recipe& recipe = ctx.recipe;
    struct Slot {
        const VariantSpec* variant;
        std::string sequence;
        int frame;
        FrameEntry entry;
    };
    std::vector<Slot> slots;
    const VariantSpec* refined_spec = nullptr;
    for (const VariantSpec& v : recipe.variants) {
        if (v.kind == VariantKind::kRefined) refined_spec = &v;
        for (const std::string& s : recipe.SequencesOf(v)) {
            for (const int f : data.at(s).frames) slots.push_back({&v, s, f, {}});
        }
    }
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, slots.size(), [&](std::size_t i) {
            Slot& s = slots[i];
            const std::string rel = RelFile(*s.variant, s.sequence, s.frame);
            const auto it = written.find(rel);
            if (it != written.end()) {
                s.entry = it->second;
                return;
            }
            const std::vector<std::uint8_t> bytes = io::ReadBytes(ctx.out_dir / rel);
            const std::string& recorded = journal.at(rel);
            if (Sha256::Hex(bytes.data(), bytes.size()) != recorded)
                Fail((ctx.out_dir / rel).string(),
                     ": not the bytes this build wrote there (journal sha256 ",
                     recorded.substr(0, 16),
                     "...); the pack directory was changed: remove the file and build again");
            const PackFrame f = DecodeFrame(bytes, recipe.grid, rel);
            s.entry = EntryOf(bytes, f, s.frame, rel);
            if (IsNoisy(*s.variant)) {
                const std::string clean = RelFile(*refined_spec, s.sequence, s.frame);
                NoiseAgainstClean(
                    *s.variant, DecodeFrame(io::ReadBytes(ctx.out_dir / clean), recipe.grid, clean),
                    f, s.entry);
            }
        });
    });
    std::vector<VariantEntry> variants;
    for (const VariantSpec& v : recipe.variants) {
        VariantEntry e;
        e.spec = v;
        for (const Slot& s : slots) {
            if (s.variant != &v) continue;
            e.frames[s.sequence].push_back(s.entry);
            for (std::size_t c = 0; c < static_cast<std::size_t>(kCountSlots); ++c)
                e.counts[c] += s.entry.counts[c];
            e.noise.Merge(s.entry.noise);
            if (s.entry.transitions) {
                TransitionCounts& t = e.transitions[SplitOf(recipe, s.sequence)];
                for (std::size_t a = 0; a < static_cast<std::size_t>(kCountSlots); ++a)
                    for (std::size_t b = 0; b < static_cast<std::size_t>(kCountSlots); ++b)
                        t[a][b] += (*s.entry.transitions)[a][b];
            }
            e.bytes += s.entry.bytes;
        }
        variants.push_back(std::move(e));
    }
    return variants;
}

bool EveryFrameComplete(const BuildContext& ctx, const std::map<std::string, SequenceData>& data,
                        const std::map<std::string, std::string>& journal) {
    for (const VariantSpec& v : ctx.recipe.variants) {
        for (const std::string& s : ctx.recipe.SequencesOf(v)) {
            for (const int f : data.at(s).frames) {
                const std::string rel = RelFile(v, s, f);
                if (!ctx.Complete(rel, &journal)) return false;
            }
        }
    }
    return true;
}

// The variants a sequence is built for.
std::vector<const VariantSpec*> VariantsOf(const Recipe& recipe, const std::string& seq_name) {
    std::vector<const VariantSpec*> variants;
    for (const VariantSpec& v : recipe.variants) {
        const std::vector<std::string> seqs = recipe.SequencesOf(v);
        if (std::find(seqs.begin(), seqs.end(), seq_name) != seqs.end()) variants.push_back(&v);
    }
    return variants;
}

}  // namespace

BuildSummary BuildPack(const fs::path& root, const fs::path& out_dir, const Recipe& full_recipe,
                       const ClassTable& classes, const BuildOptions& opt) {
    const Stopwatch clock;
    BuildSummary sum;
    const Recipe recipe = RestrictRecipe(full_recipe, opt);
    const std::set<std::string> seq_names = SequencesToBuild(recipe);
    std::map<std::string, SequenceData> data;
    for (const std::string& s : seq_names)
        data.emplace(s, OpenSequence(root, recipe, s, opt.allow_shifted_voxels));

    // Before anything is written: an OUT that is not this command's own is refused.
    CheckBuildOutput(root, out_dir, "", opt.force);
    io::MakeDirectories(out_dir);
    const Stopwatch fingerprint_clock;
    const fs::path cache_file = out_dir / "source-fingerprint.json";
    const SourceFingerprint fp =
        FingerprintSources(root, std::vector<std::string>(seq_names.begin(), seq_names.end()),
                           cache_file, opt.threads);
    sum.fingerprint_seconds = fingerprint_clock.Seconds();
    Manifest manifest = StartManifest(recipe, fp, classes);
    for (const auto& [s, d] : data) manifest.sequence_ids[s] = d.seq.Identity();
    const fs::path build_dir = GuardBuild(root, out_dir, manifest, opt.force);
    // The cache goes where this build writes (never into an earlier pack that --force replaces).
    io::WriteAtomic(build_dir / "source-fingerprint.json", fp.cache_text);
    if (opt.prepare_only) {
        sum.seconds = clock.Seconds();
        return sum;
    }
    Journal journal(build_dir);
    const std::map<std::string, std::string> journaled = journal.Load();

    const std::vector<Unit> units = ShardUnits(data, opt);
    sum.units = static_cast<int>(units.size());
    for (const VariantSpec& v : recipe.variants) {
        for (const std::string& s : recipe.SequencesOf(v))
            fs::create_directories(build_dir / v.name / s);
    }
    // A killed build may leave the temporary files of its atomic writes: never finished, so gone.
    // (Several shards may share OUT_DIR: only files of processes that no longer run are removed,
    // and only names of OccNL's temporary pattern.)
    io::RemoveStaleTemps(build_dir, {}, true);

    const TrailingPresets presets = PresetsOf(recipe);
    const BuildContext ctx{build_dir, recipe, classes, presets, journal, journaled};
    std::map<std::string, FrameEntry> written;  // relative file -> entry, for files made now
    std::mutex mutex;
    int done = 0;
    tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
    for (const auto& [seq_name, d] : data) {
        std::vector<int> frames;
        for (const Unit& u : units) {
            if (u.sequence == seq_name) frames.push_back(u.frame);
        }
        if (frames.empty()) continue;
        fusion::FusionConfig filters;
        filters.grid = recipe.grid;
        fusion::ScanStore store(
            d.seq, presets.configs.empty() ? filters : presets.configs.begin()->second);
        const std::vector<const VariantSpec*> variants = VariantsOf(recipe, seq_name);
        arena.execute([&] {
            fusion::ForEachFrameInBatches(
                store, frames, presets.max_past, arena.max_concurrency(), [&](std::size_t m) {
                    const int frame = frames[m];
                    std::vector<const VariantSpec*> todo;
                    for (const VariantSpec* v : variants) {
                        if (!ctx.Complete(RelFile(*v, seq_name, frame))) todo.push_back(v);
                    }
                    std::map<std::string, FrameEntry> made;
                    if (!todo.empty()) {
                        FrameBuilder builder(ctx, d, store, seq_name, frame);
                        for (const VariantSpec* v : todo) builder.Build(*v);
                        made = std::move(builder.Made());
                    }
                    std::lock_guard<std::mutex> lock(mutex);
                    for (auto& [rel, e] : made) written[rel] = std::move(e);
                    sum.built += static_cast<int>(todo.size());
                    sum.reused += static_cast<int>(variants.size() - todo.size());
                    ++done;
                    if (opt.on_progress)
                        opt.on_progress(done, sum.units, seq_name + "/" + io::FrameName(frame));
                });
        });
    }

    const std::map<std::string, std::string> journal_now = journal.Load();
    if (EveryFrameComplete(ctx, data, journal_now)) {
        manifest.variants = AssembleVariants(ctx, data, written, journal_now, arena);
        io::WriteAtomic(build_dir / "manifest.json", ManifestJson(manifest));
        if (build_dir != out_dir)
            ExchangeRebuilt(build_dir, out_dir, io::ReadText(build_dir / "build.json"));
        sum.pack_id = manifest.pack_id;
        sum.complete = true;
    }  // else another shard has work left
    sum.seconds = clock.Seconds();
    return sum;
}

}  // namespace occ::pack
