#include "occ/pack/Pack.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "common/GridJson.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::pack {

using nlohmann::json;

bool IsNoisy(const VariantSpec& v) { return v.kind != VariantKind::kRefined; }

std::string SplitOf(const Recipe& recipe, const std::string& sequence) {
    if (std::find(recipe.train.begin(), recipe.train.end(), sequence) != recipe.train.end())
        return "train";
    if (std::find(recipe.valid.begin(), recipe.valid.end(), sequence) != recipe.valid.end())
        return "valid";
    Fail("sequence ", sequence, " is in neither split of recipe ", recipe.Label());
}

std::size_t VariantEntry::NumFrames() const {
    std::size_t n = 0;
    for (const auto& [seq, f] : frames) n += f.size();
    return n;
}

const VariantEntry& Manifest::Variant(const std::string& name) const {
    for (const VariantEntry& v : variants) {
        if (v.spec.name == name) return v;
    }
    std::string names;
    for (const VariantEntry& v : variants) names += (names.empty() ? "" : ", ") + v.spec.name;
    Fail("pack ", pack_id, " has no variant '", name, "' (it has ", names, ")");
}

namespace {

json NoiseJson(const labels::NoiseStats& s) {
    return {{"occupied", s.occupied},
            {"occupied_flipped", s.occupied_flipped},
            {"empty", s.empty},
            {"empty_flipped", s.empty_flipped},
            {"to_empty", s.to_empty}};
}

// A split's transitions: the 20 x 20 clean -> noisy matrix over the voxels evaluated on both
// sides, and what was ignored on one side (docs/pack-format.md "Transitions").
json TransitionJson(const TransitionCounts& t) {
    constexpr std::size_t kIgnored = kCountSlots - 1;
    json matrix = json::array(), clean_only = json::array(), noisy_only = json::array();
    for (std::size_t a = 0; a < kIgnored; ++a) {
        json row = json::array();
        for (std::size_t b = 0; b < kIgnored; ++b) row.push_back(t[a][b]);
        matrix.push_back(row);
        clean_only.push_back(t[a][kIgnored]);
        noisy_only.push_back(t[kIgnored][a]);
    }
    return {{"matrix", matrix},
            {"clean_only", clean_only},
            {"noisy_only", noisy_only},
            {"both_ignored", t[kIgnored][kIgnored]}};
}

TransitionCounts TransitionFromJson(const json& j, const std::string& what) {
    constexpr std::size_t kIgnored = kCountSlots - 1;
    TransitionCounts t{};
    const json& m = j.at("matrix");
    if (m.size() != kIgnored) Fail(what, ": a transition matrix has ", m.size(), " rows, not 20");
    for (std::size_t a = 0; a < kIgnored; ++a) {
        if (m[a].size() != kIgnored)
            Fail(what, ": transition matrix row ", a, " has ", m[a].size(), " entries, not 20");
        for (std::size_t b = 0; b < kIgnored; ++b) t[a][b] = m[a][b].get<std::int64_t>();
        t[a][kIgnored] = j.at("clean_only").at(a).get<std::int64_t>();
        t[kIgnored][a] = j.at("noisy_only").at(a).get<std::int64_t>();
    }
    t[kIgnored][kIgnored] = j.at("both_ignored").get<std::int64_t>();
    return t;
}

labels::NoiseStats NoiseFromJson(const json& j) {
    labels::NoiseStats s;
    s.occupied = j.at("occupied").get<std::int64_t>();
    s.occupied_flipped = j.at("occupied_flipped").get<std::int64_t>();
    s.empty = j.at("empty").get<std::int64_t>();
    s.empty_flipped = j.at("empty_flipped").get<std::int64_t>();
    s.to_empty = j.at("to_empty").get<std::int64_t>();
    return s;
}

json RecipeJson(const Recipe& r) {
    json variants = json::array();
    for (const VariantSpec& v : r.variants) {
        json j = {{"name", v.name}, {"kind", ToString(v.kind)}, {"splits", v.splits}};
        if (v.kind == VariantKind::kAsymmetric) j["rate"] = v.rate;
        if (v.kind == VariantKind::kTrailing) j["preset"] = v.preset;
        variants.push_back(j);
    }
    return {{"name", r.name},
            {"version", r.version},
            {"seed", r.seed},
            {"grid", detail::GridToJson(r.grid)},
            {"splits", {{"train", r.train}, {"valid", r.valid}}},
            {"refine",
             {{"mode", labels::ToString(r.refine.mode)},
              {"fill", r.refine.fill_ignore ? 255 : 0},
              {"margin", r.refine.margin},
              {"mask_scans", r.refine.mask_scans}}},
            {"compression", {{"zstd_level", r.zstd_level}}},
            {"rng", labels::kNoiseRngName},
            {"variants", variants}};
}

Recipe RecipeFromJson(const json& j, const std::string& what) {
    Recipe r;
    r.source = what;
    r.name = j.at("name").get<std::string>();
    r.version = j.at("version").get<int>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.grid = detail::GridFromJson(j.at("grid"), what);
    r.train = j.at("splits").at("train").get<std::vector<std::string>>();
    r.valid = j.at("splits").at("valid").get<std::vector<std::string>>();
    const json& rf = j.at("refine");
    r.refine =
        labels::RefineConfig::Defaults(labels::ParseRefineMode(rf.at("mode").get<std::string>()));
    r.refine.fill_ignore = rf.at("fill").get<int>() == 255;
    r.refine.margin = rf.at("margin").get<int>();
    r.refine.mask_scans = rf.at("mask_scans").get<int>();
    r.zstd_level = j.at("compression").at("zstd_level").get<int>();
    if (j.at("rng").get<std::string>() != labels::kNoiseRngName)
        Fail(what, ": noise RNG '", j.at("rng").get<std::string>(), "' is not ",
             labels::kNoiseRngName);
    for (const json& v : j.at("variants")) {
        VariantSpec s;
        s.name = v.at("name").get<std::string>();
        const std::string kind = v.at("kind").get<std::string>();
        s.kind = kind == "refined"      ? VariantKind::kRefined
                 : kind == "asymmetric" ? VariantKind::kAsymmetric
                 : kind == "trailing"
                     ? VariantKind::kTrailing
                     : throw Error(Str(what, ": unknown variant kind '", kind, "'"));
        if (s.kind == VariantKind::kAsymmetric) s.rate = v.at("rate").get<double>();
        if (s.kind == VariantKind::kTrailing) s.preset = v.at("preset").get<std::string>();
        s.splits = v.at("splits").get<std::vector<std::string>>();
        r.variants.push_back(s);
    }
    return r;
}

}  // namespace

