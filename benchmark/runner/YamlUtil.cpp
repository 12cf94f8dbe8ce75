#include "YamlUtil.hpp"

#include "occ/core/Error.hpp"

namespace occ::bench::yaml {

void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const std::string& what) {
    if (!node || !node.IsMap()) Fail(what, ": expected a mapping");
    occ::yaml::OnlyKeys(node, keys, what);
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
