#include "occ/io/OutputDir.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {

namespace {

constexpr const char* kTempTag = ".occnl-tmp.";

const std::string& HostName() {
    static const std::string host = [] {
        char name[256] = {};
        if (::gethostname(name, sizeof name - 1) != 0 || name[0] == '\0')
            return std::string("host");
        std::string h = name;
        // Dots separate the fields of a temporary name: a host's own dots become dashes.
        std::replace(h.begin(), h.end(), '.', '-');
        return h;
    }();
    return host;
}

bool IsDigits(const std::string& s) {
    return !s.empty() &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Whether `inner` is `outer` or below it (both resolved).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
    auto i = inner.begin();
    for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
        if (o->empty()) continue;  // a trailing separator
        if (i == inner.end() || *i != *o) return false;
    }
    return true;
}

bool IsFrameFile(const std::string& name, const std::vector<std::string>& exts) {
    for (const std::string& ext : exts) {
        if (name.size() == 6 + ext.size() && name.compare(6, std::string::npos, ext) == 0 &&
            IsDigits(name.substr(0, 6)))
            return true;
    }
    return false;
}

void SyncDir(const fs::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::syncfs(fd);  // the staged files, before they become visible
    ::close(fd);
}

void FsyncDir(const fs::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

}  // namespace

fs::path ResolvedPath(const fs::path& p) {
    std::error_code ec;
    fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
    if (ec) r = fs::absolute(p).lexically_normal();
    return r;
}

bool IsEmptyDirectory(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return false;
    return fs::directory_iterator(dir, ec) == fs::directory_iterator() && !ec;
}

fs::path TempPathFor(const fs::path& final_path) {
    fs::path p = final_path;
    if (p.filename().empty()) p = p.parent_path();  // "out/" names out
    return p.string() + kTempTag + ProcessTag();
}

std::string ProcessTag() { return HostName() + "." + std::to_string(::getpid()); }

std::optional<TempOwner> ParseTempName(const std::string& filename) {
    const auto tag = filename.rfind(kTempTag);
    if (tag == std::string::npos || tag == 0) return std::nullopt;
    const std::string rest = filename.substr(tag + std::strlen(kTempTag));
    const auto dot = rest.rfind('.');
    if (dot == std::string::npos || dot == 0 || !IsDigits(rest.substr(dot + 1)))
        return std::nullopt;
    TempOwner owner;
    owner.host = rest.substr(0, dot);
    try {
        owner.pid = std::stol(rest.substr(dot + 1));
    } catch (const std::exception&) {
        return std::nullopt;
    }
    owner.final_name = filename.substr(0, tag);
    return owner;
}

bool TempOwner::Running() const {
    if (host != HostName()) return true;  // another machine's: it cannot be checked from here
    return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

int RemoveStaleTemps(const fs::path& dir, const std::string& final_name, bool recursive) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return 0;
    std::vector<fs::path> stale;
    const auto consider = [&](const fs::directory_entry& e) {
        const std::optional<TempOwner> owner = ParseTempName(e.path().filename().string());
        if (!owner || owner->Running()) return;
        if (!final_name.empty() && owner->final_name != final_name) return;
        stale.push_back(e.path());
    };
    if (recursive) {
        for (auto it = fs::recursive_directory_iterator(dir, ec);
             it != fs::recursive_directory_iterator(); it.increment(ec)) {
            if (ec) break;
            if (ParseTempName(it->path().filename().string())) it.disable_recursion_pending();
            consider(*it);
        }
    } else {
        for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) consider(e);
    }
    for (const fs::path& p : stale) fs::remove_all(p, ec);
    return static_cast<int>(stale.size());
}