std::string RecipeJsonText(const Recipe& recipe) { return RecipeJson(recipe).dump(); }

std::string TransitionJsonText(const TransitionCounts& t) { return TransitionJson(t).dump(); }

std::string ManifestJson(const Manifest& m) {
    json variants = json::array();
    for (const VariantEntry& v : m.variants) {
        json frames = json::object();
        for (const auto& [seq, list] : v.frames) {
            json a = json::array();
            for (const FrameEntry& f : list) {
                json e = {{"frame", f.frame},
                          {"file", f.file},
                          {"bytes", f.bytes},
                          {"sha256", f.sha256},
                          {"content_sha256", f.content_sha256},
                          {"counts", f.counts}};
                if (v.spec.kind == VariantKind::kAsymmetric) e["noise"] = NoiseJson(f.noise);
                a.push_back(e);
            }
            frames[seq] = a;
        }
        json j = {{"name", v.spec.name},
                  {"frames_total", v.NumFrames()},
                  {"bytes", v.bytes},
                  {"counts", v.counts},
                  {"frames", frames}};
        if (v.spec.kind == VariantKind::kAsymmetric) {
            j["noise"] = NoiseJson(v.noise);
            j["noise"]["rate"] = v.spec.rate;
            j["noise"]["realised_occupied_rate"] = v.noise.OccupiedRate();
            j["noise"]["realised_empty_rate"] = v.noise.EmptyRate();
        }
        if (!v.transitions.empty()) {
            json t = json::object();
            for (const auto& [split, counts] : v.transitions) t[split] = TransitionJson(counts);
            j["transitions"] = t;
        }
        variants.push_back(j);
    }
    const json j = {{"format", "occnl-pack"},
                    {"format_version", m.format_version},
                    {"pack_id", m.pack_id},
                    {"tool", m.tool},
                    {"recipe", RecipeJson(m.recipe)},
                    {"recipe_file", m.recipe.source},
                    {"source",
                     {{"fingerprint", m.source_fingerprint},
                      {"files", m.source_files},
                      {"bytes", m.source_bytes}}},
                    {"class_table_sha256", m.class_table},
                    {"counts_layout", "train ids 0..19, then 255 (ignored / invalid)"},
                    {"variants", variants}};
    json out = j;
    if (!m.sequence_ids.empty()) out["sequences"] = m.sequence_ids;
    return out.dump(1) + "\n";
}

