#pragma once

#include <filesystem>

namespace occ::viz {

/// Loads the viz plug-in module occnl-viz.so (PCD, PNG and mesh writing: PCL, OpenCV, assimp) if
/// it is not loaded yet and returns its path. The functions of occ/viz/*.hpp call this at first
/// use; a command that will write such files calls it before it writes anything, so that a missing
/// or mismatched module fails the command up front. Looks at $OCCNL_VIZ_PLUGIN (if set, only
/// there), then the build tree's module, then the installed one (<libdir>/occnl/occnl-viz.so).
/// Throws occ::Error naming where it looked, or the file and the loader's message, or the two
/// versions when the module is from another build.
std::filesystem::path LoadVizPlugin();

}  // namespace occ::viz
