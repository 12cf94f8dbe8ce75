#include "occ/core/DataPath.hpp"

#include <cstdlib>
#include <vector>

#include "occ/core/Error.hpp"

namespace occ {

namespace fs = std::filesystem;

fs::path InstalledPrefix() {
    static const fs::path prefix = [] {
        std::error_code ec;
        const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
        if (ec) return fs::path();
        const fs::path p = exe.parent_path().parent_path();
        if (!fs::is_regular_file(p / OCCNL_INSTALL_REL_DATADIR / "occnl" / "semantic-kitti.yaml",
                                 ec))
            return fs::path();
        return p;
    }();
    return prefix;
}

fs::path InstalledShareDir() {
    const fs::path p = InstalledPrefix();
    return p.empty() ? p : p / OCCNL_INSTALL_REL_DATADIR / "occnl";
}

fs::path InstalledLibDir() {
    const fs::path p = InstalledPrefix();
    return p.empty() ? p : p / OCCNL_INSTALL_REL_LIBDIR / "occnl";
}

std::vector<fs::path> InstalledFirst(const std::string& sub, std::vector<fs::path> rest) {
    if (const fs::path share = InstalledShareDir(); !share.empty())
        rest.insert(rest.begin(), share / sub);
    return rest;
}

fs::path DataDir() {
    std::vector<fs::path> tried;
    if (const char* env = std::getenv("OCCNL_DATA_DIR"); env != nullptr && *env != '\0') {
        tried.emplace_back(env);
    }
    if (const fs::path installed = InstalledShareDir(); !installed.empty())
        tried.push_back(installed);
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