Manifest ParseManifest(const std::string& text, const std::string& what) {
    Manifest m;
    try {
        const json j = json::parse(text);
        if (j.at("format").get<std::string>() != "occnl-pack")
            Fail(what, ": not an OccNL pack manifest");
        m.format_version = j.at("format_version").get<int>();
        if (m.format_version != kFormatVersion)
            Fail(what, ": pack format version ", m.format_version, ", this tool reads ",
                 kFormatVersion);
        m.pack_id = j.at("pack_id").get<std::string>();
        m.tool = j.at("tool").get<std::string>();
        m.recipe = RecipeFromJson(j.at("recipe"), what);
        m.recipe.source = j.value("recipe_file", what);
        m.source_fingerprint = j.at("source").at("fingerprint").get<std::string>();
        m.source_files = j.at("source").at("files").get<std::uint64_t>();
        m.source_bytes = j.at("source").at("bytes").get<std::uint64_t>();
        m.class_table = j.at("class_table_sha256").get<std::string>();
        if (j.contains("sequences"))
            m.sequence_ids = j.at("sequences").get<std::map<std::string, std::string>>();
        for (const json& v : j.at("variants")) {
            VariantEntry e;
            e.spec = m.recipe.Variant(v.at("name").get<std::string>());
            e.bytes = v.at("bytes").get<std::uint64_t>();
            e.counts = v.at("counts").get<ClassCounts>();
            if (v.contains("noise")) e.noise = NoiseFromJson(v.at("noise"));
            if (v.contains("transitions"))
                for (const auto& [split, t] : v.at("transitions").items())
                    e.transitions[split] =
                        TransitionFromJson(t, what + ": " + e.spec.name + " " + split);
            for (const auto& [seq, list] : v.at("frames").items()) {
                for (const json& f : list) {
                    FrameEntry fe;
                    fe.frame = f.at("frame").get<int>();
                    fe.file = f.at("file").get<std::string>();
                    fe.bytes = f.at("bytes").get<std::uint64_t>();
                    fe.sha256 = f.at("sha256").get<std::string>();
                    fe.content_sha256 = f.at("content_sha256").get<std::string>();
                    fe.counts = f.at("counts").get<ClassCounts>();
                    if (f.contains("noise")) fe.noise = NoiseFromJson(f.at("noise"));
                    e.frames[seq].push_back(fe);
                }
            }
            m.variants.push_back(e);
        }
    } catch (const json::exception& e) {
        Fail(what, ": malformed manifest (", e.what(), ")");
    }
    return m;
}

std::vector<std::string> ManifestProblems(const Manifest& m) {
    std::vector<std::string> problems;
    // The refined frames' counts by (sequence, frame): the clean side of every transition matrix.
    std::multimap<std::pair<std::string, int>, const ClassCounts*> refined;
    for (const VariantEntry& r : m.variants)
        if (r.spec.kind == VariantKind::kRefined)
            for (const auto& [seq, frames] : r.frames)
                for (const FrameEntry& g : frames)
                    refined.emplace(std::make_pair(seq, g.frame), &g.counts);
    for (const VariantEntry& v : m.variants) {
        ClassCounts total{};
        std::uint64_t bytes = 0;
        for (const auto& [seq, frames] : v.frames) {
            for (const FrameEntry& f : frames) {
                for (std::size_t c = 0; c < total.size(); ++c) total[c] += f.counts[c];
                bytes += f.bytes;
            }
        }
        if (total != v.counts || bytes != v.bytes) {
            problems.push_back("variant " + v.spec.name + ": totals disagree with its frames");
        }
        // Transitions: per split, the columns sum to this variant's class counts and the rows to
        // the refined frames' counts (the clean side) of the same frames.
        for (const auto& [split, t] : v.transitions) {
            ClassCounts noisy{}, clean{}, rows{}, cols{};
            for (const auto& [seq, frames] : v.frames) {
                if (SplitOf(m.recipe, seq) != split) continue;
                for (const FrameEntry& f : frames) {
                    for (std::size_t c = 0; c < noisy.size(); ++c) noisy[c] += f.counts[c];
                    const auto [from, to] = refined.equal_range({seq, f.frame});
                    for (auto g = from; g != to; ++g)
                        for (std::size_t c = 0; c < clean.size(); ++c) clean[c] += (*g->second)[c];
                }
            }
            for (std::size_t a = 0; a < rows.size(); ++a)
                for (std::size_t b = 0; b < cols.size(); ++b) {
                    rows[a] += t[a][b];
                    cols[b] += t[a][b];
                }
            if (cols != noisy || rows != clean)
                problems.push_back("variant " + v.spec.name + ": the " + split +
                                   " transitions disagree with the class counts of its frames");
        }
    }
    return problems;
}

