#pragma once

// Loading method plugins (methods/Plugin.hpp says how to write one), without LibTorch's headers:
// occnl-train's main.cpp uses this.
#include <filesystem>
#include <string>
#include <vector>

/// Bumped whenever the Method interface or the registration functions change.
#define OCCNL_METHOD_PLUGIN_ABI 2

extern "C" {
/// What a plugin says about itself (returned by its occnl_method_plugin_v1()).
struct OccnlMethodPluginInfo {
    int abi;                  ///< OCCNL_METHOD_PLUGIN_ABI it was built with
    const char* occnl;        ///< OCCNL_VERSION_STRING it was built against
    const char* torch;        ///< TORCH_VERSION it was built against
    const char* description;  ///< one line
    void (*register_methods)();
};
}

namespace occ::train {

/// A loaded plugin: its path, description and the methods it registered.
struct LoadedPlugin {
    std::filesystem::path path;
    std::string description;
    std::vector<std::string> methods;
};

/// Loads a plugin and registers its methods. Throws occ::Error naming the file: cannot be
/// loaded, not an OccNL method plugin, built for another ABI / OccNL / LibTorch, or a method
/// name that is taken.
LoadedPlugin LoadMethodPlugin(const std::filesystem::path& path);

}  // namespace occ::train
