// The plugin loader. It needs LibTorch's version only, not its headers (methods/Plugin.hpp, for
// plugin authors, has the rest).
#include <dlfcn.h>
#include <torch/version.h>

#include <algorithm>

#include "methods/MethodConfig.hpp"
#include "methods/PluginLoader.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"

namespace occ::train {

LoadedPlugin LoadMethodPlugin(const std::filesystem::path& path) {
    const std::string where = path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) Fail(where, ": no such plugin file");
    // RTLD_NOW: a plugin with unresolved symbols fails here, not in the middle of training.
    void* handle = ::dlopen(std::filesystem::absolute(path).c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) Fail(where, ": cannot load the plugin (", ::dlerror(), ")");
    using Entry = const OccnlMethodPluginInfo* (*)();
    void* sym = ::dlsym(handle, "occnl_method_plugin_v1");
    if (sym == nullptr) {
        ::dlclose(handle);
        Fail(where,
             ": not an OccNL method plugin (no occnl_method_plugin_v1; see "
             "OCCNL_METHOD_PLUGIN in methods/Plugin.hpp)");
    }
    Entry entry = nullptr;
    static_assert(sizeof(entry) == sizeof(sym));
    std::copy_n(reinterpret_cast<const char*>(&sym), sizeof sym, reinterpret_cast<char*>(&entry));
    const OccnlMethodPluginInfo* info = entry();
    const auto refuse = [&](const std::string& what) {
        ::dlclose(handle);
        Fail(where, ": ", what);
    };
    if (info == nullptr) refuse("the plugin returned no information");
    if (info->abi != OCCNL_METHOD_PLUGIN_ABI)
        refuse(Str("built for the method plugin ABI ", info->abi, ", this occnl-train has ",
                   OCCNL_METHOD_PLUGIN_ABI, " (rebuild it against these headers)"));
    if (std::string(info->occnl) != Version())
        refuse(Str("built against OccNL ", info->occnl, ", this occnl-train is ", Version(),
                   " (rebuild it against the installed headers)"));
    if (std::string(info->torch) != TORCH_VERSION)
        refuse(
            Str("built against LibTorch ", info->torch, ", this occnl-train uses ", TORCH_VERSION));
    const std::vector<std::string> before = MethodNames();
    try {
        info->register_methods();
    } catch (const std::exception& e) {
        Fail(where, ": registering its methods failed: ", e.what());
    }
    LoadedPlugin p;
    p.path = path;
    p.description = info->description != nullptr ? info->description : "";
    for (const std::string& m : MethodNames())
        if (std::find(before.begin(), before.end(), m) == before.end()) p.methods.push_back(m);
    if (p.methods.empty()) Fail(where, ": the plugin registered no method");
    // The handle stays open: the registered methods' code lives in it.
    return p;
}

}  // namespace occ::train
