#pragma once

// A `method:` section read from YAML (without resolving it): the trainer's configurations, the
// benchmark's tables, profiles and submissions all write methods this way.
#include <string>

#include "methods/MethodConfig.hpp"

namespace YAML {
class Node;
}

namespace occ::train {

/// `name` (empty when absent) and the method's keys, scalars or lists of scalars, as given.
/// `where` names the section in messages ("FILE: method"). Throws occ::Error for a section that
/// is not a mapping, a name that is not a string, or a value that is neither a scalar nor a list
/// of scalars.
MethodConfig ReadMethodSection(const YAML::Node& node, const std::string& where);

}  // namespace occ::train
