#include "Runs.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "Util.hpp"
#include "YamlUtil.hpp"
#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::bench {

using json = nlohmann::json;

namespace {

// A TCP port on 127.0.0.1 that nobody listens on now (the kernel's pick), for the rendezvous of
// a multi-process run.
int FreePort() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t n = sizeof a;
    const bool ok = s >= 0 && ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n) == 0;
    const int err = errno;
    if (s >= 0) ::close(s);
    if (!ok) Fail("cannot find a free port for the ranks' rendezvous: ", std::strerror(err));
    return ntohs(a.sin_port);
}

// An flock(2) on `path` (created if missing), released on destruction. `wait`: block until it is
// free; otherwise Held() says whether it was taken.
class FileLock {
  public:
    FileLock(const fs::path& path, bool wait) {
        fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
        if (fd_ < 0) Fail(path.string(), ": cannot open the lock file: ", std::strerror(errno));
        int rc = 0;
        do {
            rc = ::flock(fd_, LOCK_EX | (wait ? 0 : LOCK_NB));
        } while (rc != 0 && errno == EINTR);
        held_ = rc == 0;
        if (!held_ && wait) Fail(path.string(), ": cannot lock: ", std::strerror(errno));
    }
    ~FileLock() {
        if (fd_ >= 0) ::close(fd_);
    }
    FileLock(const FileLock&) = delete;
    FileLock& operator=(const FileLock&) = delete;
    bool Held() const { return held_; }

  private:
    int fd_ = -1;
    bool held_ = false;
};

