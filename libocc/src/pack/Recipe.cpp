#include "occ/pack/Recipe.hpp"

#include <algorithm>
#include <set>

#include "occ/core/Error.hpp"
#include "occ/fusion/FusionConfig.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::pack {

const char* ToString(VariantKind kind) {
    switch (kind) {
        case VariantKind::kRefined:
            return "refined";
        case VariantKind::kAsymmetric:
            return "asymmetric";
        case VariantKind::kTrailing:
            return "trailing";
    }
    return "?";
}

std::vector<std::string> Recipe::SequencesOf(const VariantSpec& v) const {
    std::vector<std::string> out;
    for (const std::string& split : v.splits) {
        const std::vector<std::string>& s = split == "train" ? train : valid;
        out.insert(out.end(), s.begin(), s.end());
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

const VariantSpec& Recipe::Variant(const std::string& n) const {
    for (const VariantSpec& v : variants) {
        if (v.name == n) return v;
    }
    std::string names;
    for (const VariantSpec& v : variants) names += (names.empty() ? "" : ", ") + v.name;
    Fail("recipe ", Label(), " has no variant '", n, "' (it has ", names, ")");
}

namespace {

// node as T; "FILE: missing key 'KEY'" when absent (KEY is dotted: grid.origin).
template <typename T>
T As(const YAML::Node& node, const std::string& file, const std::string& key) {
    if (!node) Fail(file, ": missing key '", key, "'");
    return yaml::As<T>(node, {file, ""}, key);
}

void OnlyKeys(const YAML::Node& node, const std::set<std::string>& allowed, const std::string& file,
              const std::string& section) {
    yaml::OnlyKeys(node, allowed, {file, section});
}

std::vector<std::string> Sequences(const YAML::Node& node, const std::string& file,
                                   const std::string& key) {
    std::vector<std::string> out;
    for (const int s : As<std::vector<int>>(node, file, key)) {
        if (s < 0 || s > 99) Fail(file, ": ", key, ": sequence ", s, " is not 0..99");
        out.push_back(io::NormalizeSequence(std::to_string(s)));
    }
    return out;
}

}  // namespace

Recipe LoadRecipe(const std::filesystem::path& path) {
    const std::string file = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    OnlyKeys(root,
             {"name", "version", "seed", "grid", "splits", "refine", "compression", "variants"},
             file, "");
    Recipe r;
    r.source = file;
    r.name = As<std::string>(root["name"], file, "name");
    io::CheckPathComponent(r.name, file + ": name");
    r.version = As<int>(root["version"], file, "version");
    r.seed = As<std::uint64_t>(root["seed"], file, "seed");
    const YAML::Node grid = root["grid"];
    OnlyKeys(grid, {"origin", "voxel_size", "dims"}, file, "grid");
    const auto origin = As<std::vector<float>>(grid["origin"], file, "grid.origin");
    if (origin.size() != 3) Fail(file, ": grid.origin needs 3 values");
    r.grid.origin = {origin[0], origin[1], origin[2]};
    r.grid.voxel_size = As<float>(grid["voxel_size"], file, "grid.voxel_size");
    r.grid.dims = As<std::array<int, 3>>(grid["dims"], file, "grid.dims");
    r.grid.Validate();
    const YAML::Node splits = root["splits"];
    OnlyKeys(splits, {"train", "valid"}, file, "splits");
    r.train = Sequences(splits["train"], file, "splits.train");
    r.valid = Sequences(splits["valid"], file, "splits.valid");
    if (const YAML::Node refine = root["refine"]) {
        OnlyKeys(refine, {"mode", "fill", "margin", "mask_scans"}, file, "refine");
        r.refine = labels::RefineConfig::Defaults(
            labels::ParseRefineMode(As<std::string>(refine["mode"], file, "refine.mode")));
        if (refine["fill"]) {
            const int fill = As<int>(refine["fill"], file, "refine.fill");
            if (fill != 0 && fill != 255) Fail(file, ": refine.fill must be 0 or 255");
            r.refine.fill_ignore = fill == 255;
        }
        if (refine["margin"]) r.refine.margin = As<int>(refine["margin"], file, "refine.margin");
        if (refine["mask_scans"])
            r.refine.mask_scans = As<int>(refine["mask_scans"], file, "refine.mask_scans");
    }
    if (const YAML::Node c = root["compression"]) {
        OnlyKeys(c, {"zstd_level"}, file, "compression");
        r.zstd_level = As<int>(c["zstd_level"], file, "compression.zstd_level");
        if (r.zstd_level < 1 || r.zstd_level > 19)
            Fail(file, ": compression.zstd_level must be 1..19");
    }
    std::set<std::string> names;
    for (const YAML::Node& v : As<YAML::Node>(root["variants"], file, "variants")) {
        OnlyKeys(v, {"name", "kind", "rate", "preset", "splits"}, file, "variants");
        VariantSpec s;
        s.name = As<std::string>(v["name"], file, "variants.name");
        io::CheckPathComponent(s.name, file + ": variants.name");
        const std::string where = "variants." + s.name;
        if (!names.insert(s.name).second) Fail(file, ": variant '", s.name, "' is listed twice");
        const std::string kind = As<std::string>(v["kind"], file, where + ".kind");
        if (kind == "refined") {
            s.kind = VariantKind::kRefined;
        } else if (kind == "asymmetric") {
            s.kind = VariantKind::kAsymmetric;
            s.rate = As<double>(v["rate"], file, where + ".rate");
            if (!(s.rate >= 0.0 && s.rate <= 1.0))
                Fail(file, ": ", where, ".rate must be in [0, 1]");
        } else if (kind == "trailing") {
            s.kind = VariantKind::kTrailing;
            s.preset = As<std::string>(v["preset"], file, where + ".preset");
            fusion::TrailingPreset(s.preset);  // throws for unknown presets
        } else {
            Fail(file, ": ", where, ".kind '", kind, "' is not refined | asymmetric | trailing");
        }
        s.splits = As<std::vector<std::string>>(v["splits"], file, where + ".splits");
        for (const std::string& sp : s.splits) {
            if (sp != "train" && sp != "valid")
                Fail(file, ": ", where, ".splits: '", sp, "' is not train | valid");
        }
        r.variants.push_back(s);
    }
    if (r.variants.empty()) Fail(file, ": no variants");
    return r;
}

}  // namespace occ::pack
