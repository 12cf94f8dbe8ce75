#include "occ/io/StrictYaml.hpp"

#include "occ/io/Files.hpp"

namespace occ::yaml {

YAML::Node LoadText(const std::string& text, const std::string& what) {
    try {
        return YAML::Load(text);
    } catch (const YAML::Exception& e) {
        Fail(what, ": not valid YAML (", e.what(), ")");
    }
}

YAML::Node LoadFile(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) Fail(path.string(), ": cannot open");
    return LoadText(io::ReadText(path), path.string());
}

void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const Where& where) {
    if (!node) return;
    if (!node.IsMap()) Fail(where.Text(), " must be a mapping");
    for (const auto& e : node) {
        const std::string k = e.first.as<std::string>();
        if (keys.count(k) != 0) continue;
        std::string allowed;
        for (const std::string& a : keys) allowed += (allowed.empty() ? "" : ", ") + a;
        Fail(where.Text(), ": unknown key '", k, "' (allowed: ", allowed, ")");
    }
}

}  // namespace occ::yaml