// The cores this process may use: Slurm's allocation (SLURM_CPUS_PER_TASK), else the CPUs of
// its affinity mask (what taskset or a cgroup leaves it), else the machine's.
unsigned AvailableCores() {
    if (const char* s = std::getenv("SLURM_CPUS_PER_TASK")) {
        const int n = std::atoi(s);
        if (n > 0) return static_cast<unsigned>(n);
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    if (::sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
        return static_cast<unsigned>(CPU_COUNT(&set));
    return std::max(1u, std::thread::hardware_concurrency());
}

constexpr const char* kMarker = "occnl-bench.json";

void WriteJson(const fs::path& path, const json& j) { io::WriteAtomic(path, j.dump(1) + "\n"); }

// Files of a run directory that the trained method could have written: read without following
// links or blocking, and bounded (a log of 64 MB, a JSON of 16 MB).
constexpr std::size_t kMaxRunLog = std::size_t{64} << 20;
constexpr std::size_t kMaxRunJson = std::size_t{16} << 20;

std::string Tail(const fs::path& log, int lines) {
    std::string text;
    try {
        text = io::ReadUntrustedText(log, kMaxRunLog);
    } catch (const std::exception& e) {
        return std::string(e.what()) + "\n";
    }
    std::istringstream in(text);
    std::deque<std::string> last;
    std::string line;
    while (std::getline(in, line)) {
        last.push_back(line);
        if (static_cast<int>(last.size()) > lines) last.pop_front();
    }
    std::string out;
    for (const std::string& l : last) out += l + "\n";
    return out;
}

// The last non-empty line that says "error" (what a failed run reports), else the last line.
std::string ErrorLine(const std::string& tail) {
    std::string best, last;
    std::size_t pos = 0;
    while (pos < tail.size()) {
        const std::size_t end = tail.find('\n', pos);
        const std::string l = tail.substr(pos, end == std::string::npos ? end : end - pos);
        if (!l.empty()) last = l;
        if (l.find("error") != std::string::npos) best = l;
        if (end == std::string::npos) break;
        pos = end + 1;
    }
    return best.empty() ? last : best;
}

volatile sig_atomic_t g_interrupted = 0;
void OnSignal(int sig) { g_interrupted = sig; }

struct Child {
    pid_t pid = -1;            // occnl-train, or its rank 0
    std::vector<pid_t> ranks;  // ranks 1.. of a multi-process run (profile processes)
    std::string run_id;
    const PlannedRow* row = nullptr;
    Stopwatch clock;
    double previous_seconds = 0.0;  // wall time of earlier (interrupted) invocations
};

std::string Minutes(double seconds) {
    if (seconds < 90) return Str(static_cast<int>(std::lround(seconds)), " s");
    return Str(static_cast<int>(std::lround(seconds / 60)), " min");
}

int EpochsRecorded(const fs::path& train_dir) {
    std::error_code ec;
    if (!fs::exists(train_dir / "log.json", ec)) return 0;
    try {
        return static_cast<int>(
            json::parse(io::ReadUntrustedText(train_dir / "log.json", kMaxRunJson))
                .at("epochs")
                .size());
    } catch (const std::exception&) {
        return 0;
    }
}

}  // namespace

bool RunIsTraining(const fs::path& root, const std::string& run_id) {
    const int fd = ::open((RunDir(root, run_id) / ".lock").c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
    ::close(fd);  // releases the lock if this call took it
    return held;
}

const char* StateName(RunState s) {
    switch (s) {
        case RunState::kDone:
            return "done";
        case RunState::kMissing:
            return "missing";
        case RunState::kPartial:
            return "partial";
        case RunState::kFailed:
            return "failed";
        case RunState::kStale:
            return "stale";
    }
    return "?";
}

std::string ResultsProfile(const fs::path& root) {
    std::error_code ec;
    if (!fs::exists(root / kMarker, ec)) return "";
    const json m = json::parse(io::ReadText(root / kMarker));
    return m.at("profile").get<std::string>();
}

std::map<std::string, std::string> ResultsProfileInfo(const fs::path& root) {
    const json m = json::parse(io::ReadText(root / kMarker));
    std::map<std::string, std::string> info;
    for (const char* k : {"profile", "description", "data_note", "profile_file"})
        info[k] = m.value(k, "");
    return info;
}

void OpenResults(const fs::path& root, const Profile& profile, bool create,
                 const std::vector<fs::path>& inputs) {
    io::CheckOutsideInputs(root, inputs);
    std::error_code ec;
    if (fs::exists(root / kMarker, ec)) {
        const json m = json::parse(io::ReadText(root / kMarker));
        if (m.value("format", "") != "occnl-bench-results")
            Fail((root / kMarker).string(), ": not an occnl-bench results marker");
        const std::string p = m.at("profile").get<std::string>();
        if (p != profile.name)
            Fail(root.string(), ": holds results of profile '", p, "', not '", profile.name,
                 "' (use another --results directory)");
        return;
    }
    if (fs::exists(root, ec)) {
        if (!fs::is_directory(root, ec)) Fail(root.string(), ": exists and is not a directory");
        if (!fs::is_empty(root, ec))
            Fail(root.string(),
                 ": exists, is not empty and was not made by occnl-bench (no occnl-bench.json);"
                 " choose a new or empty directory");
    }
    if (!create) Fail(root.string(), ": not an occnl-bench results directory");
    io::MakeDirectories(root / "runs");
    WriteJson(root / kMarker, {{"format", "occnl-bench-results"},
                               {"version", 1},
                               {"profile", profile.name},
                               {"description", profile.description},
                               {"data_note", profile.data_note},
                               {"profile_file", fs::absolute(profile.source).string()},
                               {"created", UtcNow()},
                               {"tool", Str("occnl-bench ", Version(), " (", GitCommit(), ")")}});
}

fs::path RunDir(const fs::path& root, const std::string& run_id) { return root / "runs" / run_id; }

RowIndex LoadRowIndex(const fs::path& root) {
    RowIndex index;
    std::error_code ec;
    if (!fs::exists(root / "rows.json", ec)) return index;
    const json rows = json::parse(io::ReadText(root / "rows.json"));
    for (const auto& [k, v] : rows.items()) index[k] = v.get<std::string>();
    return index;
}

std::vector<std::string> RowRunIds(const RowIndex& index, const std::string& key) {
    std::vector<std::pair<std::uint64_t, std::string>> seeds;
    for (auto it = index.lower_bound(key + "/seed-"); it != index.end(); ++it) {
        const auto seed = SeedOfIndexKey(it->first, key);
        if (!seed) {
            if (it->first.rfind(key + "/seed-", 0) == 0) continue;
            break;
        }
        seeds.emplace_back(*seed, it->second);
    }
    std::sort(seeds.begin(), seeds.end());
    std::vector<std::string> ids;
    for (const auto& s : seeds) ids.push_back(s.second);
    if (ids.empty()) {
        const auto legacy = index.find(key);
        if (legacy != index.end()) ids.push_back(legacy->second);
    }
    return ids;
}

std::optional<RunResult> LoadResult(const fs::path& root, const std::string& run_id) {
    const fs::path f = RunDir(root, run_id) / "result.json";
    std::error_code ec;
    if (!fs::exists(f, ec)) return std::nullopt;
    const json j = json::parse(io::ReadText(f));
    RunResult r;
    r.run_id = j.at("run_id");
    r.iou = j.at("iou");
    r.miou = j.at("miou");
    r.precision = j.at("precision");
    r.recall = j.at("recall");
    const json& cls = j.at("class_iou");
    for (std::size_t c = 0; c < r.classes.size() && c < cls.size(); ++c)
        r.classes[c] = cls[c].at("iou");
    r.seconds = j.at("seconds");
    r.epochs = j.at("epochs");
    r.variant = j.at("variant");
    r.method = j.at("method");
    r.pack_id = j.at("pack_id");
    r.profile = j.at("profile");
    r.device = j.at("device");
    r.threads = j.at("threads");
    r.tool_version = j.at("tool").at("version");
    r.tool_commit = j.at("tool").at("commit");
    if (j.contains("seed")) {
        r.seed = j.at("seed");
    } else {
        // Written before result.json recorded the seed: the run's own configuration says it.
        YAML::Node recorded = yaml::LoadFile(RunDir(root, run_id) / "config.yaml");
        recorded.remove("method");
        r.seed = train::ParseTrainConfig(yaml::Dump(recorded), f.string()).seed;
    }
    return r;
}

RunState StateOfRun(const fs::path& root, const std::string& run_id) {
    const fs::path dir = RunDir(root, run_id);
    std::error_code ec;
    if (fs::exists(dir / "result.json", ec)) return RunState::kDone;
    if (fs::exists(dir / "failed.json", ec)) return RunState::kFailed;
    if (fs::exists(dir / "train" / "checkpoints" / "last.pt", ec)) return RunState::kPartial;
    return RunState::kMissing;
}

RunState StateOf(const fs::path& root, const PlannedRow& row) {
    const RunState own = StateOfRun(root, row.run_id);
    if (own != RunState::kMissing) return own;
    std::error_code ec;
    if (fs::exists(root / "rows.json", ec)) {
        const json rows = json::parse(io::ReadText(root / "rows.json"));
        // A directory written before seeds keys its rows without one (a single seed's run).
        const std::string key =
            rows.contains(row.IndexKey()) || row.row_seeds > 1 ? row.IndexKey() : row.key;
        if (rows.contains(key)) {
            const std::string old = rows.at(key);
            if (old != row.run_id && fs::exists(RunDir(root, old) / "result.json", ec))
                return RunState::kStale;
        }
    }
    return RunState::kMissing;
}

// The run's folders that the runner reads or cleans must be directories of their own, not links.
void CheckRunFolders(const fs::path& train_dir) {
    for (const char* name : {"", "checkpoints", "predictions"}) {
        const fs::path p = *name ? train_dir / name : train_dir;
        std::error_code ec;
        const fs::file_status st = fs::symlink_status(p, ec);
        if (st.type() != fs::file_type::directory &&
            !(*name && st.type() == fs::file_type::not_found))
            Fail(io::ShortPath(p), ": not the run's own directory (replaced by a link or a file; ",
                 "the run is not scored and nothing in it is removed)");
    }
}

// Keeps the last checkpoint only (the run is finished; it re-predicts). The folder must be the
// run's own directory, not a link to one elsewhere; entries are removed without following links
// (fs::remove deletes a link, never its target, and no directory is recursed into).
void KeepLastCheckpoint(const fs::path& checkpoints) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(checkpoints, ec);
    if (ec || st.type() == fs::file_type::not_found) return;
    if (st.type() != fs::file_type::directory)
        Fail(io::ShortPath(checkpoints), ": not the run's own directory (replaced by a link or a ",
             "file; nothing in it was removed)");
    for (const auto& e : fs::directory_iterator(checkpoints, ec)) {
        if (e.path().filename() == "last.pt") continue;
        if (e.symlink_status(ec).type() == fs::file_type::directory) continue;
        fs::remove(e.path(), ec);
    }
}

fs::path FindTrainer(const fs::path& configured) {
    if (!configured.empty()) return configured;
    if (const char* e = std::getenv("OCCNL_TRAIN"); e != nullptr && *e != '\0') return e;
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        for (const fs::path& c : {self.parent_path() / "occnl-train",
                                  self.parent_path().parent_path() / "trainer" / "occnl-train"})
            if (fs::exists(c, ec)) return c;
    }
    if (const char* path = std::getenv("PATH")) {
        std::string p = path;
        std::size_t pos = 0;
        while (pos <= p.size()) {
            const std::size_t end = std::min(p.find(':', pos), p.size());
            const fs::path c = fs::path(p.substr(pos, end - pos)) / "occnl-train";
            if (fs::exists(c, ec)) return c;
            pos = end + 1;
        }
    }
    Fail("cannot find occnl-train (beside occnl-bench, on PATH, or $OCCNL_TRAIN)");
}

