#include "occ/io/StrictYaml.hpp"

#include <map>

#include "occ/io/Files.hpp"

namespace occ::yaml {

namespace {

// YAML forbids a repeated key in a mapping, but yaml-cpp keeps both and a lookup finds the first
// while an iteration sees both, so readers disagreed on which value won. Aliases may share a node;
// the depth bound keeps a hostile nesting from exhausting the stack.
void RefuseRepeatedKeys(const YAML::Node& node, const std::string& what, int depth) {
    if (depth > 200) Fail(what, ": nested more than 200 levels deep");
    if (node.IsMap()) {
        std::map<std::string, int> first_line;
        for (const auto& e : node) {
            if (e.first.IsScalar()) {
                const int line = e.first.Mark().line + 1;
                const auto [at, fresh] = first_line.emplace(e.first.Scalar(), line);
                if (!fresh)
                    Fail(what, ": line ", line, ": key '", e.first.Scalar(),
                         "' repeated (first at line ", at->second, ")");
            }
            RefuseRepeatedKeys(e.second, what, depth + 1);
        }
    } else if (node.IsSequence()) {
        for (const auto& e : node) RefuseRepeatedKeys(e, what, depth + 1);
    }
}

}  // namespace

YAML::Node LoadText(const std::string& text, const std::string& what) {
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        Fail(what, ": not valid YAML (", e.what(), ")");
    }
    RefuseRepeatedKeys(root, what, 0);
    return root;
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
