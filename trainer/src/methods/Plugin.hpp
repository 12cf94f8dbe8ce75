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

#include "methods/Method.hpp"
#include "methods/PluginLoader.hpp"
#include "occ/core/VersionMacros.hpp"

/// Defines the plugin's entry point.
#define OCCNL_METHOD_PLUGIN(DESCRIPTION, REGISTER)                                             \
    extern "C" __attribute__((visibility("default"))) const OccnlMethodPluginInfo*             \
    occnl_method_plugin_v1() {                                                                 \
        static const OccnlMethodPluginInfo info{OCCNL_METHOD_PLUGIN_ABI, OCCNL_VERSION_STRING, \
                                                TORCH_VERSION, DESCRIPTION, REGISTER};         \
        return &info;                                                                          \
    }