// The sandbox of a plugin's process (bubblewrap): the host's file system read-only, but private
// and empty /tmp, /var/tmp, /run and /dev/shm, so that no UNIX socket of the host (docker, dbus,
// munge, an X server, a listener in /tmp) can be reached by path; no network, PIDs or IPC of the
// host. `readable` (the pack, the dataset, the data, the programs, the run's configuration) is
// bound back read-only over the private folders, and `writable` (the run's train/ folder) alone
// is writable besides the private /tmp (TMPDIR): the run's own records beside it (result.json,
// train.log, failed.json, seconds) cannot be written or replaced from inside.
std::vector<std::string> SandboxArgs(const fs::path& writable,
                                     const std::vector<fs::path>& readable, int seconds) {
    std::vector<std::string> argv = {"bwrap",   "--ro-bind", "/",       "/",    "--tmpfs", "/tmp",
                                     "--tmpfs", "/var/tmp",  "--tmpfs", "/run", "--dev",   "/dev",
                                     "--tmpfs", "/dev/shm",  "--proc",  "/proc"};
    std::error_code ec;
    for (const fs::path& r : readable) {
        const fs::path p = fs::weakly_canonical(fs::absolute(r), ec);
        if (ec || !fs::exists(p, ec)) continue;
        for (const std::string& a : {std::string("--ro-bind"), p.string(), p.string()})
            argv.push_back(a);
    }
    const fs::path w = fs::weakly_canonical(fs::absolute(writable), ec);
    for (const std::string& a :
         {std::string("--bind"), w.string(), w.string(), std::string("--unshare-net"),
          std::string("--unshare-pid"), std::string("--unshare-ipc"),
          std::string("--die-with-parent"), std::string("--new-session"), std::string("--setenv"),
          std::string("TMPDIR"), std::string("/tmp"), std::string("--")})
        argv.push_back(a);
    if (seconds > 0)
        for (const std::string& a : {std::string("timeout"), std::string("-s"), std::string("KILL"),
                                     std::to_string(seconds)})
            argv.push_back(a);
    return argv;
}

