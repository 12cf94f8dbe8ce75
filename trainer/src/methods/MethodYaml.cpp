#include "methods/MethodYaml.hpp"

#include <yaml-cpp/yaml.h>

#include "occ/core/Error.hpp"

namespace occ::train {

MethodConfig ReadMethodSection(const YAML::Node& node, const std::string& where) {
    MethodConfig m;
    m.name.clear();
    m.params.where = where;
    if (!node.IsMap()) Fail(where, " must be a mapping");
    for (const auto& e : node) {
        const std::string key = e.first.as<std::string>();
        const YAML::Node& v = e.second;
        if (key == "name") {
            if (!v.IsScalar()) Fail(where, ".name must be a string");
            m.name = v.as<std::string>();
        } else if (v.IsScalar()) {
            m.params.Set(key, v.as<std::string>());
        } else if (v.IsSequence()) {
            std::vector<std::string> items;
            for (const auto& i : v) {
                if (!i.IsScalar()) Fail(where, ".", key, ": expected a list of scalars");
                items.push_back(i.as<std::string>());
            }
            m.params.SetList(key, items);
        } else {
            Fail(where, ".", key, ": expected a scalar or a list");
        }
    }
    return m;
}

}  // namespace occ::train
