#pragma once

// Method plugins (docs/benchmark.md "Plugins"): a shared library, built against the installed
// OccNL headers (find_package(OccNL) and occnl_add_method_plugin), that registers one or more
// methods with occnl-train when loaded with `--plugin LIB`. A plugin defines
//
//   void RegisterMine() { occ::train::RegisterMethod("gce", resolve, make); }
//   OCCNL_METHOD_PLUGIN("GCE: generalized cross-entropy", RegisterMine)
//
// occnl-train refuses a plugin built for another plugin ABI, OccNL version or LibTorch version.
// A plugin is code: it runs with the rights of whoever runs occnl-train.
#include <torch/version.h>

#include <filesystem>
#include <string>
#include <vector>

#include "methods/Method.hpp"
#include "occ/core/VersionMacros.hpp"

/// Bumped whenever the Method interface or the registration functions change.
#define OCCNL_METHOD_PLUGIN_ABI 1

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

/// Defines the plugin's entry point.
#define OCCNL_METHOD_PLUGIN(DESCRIPTION, REGISTER)                                             \
    extern "C" __attribute__((visibility("default"))) const OccnlMethodPluginInfo*             \
    occnl_method_plugin_v1() {                                                                 \
        static const OccnlMethodPluginInfo info{OCCNL_METHOD_PLUGIN_ABI, OCCNL_VERSION_STRING, \
                                                TORCH_VERSION, DESCRIPTION, REGISTER};         \
        return &info;                                                                          \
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