// What a sandboxed occnl-train reads besides its own folder: the programs, OccNL's data and every
// existing path on its command line.
std::vector<fs::path> SandboxReadable(const fs::path& trainer,
                                      const std::vector<std::string>& args) {
    std::vector<fs::path> r = {fs::absolute(trainer).parent_path(), DataDir()};
    std::error_code ec;
    for (const std::string& a : args)
        if (!a.empty() && a[0] == '/' && fs::exists(a, ec)) r.emplace_back(a);
    return r;
}

CheckResult CheckPlugin(const fs::path& plugin, const std::string& method,
                        const RunnerOptions& options, const fs::path& scratch) {
    const fs::path dir = fs::absolute(scratch) / Str(".plugin-check-", ::getpid());
    io::MakeDirectories(dir);
    std::vector<std::string> argv;
    const std::vector<std::string> command_line = {
        FindTrainer(options.trainer).string(), std::string("--plugin"),
        fs::absolute(plugin).string(), std::string("--list-methods")};
    if (options.sandbox)
        argv = SandboxArgs(dir, SandboxReadable(command_line[0], command_line), 120);
    for (const std::string& a : command_line) argv.push_back(a);
    std::string command;
    for (const std::string& a : argv) command += "'" + a + "' ";
    command += "2>&1";
    std::string output;
    int status = -1;
    if (FILE* pipe = ::popen(command.c_str(), "r")) {
        char buf[4096];
        std::size_t n = 0;
        while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
        status = ::pclose(pipe);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    CheckResult r;
    if (status != 0) {
        r.message = ErrorLine(output);
        if (r.message.empty()) r.message = Str("occnl-train --plugin failed (status ", status, ")");
        return r;
    }
    if (output.find("method " + method + "\n") == std::string::npos) {
        r.message = "registers no method '" + method + "'";
        return r;
    }
    r.ok = true;
    return r;
}

RunResult ScoreRun(const fs::path& run_dir, const PlannedRow& row, const Profile& profile,
                   const fs::path& pack, double seconds, int threads) {
    // The method section is left out: a plugin's method is known to occnl-train only.
    YAML::Node recorded =
        yaml::LoadText(io::ReadUntrustedText(run_dir / "config.yaml", kMaxRunJson),
                       (run_dir / "config.yaml").string());
    recorded.remove("method");
    const train::TrainConfig config = train::ParseTrainConfig(yaml::Dump(recorded), row.key);
    const fs::path predictions = run_dir / "train" / "predictions";
    // A sandboxed plugin wrote them: a link to the dataset's own voxels would score as perfect.
    CheckOwnTree(predictions, "a run's predictions are its own files");
    const auto gt = pack::OpenPackGroundTruth(pack, config.valid_sequences, config.valid_variant);
    const ClassTable& classes = io::DefaultClassTable();
    const eval::EvalReport report = eval::Evaluate(*gt, predictions, classes);
    io::WriteAtomic(run_dir / "scores.json",
                    eval::ReportJson(report, *gt, predictions, classes) + "\n");
    const json log =
        json::parse(io::ReadUntrustedText(run_dir / "train" / "log.json", kMaxRunJson));
    RunResult r;
    r.run_id = row.run_id;
    r.iou = 100 * report.scores.iou_completion;
    r.miou = 100 * report.scores.iou_mean;
    r.precision = 100 * report.scores.precision;
    r.recall = 100 * report.scores.recall;
    json cls = json::array();
    for (int c = 0; c < 20; ++c) {
        r.classes[static_cast<std::size_t>(c)] =
            100 * report.scores.classes[static_cast<std::size_t>(c)].iou;
        cls.push_back({{"id", c},
                       {"name", c == 0 ? "empty" : eval::OfficialClassName(classes, c)},
                       {"iou", r.classes[static_cast<std::size_t>(c)]}});
    }
    r.seconds = seconds;
    r.epochs = static_cast<int>(log.at("epochs").size());
    r.variant = row.variant;
    r.method = row.method;
    r.pack_id = log.at("pack");
    r.profile = profile.name;
    r.device = log.at("device");
    r.threads = threads;
    r.tool_version = Version();
    r.tool_commit = GitCommit();
    r.seed = config.seed;
    const std::string cfg = io::ReadUntrustedText(run_dir / "config.yaml", kMaxRunJson);
    WriteJson(run_dir / "result.json",
              {{"format", "occnl-bench-run"},
               {"run_id", r.run_id},
               {"variant", r.variant},
               {"method", r.method},
               {"seed", r.seed},
               {"iou", r.iou},
               {"miou", r.miou},
               {"precision", r.precision},
               {"recall", r.recall},
               {"class_iou", cls},
               {"frames_scored", report.frames_scored},
               {"seconds", r.seconds},
               {"epochs", r.epochs},
               {"scored_model", profile.predict_ema ? "ema" : "student"},
               {"pack_id", r.pack_id},
               {"profile", r.profile},
               {"device", r.device},
               {"threads", r.threads},
               {"config_sha256", HashText(cfg)},
               {"tool", {{"version", r.tool_version}, {"commit", r.tool_commit}}},
               {"finished", UtcNow()}});
    return r;
}

namespace {

// Records the plan (row -> run id) in rows.json so that a later change shows as stale. Several
// runners may share a results directory (the tasks of a Slurm array): the index is read, changed
// and written under an exclusive lock.
void RecordPlan(const fs::path& root, const std::vector<PlannedRow>& rows) {
    const FileLock index_lock(root / ".lock", true);
    json index = json::object();
    std::error_code ec;
    if (fs::exists(root / "rows.json", ec)) index = json::parse(io::ReadText(root / "rows.json"));
    // Each planned row's entries are replaced: its seeds now; no plain key of a results
    // directory from before seeds, and no seed that the row no longer has.
    for (const PlannedRow& r : rows) {
        index.erase(r.key);
        for (auto it = index.begin(); it != index.end();) {
            const std::optional<std::uint64_t> seed = SeedOfIndexKey(it.key(), r.key);
            const bool gone = seed && std::find(r.all_seeds.begin(), r.all_seeds.end(), *seed) ==
                                          r.all_seeds.end();
            it = gone ? index.erase(it) : std::next(it);
        }
    }
    for (const PlannedRow& r : rows) index[r.IndexKey()] = r.run_id;
    WriteJson(root / "rows.json", index);
}

// Appends the command line to a run's train.log, never through a link (a run directory may have
// been tampered with).
void AppendLogHeader(const fs::path& log, const std::vector<std::string>& argv) {
    std::string header = "# occnl-bench " + UtcNow() + ":";
    for (const std::string& a : argv) header += ' ' + a;
    header += "\n";
    const int fd =
        ::open(log.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0)
        Fail(io::ShortPath(log), ": cannot append (", std::strerror(errno), "; a link is refused)");
    const bool ok =
        ::write(fd, header.data(), header.size()) == static_cast<ssize_t>(header.size());
    ::close(fd);
    if (!ok) Fail(io::ShortPath(log), ": write failed");
}

// In the child: torchrun's variables for a multi-process run, the log as stdout and stderr, the
// thread count and the sandbox's file-size limit, then occnl-train. Never returns.
[[noreturn]] void ExecRank(const std::vector<std::string>& argv, const fs::path& rank_log, int rank,
                           int processes, int port, unsigned threads,
                           const RunnerOptions& options) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (processes > 1) {
        // torchrun's variables: occnl-train joins the others on this machine.
        ::setenv("RANK", std::to_string(rank).c_str(), 1);
        ::setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
        ::setenv("WORLD_SIZE", std::to_string(processes).c_str(), 1);
        ::setenv("MASTER_ADDR", "127.0.0.1", 1);
        ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
    }
    const int fd = ::open(rank_log.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW, 0644);
    if (fd < 0) ::_exit(126);  // a link where the log should be: refused
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
    ::setenv("OMP_NUM_THREADS",
             std::to_string(std::max(1u, threads / static_cast<unsigned>(processes))).c_str(), 1);
    if (options.sandbox && options.sandbox_file_bytes > 0) {
        struct rlimit lim {};
        lim.rlim_cur = lim.rlim_max = static_cast<rlim_t>(options.sandbox_file_bytes);
        ::setrlimit(RLIMIT_FSIZE, &lim);
    }
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "occnl-bench: cannot run %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
}

// SIGINT and SIGTERM set g_interrupted while it lives; the old handlers come back after.
class InterruptGuard {
  public:
    InterruptGuard() {
        struct sigaction sa {};
        sa.sa_handler = OnSignal;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, &old_int_);
        sigaction(SIGTERM, &sa, &old_term_);
        g_interrupted = 0;
    }
    ~InterruptGuard() {
        sigaction(SIGINT, &old_int_, nullptr);
        sigaction(SIGTERM, &old_term_, nullptr);
    }
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

  private:
    struct sigaction old_int_ {};
    struct sigaction old_term_ {};
};

