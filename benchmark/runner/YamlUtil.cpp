#include "YamlUtil.hpp"

#include "occ/io/Files.hpp"

namespace occ::bench::yaml {

YAML::Node LoadText(const std::string& text, const std::string& what) {
    try {
        return YAML::Load(text);
    } catch (const YAML::Exception& e) {
        Fail(what, ": not valid YAML (", e.what(), ")");
    }
}

YAML::Node LoadFile(const std::filesystem::path& path) {
    return LoadText(io::ReadText(path), path.string());
}

void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const std::string& what) {
    if (!node || !node.IsMap()) Fail(what, ": expected a mapping");
    for (const auto& e : node) {
        const std::string k = e.first.as<std::string>();
        if (keys.count(k) == 0) {
            std::string allowed;
            for (const std::string& a : keys) allowed += (allowed.empty() ? "" : ", ") + a;
            Fail(what, ": unknown key '", k, "' (allowed: ", allowed, ")");
        }
    }
}

void Merge(YAML::Node& base, const YAML::Node& over) {
    if (!over.IsMap() || !base.IsMap()) {
        base = over;
        return;
    }
    for (const auto& e : over) {
        const std::string k = e.first.as<std::string>();
        if (base[k] && base[k].IsMap() && e.second.IsMap()) {
            YAML::Node child = base[k];
            Merge(child, e.second);
        } else {
            base[k] = YAML::Clone(e.second);
        }
    }
}

std::string Dump(const YAML::Node& node) {
    YAML::Emitter out;
    out << node;
    return std::string(out.c_str()) + "\n";
}

}  // namespace occ::bench::yaml