void CheckOutsideInputs(const fs::path& out, const std::vector<fs::path>& inputs) {
    const fs::path o = ResolvedPath(out);
    for (const fs::path& input : inputs) {
        if (input.empty()) continue;
        const fs::path i = ResolvedPath(input);
        if (o == i)
            Fail(out.string(), ": is the input ", input.string(), "; inputs are never written");
        if (IsWithin(o, i))
            Fail(out.string(), ": is inside the input ", input.string(),
                 "; inputs are never written, choose an output outside it");
        if (IsWithin(i, o))
            Fail(out.string(), ": contains the input ", input.string(),
                 "; inputs are never written, choose an output outside it");
    }
}

void CheckFileOutput(const fs::path& file, const std::vector<fs::path>& inputs, bool force) {
    CheckOutsideInputs(file, inputs);
    std::error_code ec;
    if (fs::is_directory(file, ec)) Fail(file.string(), ": is a directory, expected a file name");
    if (fs::exists(file, ec) && !force)
        Fail(file.string(), ": exists; --force replaces it, or choose another name");
}

namespace {

// A directory of SemanticKITTI voxel frames written by `command`, recorded in `record`.
OutputKind VoxelFrames(const char* command, const char* record) {
    return {command, record, {".bin", ".label", ".invalid", ".occluded"}, {}};
}

}  // namespace

const OutputKind& VoxelizeOutput() {
    static const OutputKind k = VoxelFrames("occnl voxelize", "voxelize.json");
    return k;
}
const OutputKind& RefineOutput() {
    static const OutputKind k = VoxelFrames("occnl refine", "refine.json");
    return k;
}
const OutputKind& NoiseOutput() {
    static const OutputKind k = VoxelFrames("occnl noise", "noise.json");
    return k;
}
const OutputKind& ExportOutput() {
    static const OutputKind k = VoxelFrames("occnl pack export", "export.json");
    return k;
}
const OutputKind& CloudOutput() {
    static const OutputKind k{"occnl voxelize --save-cloud", "clouds.json", {".pcd"}, {}};
    return k;
}

const OutputKind& SynthOutput() {
    static const OutputKind k{
        "occnl synth",
        "truth/scenario.yaml",
        {},
        {"velodyne", "labels", "image_2", "truth", "poses.txt", "calib.txt", "times.txt"}};
    return k;
}

const OutputKind* RecordedKind(const fs::path& dir) {
    for (const OutputKind* k :
         {&VoxelizeOutput(), &RefineOutput(), &NoiseOutput(), &ExportOutput(), &CloudOutput()}) {
        std::error_code ec;
        if (fs::exists(dir / k->record, ec)) return k;
    }
    return nullptr;
}

bool CheckOutput(const fs::path& out, const OutputKind& kind, const std::vector<fs::path>& inputs,
                 bool force) {
    CheckOutsideInputs(out, inputs);
    std::error_code ec;
    if (!fs::exists(out, ec)) return false;
    if (!fs::is_directory(out, ec)) Fail(out.string(), ": exists and is not a directory");
    if (IsEmptyDirectory(out)) return false;
    const OutputKind* found = fs::exists(out / kind.record, ec) ? &kind : RecordedKind(out);
    if (found == nullptr)
        Fail(out.string(), ": not empty and not written by ", kind.command, " (no ", kind.record,
             "); choose a new or empty directory");
    if (found->record != kind.record)
        Fail(out.string(), ": holds the output of ", found->command, " (", found->record,
             "), not of ", kind.command, "; choose a new or empty directory");
    if (!force)
        Fail(out.string(), ": holds earlier output of ", kind.command,
             "; --force replaces it, or choose a new directory");
    for (const fs::directory_entry& e : fs::directory_iterator(out)) {
        const std::string name = e.path().filename().string();
        const bool own = name == fs::path(kind.record).begin()->string() ||
                         ParseTempName(name).has_value() ||
                         std::find(kind.other_files.begin(), kind.other_files.end(), name) !=
                             kind.other_files.end() ||
                         (e.is_regular_file() && IsFrameFile(name, kind.frame_exts));
        if (!own)
            Fail(ShortPath(e.path(), 2), ": not written by ", kind.command,
                 "; --force replaces only that command's own files (move this one away first)");
    }
    return true;
}