// The runs of one RunRows call: the distinct runs still to do, trained `jobs` at a time (each
// under its lock, runs/ID/.lock, held until it ends: a run that another runner holds is left to
// it, and one that another runner finished meanwhile is skipped, so that runners sharing a
// results directory share out the work), each scored when its occnl-train ends.
class RunQueue {
  public:
    RunQueue(const Profile& profile, const std::vector<PlannedRow>& rows,
             const RunnerOptions& options, fs::path trainer)
        : profile_(profile),
          options_(options),
          root_(options.results),
          trainer_(std::move(trainer)),
          pack_(fs::absolute(options.pack)),
          input_(fs::absolute(options.input)),
          jobs_(std::max(1, options.jobs)),
          threads_(std::max(1u, AvailableCores() / static_cast<unsigned>(jobs_))),
          planned_(rows.size()) {
        std::set<std::string> seen;
        for (const PlannedRow& r : rows) {
            keys_of_[r.run_id].push_back(r.Label());
            if (!seen.insert(r.run_id).second) continue;
            if (StateOf(root_, r) == RunState::kDone) {
                ++already_;
                continue;
            }
            todo_.push_back(&r);
        }
        distinct_ = seen.size();
    }

    std::vector<std::string> Run();

  private:
    bool Take(const PlannedRow& r);
    std::vector<std::string> CommandLine(const fs::path& dir, bool resume);
    void Launch(const PlannedRow& row);
    void Finish(const Child& c, int status);
    std::string Score(const Child& c, std::string& problem);
    void Reap(Child& c, int& status);
    void StopAll();
    void Summarise();

