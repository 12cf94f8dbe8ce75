#pragma once

#include <filesystem>
#include <string>

namespace occ {

/// The directory holding libocc's data files (class table, presets). Searched in order:
/// $OCCNL_DATA_DIR, the source tree's libocc/data (a build tree), the installed share/occnl.
/// Throws occ::Error listing the places tried when none holds semantic-kitti.yaml.
std::filesystem::path DataDir();

/// DataDir() / relative, checked to exist (throws occ::Error naming the path otherwise).
std::filesystem::path DataFile(const std::string& relative);

}  // namespace occ
