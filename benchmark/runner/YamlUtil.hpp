#pragma once

// The benchmark's YAML: the strict reading of occ/io/StrictYaml.hpp (unknown, missing and
// ill-typed keys are errors naming the file and key), plus the merging of profiles and overrides.
#include <yaml-cpp/yaml.h>

#include <set>
#include <string>

#include "occ/io/StrictYaml.hpp"

namespace occ::bench::yaml {

using occ::yaml::LoadFile;
using occ::yaml::LoadText;
using occ::yaml::Optional;
using occ::yaml::Required;

/// Throws naming the first key of `node` not in `keys`; `node` must be a mapping.
void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const std::string& what);
/// `over` merged into `base`: mappings key by key (recursively), anything else replaced.
void Merge(YAML::Node& base, const YAML::Node& over);
/// Block-style YAML text of `node`.
std::string Dump(const YAML::Node& node);

}  // namespace occ::bench::yaml
