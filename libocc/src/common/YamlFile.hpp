#pragma once

// Private to libocc (not installed): loading YAML data files at the edge of the modules that read
// them (class table, presets), with one error style.
#include <yaml-cpp/yaml.h>

#include <string>

#include "occ/core/Error.hpp"

namespace occ::detail {

/// Parses `file`; throws occ::Error("FILE: cannot open" / "FILE: not valid YAML (...)").
inline YAML::Node LoadYamlFile(const std::string& file) {
    try {
        return YAML::LoadFile(file);
    } catch (const YAML::BadFile&) {
        Fail(file, ": cannot open");
    } catch (const YAML::Exception& e) {
        Fail(file, ": not valid YAML (", e.what(), ")");
    }
}

}  // namespace occ::detail
