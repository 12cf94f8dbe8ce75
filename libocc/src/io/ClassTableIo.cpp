#include "occ/io/ClassTableIo.hpp"

#include <set>

#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::io {

namespace {

template <typename T>
T As(const YAML::Node& node, const std::string& where) {
    try {
        return node.as<T>();
    } catch (const YAML::Exception&) {
        Fail(where, ": ill-typed value '", YAML::Dump(node), "'");
    }
}

YAML::Node Required(const YAML::Node& root, const char* key, const std::string& file) {
    const YAML::Node node = root[key];
    if (!node || !node.IsMap()) Fail(file, ": missing mapping '", key, "'");
    return node;
}

}  // namespace

ClassTable LoadClassTable(const std::filesystem::path& path) {
    const std::string file = path.string();
    const YAML::Node root = yaml::LoadFile(file);
    const YAML::Node labels = Required(root, "labels", file);
    const YAML::Node colors = Required(root, "color_map", file);
    const YAML::Node learning_map = Required(root, "learning_map", file);
    const YAML::Node learning_inv = Required(root, "learning_map_inv", file);
    const YAML::Node learning_ignore = Required(root, "learning_ignore", file);

    std::set<int> moving;
    const bool explicit_moving = static_cast<bool>(root["moving"]);
    if (explicit_moving) {
        for (const YAML::Node& id : root["moving"]) moving.insert(As<int>(id, file + ": moving"));
    }

    ClassTableData data;
    for (const auto& entry : labels) {
        const int raw = As<int>(entry.first, file + ": labels key");
        if (raw < 0 || raw > 65535) Fail(file, ": labels: raw id ", raw, " is outside 0..65535");
        const std::string where = Str(file, ": raw id ", raw);
        RawClass c;
        c.raw = static_cast<std::uint16_t>(raw);
        c.name = As<std::string>(entry.second, where + " name");
        const YAML::Node bgr = colors[raw];
        if (!bgr || !bgr.IsSequence() || bgr.size() != 3)
            Fail(where, ": color_map needs [b, g, r]");
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const int value = As<int>(bgr[ch], where + " colour");
            if (value < 0 || value > 255) Fail(where, ": colour value ", value, " outside 0..255");
            c.rgb[2 - ch] = static_cast<std::uint8_t>(value);  // the file stores BGR
        }
        const YAML::Node train = learning_map[raw];
        if (!train) Fail(where, ": not in learning_map");
        const int t = As<int>(train, where + " learning_map");
        if (t < 0 || t >= ClassTable::kNumTrain)
            Fail(where, ": learning_map value ", t, " outside 0..19");
        c.train = static_cast<std::uint8_t>(t);
        c.moving = explicit_moving ? moving.count(raw) != 0 : c.name.rfind("moving-", 0) == 0;
        data.raw_classes.push_back(c);
    }
    for (int t = 0; t < ClassTable::kNumTrain; ++t) {
        const YAML::Node inv = learning_inv[t];
        if (!inv) Fail(file, ": learning_map_inv has no entry for train id ", t);
        data.train_to_raw.push_back(
            static_cast<std::uint16_t>(As<int>(inv, Str(file, ": learning_map_inv ", t))));
        const YAML::Node ignore = learning_ignore[t];
        if (!ignore) Fail(file, ": learning_ignore has no entry for train id ", t);
        data.train_ignored.push_back(As<bool>(ignore, Str(file, ": learning_ignore ", t)));
    }
    if (const YAML::Node names = root["train_names"]) {
        for (const YAML::Node& name : names)
            data.train_names.push_back(As<std::string>(name, file + ": train_names"));
    }
    return ClassTable(std::move(data), file);
}

std::map<std::uint16_t, double> LoadContentShares(const std::filesystem::path& path) {
    const std::string file = path.string();
    const YAML::Node content = yaml::LoadFile(file)["content"];
    std::map<std::uint16_t, double> out;
    if (!content) return out;
    if (!content.IsMap()) Fail(file, ": content: expected a mapping of raw id to share");
    for (const auto& e : content) {
        const int raw = As<int>(e.first, file + ": content key");
        const double share = As<double>(e.second, file + ": content." + std::to_string(raw));
        if (raw < 0 || raw > 65535 || !(share >= 0.0 && share <= 1.0))
            Fail(file, ": content.", raw, ": expected a raw id and a share in [0, 1]");
        out[static_cast<std::uint16_t>(raw)] = share;
    }
    return out;
}

const std::map<std::uint16_t, double>& DefaultContentShares() {
    static const std::map<std::uint16_t, double> shares =
        LoadContentShares(DataFile("semantic-kitti.yaml"));
    return shares;
}

const ClassTable& DefaultClassTable() {
    static const ClassTable table = LoadClassTable(DataFile("semantic-kitti.yaml"));
    return table;
}

}  // namespace occ::io