    const Profile& profile_;
    const RunnerOptions& options_;
    const fs::path root_, trainer_, pack_, input_;
    const int jobs_;
    const unsigned threads_;
    const std::size_t planned_;
    std::size_t distinct_ = 0;
    int already_ = 0;
    std::vector<const PlannedRow*> todo_;
    std::map<std::string, std::vector<std::string>> keys_of_;  // run id -> the rows that use it
    std::map<std::string, std::unique_ptr<FileLock>> run_locks_;
    std::vector<std::string> busy_, failed_;
    bool cannot_start_ = false;
    std::vector<Child> running_;
    std::map<pid_t, int> reaped_;  // statuses of ranks > 0 that ended before their rank 0
    std::size_t next_ = 0;
    int finished_ = 0, skipped_ = 0;
    double finished_seconds_ = 0.0;
    Stopwatch clock_;
};

bool RunQueue::Take(const PlannedRow& r) {
    io::MakeDirectories(RunDir(root_, r.run_id));
    auto lock = std::make_unique<FileLock>(RunDir(root_, r.run_id) / ".lock", false);
    if (!lock->Held()) {
        busy_.push_back(r.Label());
        return false;
    }
    if (StateOf(root_, r) == RunState::kDone) return false;
    run_locks_[r.run_id] = std::move(lock);
    return true;
}

// occnl-train's command line for a run, inside bubblewrap when the runner sandboxes.
std::vector<std::string> RunQueue::CommandLine(const fs::path& dir, bool resume) {
    const fs::path train_dir = dir / "train";
    std::vector<std::string> command_line = {trainer_.string(),
                                             std::string("--config"),
                                             (dir / "config.yaml").string(),
                                             std::string("--pack"),
                                             fs::absolute(pack_).string(),
                                             std::string("--input"),
                                             fs::absolute(input_).string(),
                                             std::string("--out"),
                                             train_dir.string(),
                                             std::string("--device"),
                                             profile_.device,
                                             std::string("--predict")};
    if (profile_.predict_ema) command_line.push_back("--predict-ema");
    if (resume) command_line.push_back("--resume");
    for (const std::string& a : options_.train_args) command_line.push_back(a);
    std::vector<std::string> argv;
    if (options_.sandbox) {
        io::MakeDirectories(train_dir);
        std::vector<fs::path> readable = SandboxReadable(trainer_, command_line);
        readable.push_back(dir / "config.yaml");
        argv = SandboxArgs(train_dir, readable, options_.sandbox_seconds);
    }
    for (const std::string& a : command_line) argv.push_back(a);
    return argv;
}