Pack Pack::Open(const fs::path& dir, bool check_totals) {
    Pack p;
    p.dir_ = dir;
    const fs::path manifest = dir / "manifest.json";
    std::error_code ec;
    if (!fs::exists(manifest, ec)) {
        Fail(dir.string(),
             ": no manifest.json (not a pack, or its build has not finished: run "
             "`occnl pack build` again to complete it)");
    }
    p.manifest_ = ParseManifest(io::ReadText(manifest), io::ShortPath(manifest, 2));
    // What every reader uses of the manifest (class weights come from its counts) agrees with
    // itself; the frames' own counts are checked as each frame is read.
    if (check_totals) {
        const std::vector<std::string> problems = ManifestProblems(p.manifest_);
        if (!problems.empty())
            Fail(io::ShortPath(manifest, 2), ": ", problems.front(),
                 " (the manifest was changed after the build; `occnl pack verify ", dir.string(),
                 "` lists every problem)");
    }
    return p;
}

const FrameEntry& Pack::Entry(const std::string& variant, const std::string& sequence,
                              int frame) const {
    const VariantEntry& v = manifest_.Variant(variant);
    const auto it = v.frames.find(sequence);
    if (it != v.frames.end()) {
        for (const FrameEntry& f : it->second) {
            if (f.frame == frame) return f;
        }
    }
    Fail("pack ", manifest_.pack_id, ": variant ", variant, " has no frame ", frame,
         " of sequence ", sequence);
}

PackFrame Pack::ReadFrame(const std::string& variant, const std::string& sequence,
                          int frame) const {
    const FrameEntry& e = Entry(variant, sequence, frame);
    const std::vector<std::uint8_t> bytes = io::ReadBytes(dir_ / e.file);
    PackFrame f = DecodeFrame(bytes, Grid(), e.file);
    if (ContentHash(f) != e.content_sha256)
        Fail(e.file, ": content hash differs from the manifest");
    if (CountClasses(f.labels) != e.counts)
        Fail(e.file,
             ": class counts differ from the manifest (the manifest was changed after the "
             "build; `occnl pack verify` lists every problem)");
    return f;
}

bool IsPack(const fs::path& dir) {
    std::error_code ec;
    return fs::exists(dir / "manifest.json", ec);
}

namespace {

class PackGroundTruth final : public eval::GroundTruth {
  public:
    PackGroundTruth(Pack pack, const std::vector<std::string>& sequences, std::string variant)
        : pack_(std::move(pack)), variant_(std::move(variant)) {
        const VariantEntry& v = pack_.GetManifest().Variant(variant_);
        for (const std::string& s : sequences) {
            const std::string seq = io::NormalizeSequence(s);
            const auto it = v.frames.find(seq);
            if (it == v.frames.end() || it->second.empty()) {
                Fail(pack_.Dir().string(), ": variant ", variant_, " has no frames of sequence ",
                     seq);
            }
            for (const FrameEntry& f : it->second) frames_.push_back({seq, f.frame});
        }
        std::sort(frames_.begin(), frames_.end());
    }
    const GridSpec& Grid() const override { return pack_.Grid(); }
    const std::vector<eval::FrameKey>& Frames() const override { return frames_; }
    void LoadTarget(const eval::FrameKey& key, eval::FrameBuffers& b) const override {
        const PackFrame f = pack_.ReadFrame(variant_, key.sequence, key.frame);
        b.target = f.labels;  // 255 = ignored or invalid: not evaluated
    }
    std::string Describe() const override {
        return "pack " + pack_.GetManifest().pack_id + " (" + variant_ + ") in " +
               pack_.Dir().string();
    }
    std::vector<int> FramesOfSequence(const std::string& sequence) const override {
        std::vector<int> out;
        const VariantEntry& v = pack_.GetManifest().Variant(variant_);
        const auto it = v.frames.find(sequence);
        if (it != v.frames.end()) {
            for (const FrameEntry& f : it->second) out.push_back(f.frame);
        }
        return out;
    }

  private:
    Pack pack_;
    std::string variant_;
    std::vector<eval::FrameKey> frames_;
};

}  // namespace

std::unique_ptr<eval::GroundTruth> OpenPackGroundTruth(const fs::path& dir,
                                                       const std::vector<std::string>& sequences,
                                                       const std::string& variant) {
    return std::make_unique<PackGroundTruth>(Pack::Open(dir), sequences, variant);
}

std::string ClassTableId(const ClassTable& classes) {
    if (classes.Source() == "built-in") return "built-in";
    const std::vector<std::uint8_t> bytes = io::ReadBytes(classes.Source());
    return Sha256::Hex(bytes.data(), bytes.size());
}

void CheckClassTable(const Pack& pack, const ClassTable& classes) {
    const std::string have = ClassTableId(classes);
    const std::string& built = pack.GetManifest().class_table;
    if (have != built)
        Fail(pack.Dir().string(), ": built with class table ", built.substr(0, 16),
             ", but the class table given (", classes.Source(), ") is ", have.substr(0, 16),
             "; pass the table the pack was built with (--classes)");
}

}  // namespace occ::pack
