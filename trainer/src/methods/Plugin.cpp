// The plugin loader. It needs LibTorch's version only, not its headers (methods/Plugin.hpp, for
// plugin authors, has the rest).
#include <dlfcn.h>
#include <elf.h>
#include <torch/version.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <vector>

#include "methods/MethodConfig.hpp"
#include "methods/PluginLoader.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"

namespace occ::train {

namespace {

// dlopen maps the file's segments as they are declared: a segment that runs past the end of a
// truncated file faults with SIGBUS when touched, killing the process. The ELF headers say how
// long the file must be; check that before dlopen.
void CheckElfExtent(const std::filesystem::path& path, const std::string& where) {
    std::ifstream in(path, std::ios::binary);
    if (!in) Fail(where, ": cannot open the plugin");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::uint64_t>(in.tellg());
    in.seekg(0);
    Elf64_Ehdr h{};
    in.read(reinterpret_cast<char*>(&h), sizeof h);
    if (!in || std::memcmp(h.e_ident, ELFMAG, SELFMAG) != 0 || h.e_ident[EI_CLASS] != ELFCLASS64)
        return;  // not a 64-bit ELF file: dlopen says why in its own words
    const auto fits = [&](std::uint64_t offset, std::uint64_t bytes) {
        return offset <= size && bytes <= size - offset;
    };
    const auto truncated = [&](const char* what, std::uint64_t need) {
        Fail(where, ": truncated plugin library (", size, " bytes, its ", what, " reach byte ",
             need, "); copy or build it again");
    };
    if (!fits(h.e_phoff, std::uint64_t{h.e_phnum} * h.e_phentsize))
        truncated("program headers", h.e_phoff + std::uint64_t{h.e_phnum} * h.e_phentsize);
    if (h.e_shoff != 0 && !fits(h.e_shoff, std::uint64_t{h.e_shnum} * h.e_shentsize))
        truncated("section headers", h.e_shoff + std::uint64_t{h.e_shnum} * h.e_shentsize);
    if (h.e_phentsize != sizeof(Elf64_Phdr)) return;
    std::vector<Elf64_Phdr> segments(h.e_phnum);
    in.seekg(static_cast<std::streamoff>(h.e_phoff));
    in.read(reinterpret_cast<char*>(segments.data()),
            static_cast<std::streamsize>(segments.size() * sizeof(Elf64_Phdr)));
    if (!in) truncated("program headers", h.e_phoff + std::uint64_t{h.e_phnum} * h.e_phentsize);
    for (const Elf64_Phdr& p : segments) {
        if (p.p_type == PT_LOAD && !fits(p.p_offset, p.p_filesz))
            truncated("loadable segments", p.p_offset + p.p_filesz);
    }
}

}  // namespace

LoadedPlugin LoadMethodPlugin(const std::filesystem::path& path) {
    const std::string where = path.string();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) Fail(where, ": no such plugin file");
    if (!std::filesystem::is_regular_file(path, ec))
        Fail(where, ": not a regular file (a FIFO, device or directory; refused)");
    CheckElfExtent(path, where);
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
