#include "occ/core/DataPath.hpp"

#include <cstdlib>
#include <vector>

#include "occ/core/Error.hpp"

namespace occ {

namespace fs = std::filesystem;

fs::path DataDir() {
    std::vector<fs::path> tried;
    if (const char* env = std::getenv("OCCNL_DATA_DIR"); env != nullptr && *env != '\0') {
        tried.emplace_back(env);
    }
    tried.emplace_back(OCCNL_BUILD_DATA_DIR);
    tried.emplace_back(OCCNL_INSTALL_DATA_DIR);
    for (const fs::path& dir : tried) {
        std::error_code ec;
        if (fs::is_regular_file(dir / "semantic-kitti.yaml", ec)) return dir;
    }
    std::string list;
    for (const fs::path& dir : tried) list += (list.empty() ? "" : ", ") + dir.string();
    Fail("OccNL data files not found (looked for semantic-kitti.yaml in ", list,
         "); set OCCNL_DATA_DIR to the libocc/data directory");
}

fs::path DataFile(const std::string& relative) {
    const fs::path path = DataDir() / relative;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) Fail(path.string(), ": data file not found");
    return path;
}

}  // namespace occ
