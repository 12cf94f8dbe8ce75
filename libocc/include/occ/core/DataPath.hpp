#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace occ {

/// Where the running program is installed: the prefix whose bin/ holds it (read from
/// /proc/self/exe) when that prefix has OccNL's data (share/occnl/semantic-kitti.yaml), so that
/// an installed tree works wherever it was unpacked or moved; empty for a build tree.
std::filesystem::path InstalledPrefix();

/// InstalledPrefix() / the data root (share/occnl), or empty when not installed.
std::filesystem::path InstalledShareDir();

/// InstalledPrefix() / the library directory (lib or lib/<multiarch>) / occnl, or empty when
/// not installed.
std::filesystem::path InstalledLibDir();

/// `rest` with InstalledShareDir() / `sub` in front when the program is installed: the search
/// order of an installed file (the installation's own, then the source tree the program was built
/// from, then the configured prefix).
std::vector<std::filesystem::path> InstalledFirst(const std::string& sub,
                                                  std::vector<std::filesystem::path> rest);

/// The directory holding libocc's data files (class table, presets). Searched in order:
/// $OCCNL_DATA_DIR, the installed share/occnl of the running program (InstalledShareDir), the
/// source tree's libocc/data (a build tree), the configured install prefix's share/occnl.
/// Throws occ::Error listing the places tried when none holds semantic-kitti.yaml.
std::filesystem::path DataDir();

/// DataDir() / relative, checked to exist (throws occ::Error naming the path otherwise).
std::filesystem::path DataFile(const std::string& relative);

}  // namespace occ