void RunQueue::Launch(const PlannedRow& row) {
    if (!Take(row)) {
        ++skipped_;
        return;
    }
    std::error_code ec;
    const fs::path dir = fs::absolute(RunDir(root_, row.run_id));
    io::MakeDirectories(dir);
    io::WriteAtomic(dir / "config.yaml", row.config_yaml);
    fs::remove(dir / "failed.json", ec);
    const fs::path train_dir = dir / "train";
    // Predictions are rewritten by every invocation (this runner's own files).
    fs::remove_all(train_dir / "predictions", ec);
    const bool resume = fs::exists(train_dir / "checkpoints" / "last.pt", ec);
    double previous = 0.0;
    if (fs::exists(dir / "seconds", ec)) previous = std::stod(io::ReadText(dir / "seconds"));
    const std::vector<std::string> argv = CommandLine(dir, resume);
    const fs::path log = dir / "train.log";
    AppendLogHeader(log, argv);
    const int epochs_before = EpochsRecorded(train_dir);
    std::fflush(stdout);
    const int processes = std::max(1, profile_.processes);
    const int port = processes > 1 ? FreePort() : 0;
    Child c;
    for (int rank = processes - 1; rank >= 0; --rank) {
        const fs::path rank_log = rank == 0 ? log : dir / Str("train.rank", rank, ".log");
        const pid_t pid = ::fork();
        if (pid < 0) Fail("cannot start occnl-train: ", std::strerror(errno));
        if (pid == 0) ExecRank(argv, rank_log, rank, processes, port, threads_, options_);
        if (rank > 0)
            c.ranks.push_back(pid);
        else
            c.pid = pid;
    }
    c.run_id = row.run_id;
    c.row = &row;
    c.clock.Restart();
    c.previous_seconds = previous;
    running_.push_back(c);
    if (!options_.quiet) {
        std::printf("occnl-bench: [%d/%zu] %s %s (run %s)%s\n",
                    finished_ + static_cast<int>(running_.size()), todo_.size(),
                    resume ? "resuming" : "starting", row.Label().c_str(), row.run_id.c_str(),
                    resume ? Str(" from epoch ", epochs_before + 1).c_str() : "");
        std::fflush(stdout);
    }
}

// A run whose occnl-train exited 0: its folders checked, scored, its predictions and older
// checkpoints removed. Returns the progress line; sets `problem` when scoring failed.
std::string RunQueue::Score(const Child& c, std::string& problem) {
    const fs::path dir = RunDir(root_, c.run_id);
    const double seconds = c.previous_seconds + c.clock.Seconds();
    std::error_code ec;
    try {
        // Before anything is scored or removed: the folders are the run's own.
        CheckRunFolders(dir / "train");
        const RunResult r =
            ScoreRun(dir, *c.row, profile_, pack_, seconds, static_cast<int>(threads_));
        if (!options_.keep_predictions) fs::remove_all(dir / "train" / "predictions", ec);
        KeepLastCheckpoint(dir / "train" / "checkpoints");
        return Str("IoU ", std::round(r.iou * 100) / 100, " mIoU ", std::round(r.miou * 100) / 100);
    } catch (const std::exception& e) {
        problem = Str("scoring failed: ", e.what());
        return "";
    }
}

void RunQueue::Finish(const Child& c, int status) {
    const fs::path dir = RunDir(root_, c.run_id);
    // The run's lock, released when this returns (after its result or failure is written).
    const std::unique_ptr<FileLock> held = std::move(run_locks_[c.run_id]);
    run_locks_.erase(c.run_id);
    const double seconds = c.previous_seconds + c.clock.Seconds();
    io::WriteAtomic(dir / "seconds", Str(seconds, "\n"));
    std::string line;
    std::string problem;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        line = Score(c, problem);
    } else if (WIFSIGNALED(status)) {
        problem = Str("occnl-train killed by signal ", WTERMSIG(status));
    } else {
        problem = Str("occnl-train exited with status ", WEXITSTATUS(status));
        // 127: the program could not be started (see ExecRank): every other run would fail the
        // same way, so none is started.
        if (WEXITSTATUS(status) == 127) cannot_start_ = true;
    }
    ++finished_;
    if (!problem.empty()) {
        const std::string tail = Tail(dir / "train.log", 20);
        WriteJson(dir / "failed.json", {{"run_id", c.run_id},
                                        {"rows", keys_of_[c.run_id]},
                                        {"problem", problem},
                                        {"error", ErrorLine(tail)},
                                        {"log_tail", tail},
                                        {"when", UtcNow()}});
        for (const std::string& k : keys_of_[c.run_id]) failed_.push_back(k);
        line = "FAILED: " + problem + ": " + ErrorLine(tail);
    } else {
        finished_seconds_ += seconds - c.previous_seconds;
    }
    if (!options_.quiet) {
        const int left = static_cast<int>(todo_.size()) - finished_ - skipped_;
        std::string eta;
        if (left > 0 && finished_seconds_ > 0) {
            const double per = clock_.Seconds() / static_cast<double>(finished_);
            eta = ", ETA " + Minutes(per * left);
        }
        std::printf("occnl-bench: [%d/%zu] %s %s in %s: %s (%d left%s)\n", finished_, todo_.size(),
                    problem.empty() ? "done" : "failed", c.row->Label().c_str(),
                    Minutes(seconds).c_str(), line.c_str(), left, eta.c_str());
        std::fflush(stdout);
    }
}

