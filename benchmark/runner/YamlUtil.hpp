#pragma once

// Strict YAML reading for the benchmark's files: unknown keys, missing keys and ill-typed values
// are errors that name the file and the key.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <string>

#include "occ/core/Error.hpp"

namespace occ::bench::yaml {

/// Parses a file; throws occ::Error("FILE: cannot read" / "FILE: not valid YAML (...)").
YAML::Node LoadFile(const std::filesystem::path& path);
/// Parses text; `what` names it in messages.
YAML::Node LoadText(const std::string& text, const std::string& what);
/// Throws naming the first key of `node` (a mapping) not in `keys`.
void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const std::string& what);
/// `over` merged into `base`: mappings key by key (recursively), anything else replaced.
void Merge(YAML::Node& base, const YAML::Node& over);
/// Block-style YAML text of `node`.
std::string Dump(const YAML::Node& node);

template <typename T>
T As(const YAML::Node& v, const std::string& key, const std::string& what) {
    try {
        return v.as<T>();
    } catch (const YAML::Exception&) {
        Fail(what, ": ", key, ": ill-typed value");
    }
}

template <typename T>
T Required(const YAML::Node& node, const std::string& key, const std::string& what) {
    const YAML::Node v = node[key];
    if (!v) Fail(what, ": missing key '", key, "'");
    return As<T>(v, key, what);
}

template <typename T>
T Optional(const YAML::Node& node, const std::string& key, const std::string& what, T def) {
    const YAML::Node v = node[key];
    if (!v) return def;
    return As<T>(v, key, what);
}

}  // namespace occ::bench::yaml