StagedOutput::StagedOutput(const fs::path& out, const OutputKind& kind,
                           const std::vector<fs::path>& inputs, bool force)
    : out_(out.filename().empty() ? out.parent_path() : out), kind_(kind) {
    CheckOutput(out_, kind_, inputs, force);
    const fs::path parent = out_.has_parent_path() ? out_.parent_path() : fs::path(".");
    MakeDirectories(parent);
    RemoveStaleTemps(parent, out_.filename().string());
    RemoveStaleTemps(parent, out_.filename().string() + "-old");
    stage_ = TempPathFor(out_);
    std::error_code ec;
    fs::remove_all(stage_, ec);  // ours: this process's own name
    // The user asked for OUT: a parent that takes no new entry is OUT's problem, not the stage's.
    fs::create_directories(stage_, ec);
    if (ec) Fail(out_.string(), ": cannot create (", ec.message(), ")");
}

StagedOutput::~StagedOutput() {
    if (committed_) return;
    std::error_code ec;
    fs::remove_all(stage_, ec);
}

std::string StagedOutput::Public(const std::string& message) const {
    std::string m = message;
    // Full paths first, then the short forms (ShortPath) that name only the last parts.
    const std::pair<std::string, std::string> names[] = {
        {stage_.string(), out_.string()}, {stage_.filename().string(), out_.filename().string()}};
    for (const auto& [stage, final_name] : names) {
        for (auto at = m.find(stage); at != std::string::npos; at = m.find(stage))
            m.replace(at, stage.size(), final_name);
    }
    return m;
}

// The earlier output, replaced: removed, or (a file in it that cannot be removed, say an
// immutable one) named, so that what is left beside OUT is never a silent temporary.
void StagedOutput::RemoveEarlier(const fs::path& earlier) const {
    std::error_code ec;
    fs::remove_all(earlier, ec);
    if (ec)
        std::fprintf(stderr,
                     "%s: warning: %s is in place; its earlier version could not be removed (%s) "
                     "and is left in %s\n",
                     kind_.command.c_str(), out_.c_str(), ec.message().c_str(), earlier.c_str());
}

void StagedOutput::Commit() {
    std::error_code ec;
    if (!fs::exists(stage_ / kind_.record, ec))
        Fail(out_.string(), ": ", kind_.command, " wrote no ", kind_.record, " (internal error)");
    SyncDir(stage_);
    const bool replace = fs::exists(out_, ec);
    if (!replace) {
        fs::rename(stage_, out_, ec);
        if (ec) Fail(out_.string(), ": cannot create (", ec.message(), ")");
    } else if (::renameat2(AT_FDCWD, stage_.c_str(), AT_FDCWD, out_.c_str(), RENAME_EXCHANGE) ==
               0) {
        RemoveEarlier(stage_);  // now the earlier output, checked to be this command's own
    } else if (IsEmptyDirectory(out_)) {
        fs::remove(out_, ec);
        fs::rename(stage_, out_, ec);
        if (ec) Fail(out_.string(), ": cannot create (", ec.message(), ")");
    } else {
        // A file system without atomic exchange: the earlier output steps aside first.
        const fs::path old = TempPathFor(out_.string() + "-old");
        fs::rename(out_, old, ec);
        if (ec) Fail(out_.string(), ": cannot replace (", ec.message(), ")");
        fs::rename(stage_, out_, ec);
        if (ec) {
            fs::rename(old, out_);
            Fail(out_.string(), ": cannot replace (", ec.message(), ")");
        }
        RemoveEarlier(old);
    }
    committed_ = true;
    FsyncDir(out_.has_parent_path() ? out_.parent_path() : fs::path("."));
}

}  // namespace occ::io