// The other ranks end with rank 0 (or within their time-out when it failed: they are stopped);
// a rank that failed fails the run.
void RunQueue::Reap(Child& c, int& status) {
    for (const pid_t r : c.ranks) {
        if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) ::kill(r, SIGTERM);
        int rs = 0;
        if (const auto done = reaped_.find(r); done != reaped_.end()) {
            rs = done->second;
            reaped_.erase(done);
        } else {
            while (::waitpid(r, &rs, 0) < 0 && errno == EINTR) {
            }
        }
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0 &&
            !(WIFEXITED(rs) && WEXITSTATUS(rs) == 0))
            status = rs;
    }
}

// Interrupted: every running occnl-train is stopped; its checkpoints stay, the next run resumes.
void RunQueue::StopAll() {
    for (const Child& c : running_) {
        ::kill(c.pid, SIGTERM);
        for (const pid_t r : c.ranks) ::kill(r, SIGTERM);
    }
    for (const Child& c : running_) {
        int status = 0;
        ::waitpid(c.pid, &status, 0);
        for (const pid_t r : c.ranks) ::waitpid(r, &status, 0);
        io::WriteAtomic(RunDir(root_, c.run_id) / "seconds",
                        Str(c.previous_seconds + c.clock.Seconds(), "\n"));
    }
}

void RunQueue::Summarise() {
    if (options_.quiet) return;
    if (!busy_.empty()) {
        std::printf("occnl-bench: %zu runs were being trained by another occnl-bench (left to it):",
                    busy_.size());
        for (const std::string& b : busy_) std::printf(" %s", b.c_str());
        std::printf("\n");
    }
    std::printf("occnl-bench: %d runs in %s, %zu rows failed\n", finished_,
                Minutes(clock_.Seconds()).c_str(), failed_.size());
}

std::vector<std::string> RunQueue::Run() {
    if (!options_.quiet)
        std::printf(
            "occnl-bench: %zu rows, %zu distinct runs: %d done, %zu to run (%d at a time, "
            "%u threads each) in %s\n",
            planned_, distinct_, already_, todo_.size(), jobs_, threads_, root_.c_str());
    std::fflush(stdout);
    const InterruptGuard guard;
    clock_.Restart();
    while ((next_ < todo_.size() || !running_.empty()) && g_interrupted == 0) {
        while (next_ < todo_.size() && static_cast<int>(running_.size()) < jobs_ &&
               g_interrupted == 0 && !cannot_start_)
            Launch(*todo_[next_++]);
        if (running_.empty()) break;
        int status = 0;
        const pid_t pid = ::waitpid(-1, &status, 0);
        if (pid < 0) {
            if (errno == EINTR) continue;
            break;
        }
        const auto it = std::find_if(running_.begin(), running_.end(),
                                     [&](const Child& c) { return c.pid == pid; });
        if (it == running_.end()) {
            reaped_[pid] = status;  // a rank > 0 of a multi-process run, ended first
            continue;
        }
        Child c = *it;
        running_.erase(it);
        Reap(c, status);
        if (g_interrupted != 0) {
            // Interrupted while this one ran: its checkpoints stay, the next run resumes.
            io::WriteAtomic(RunDir(root_, c.run_id) / "seconds",
                            Str(c.previous_seconds + c.clock.Seconds(), "\n"));
            continue;
        }
        Finish(c, status);
    }
    if (g_interrupted != 0) {
        StopAll();
        Fail("interrupted: ", todo_.size() - static_cast<std::size_t>(finished_),
             " runs not finished; the same command resumes them from their checkpoints");
    }
    if (cannot_start_)
        Fail("cannot run ", trainer_.string(), " (see the failed run's train.log); ",
             todo_.size() - next_, " runs were not started");
    Summarise();
    return failed_;
}

}  // namespace

std::vector<std::string> RunRows(const Profile& profile, const std::vector<PlannedRow>& rows,
                                 const RunnerOptions& options) {
    OpenResults(options.results, profile, true, {options.pack, options.input});
    fs::path trainer = FindTrainer(options.trainer);
    RecordPlan(options.results, rows);
    return RunQueue(profile, rows, options, std::move(trainer)).Run();
}

}  // namespace occ::bench
