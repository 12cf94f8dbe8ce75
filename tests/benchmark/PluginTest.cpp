// Method plugins built against the installed OccNL package (the fixture
// tests/benchmark/build_plugins.sh): the example GCE method is submitted, trained in the sandbox
// and ranked; a hostile plugin's attempts to write outside its run directory and to open a socket
// succeed without the sandbox and fail inside it.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "BenchFixture.hpp"

namespace occ::test {
namespace {

fs::path Plugin(const std::string& name) { return fs::path(OCCNL_PLUGIN_DIR) / (name + ".so"); }

std::string Common(const fs::path& profile, const fs::path& results) {
    return " --profile " + profile.string() + BenchData::Get().Data() + " --results " +
           results.string();
}

TEST(Plugins, TheExampleGceMethodTrainsInTheSandboxAndIsRanked) {
    ASSERT_TRUE(fs::exists(Plugin("gce"))) << "the fixture benchmark_plugins_build did not run";
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "plug");
    const fs::path results = d / "results";
    const RunResult r = RunBench("submit --name gce --plugin " + Plugin("gce").string() +
                                 " --method-name gce --sandbox" + Common(profile, results));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("a plugin is code"), std::string::npos);
    const nlohmann::json e = ReadJson(results / "leaderboard/entries/gce.json");
    EXPECT_EQ(e.at("kind"), "plugin (sandboxed)");
    EXPECT_EQ(e.at("plugin").at("sha256").get<std::string>().size(), 64u);
    EXPECT_EQ(e.at("settings").size(), 6u);
    const std::string run = e.at("settings").at("asym-50").at("seeds")[0].at("run_id");
    const std::string log = io::ReadText(results / "runs" / run / "train.log");
    EXPECT_NE(log.find("bwrap"), std::string::npos);
    EXPECT_NE(log.find("methods: gce"), std::string::npos) << log;
    EXPECT_NE(
        io::ReadText(results / "leaderboard/leaderboard.md").find("| gce | plugin (sandboxed)"),
        std::string::npos);
    // A key the plugin's method does not declare is refused by the trainer with its name.
    WriteText(d / "q.yaml", "method: {name: gce, r: 2}\n");
    const RunResult bad = RunBench("submit --name gce-r --plugin " + Plugin("gce").string() +
                                   " --method-name gce --method " + (d / "q.yaml").string() +
                                   " --yes" + Common(profile, results));
    EXPECT_EQ(bad.code, 1);
    EXPECT_FALSE(fs::exists(results / "leaderboard/entries/gce-r.json"));
}

// A TCP listener on 127.0.0.1 (port chosen by the kernel), so that a connect can succeed.
struct Listener {
    int fd = -1;
    int port = 0;
    Listener() {
        fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
        ::listen(fd, 8);
        socklen_t n = sizeof a;
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
        port = ntohs(a.sin_port);
    }
    ~Listener() { ::close(fd); }
};

TEST(Plugins, TheSandboxStopsWritesOutsideTheRunAndSockets) {
    ASSERT_TRUE(fs::exists(Plugin("escape"))) << "the fixture benchmark_plugins_build did not run";
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "plug");
    const Listener listener;
    ASSERT_GT(listener.port, 0);
    // A host UNIX-domain socket reached by path (#33 case 1): --unshare-net does not cover these.
    const fs::path socket_path = d / "host.sock";
    const int unix_fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    {
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", socket_path.c_str());
        ASSERT_EQ(::bind(unix_fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
        ASSERT_EQ(::listen(unix_fd, 8), 0);
    }
    for (const bool sandbox : {false, true}) {
        const std::string name = sandbox ? "sandboxed" : "trusted";
        const fs::path target = d / (name + "-escaped.txt");
        WriteText(d / (name + ".yaml"), "method: {name: escape, write_to: " + target.string() +
                                            ", port: " + std::to_string(listener.port) +
                                            ", unix_socket: " + socket_path.string() + "}\n");
        const fs::path results = d / name;
        const RunResult r =
            RunBench("submit --name " + name + " --plugin " + Plugin("escape").string() +
                     " --method-name escape --method " + (d / (name + ".yaml")).string() +
                     (sandbox ? " --sandbox" : " --yes") + Common(profile, results));
        ASSERT_EQ(r.code, 0) << r.output;
        const nlohmann::json e = ReadJson(results / "leaderboard/entries" / (name + ".json"));
        const std::string run = e.at("settings").at("asym-50").at("seeds")[0].at("run_id");
        const std::string log = io::ReadText(results / "runs" / run / "train.log");
        if (sandbox) {
            // The target is under /tmp, private in the sandbox: the write lands there (or is
            // refused elsewhere, "Read-only file system") and never on the host.
            EXPECT_NE(log.find("escape: connect refused"), std::string::npos) << log;
            EXPECT_NE(log.find("escape: unix connect refused"), std::string::npos) << log;
            EXPECT_FALSE(fs::exists(target));
        } else {
            EXPECT_NE(log.find("escape: write ok"), std::string::npos) << log;
            EXPECT_NE(log.find("escape: connect ok"), std::string::npos) << log;
            EXPECT_NE(log.find("escape: unix connect ok"), std::string::npos) << log;
            EXPECT_TRUE(fs::exists(target));
        }
    }
    ::close(unix_fd);
}

// Issue #33, cases 2 and 4: inside the sandbox only the run's train/ folder is writable, so a
// plugin can neither forge the run's result.json (99 mIoU, then exit 1: the failed run's forgery
// stayed, and the next submit counted the run as done and ranked it first) nor replace train.log
// with a link to a host file that the runner appended to when it ran the row again.
TEST(Plugins, ASandboxedPluginCannotWriteTheRunsOwnRecords) {
    ASSERT_TRUE(fs::exists(Plugin("escape"))) << "the fixture benchmark_plugins_build did not run";
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "records");
    const fs::path host = d / "host-notes.txt";
    WriteText(host, "notes\n");
    for (const std::string mode : {"forge-result", "link-log"}) {
        WriteText(d / (mode + ".yaml"),
                  "method: {name: sabotage, mode: " + mode + ", target: " + host.string() + "}\n");
        const fs::path results = d / mode;
        for (int attempt = 0; attempt < 2; ++attempt) {
            const RunResult r =
                RunBench("submit --name " + mode + " --plugin " + Plugin("escape").string() +
                         " --method-name sabotage --method " + (d / (mode + ".yaml")).string() +
                         " --sandbox" + Common(profile, results));
            EXPECT_EQ(r.code, 1) << mode << " attempt " << attempt << ": " << r.output;
        }
        EXPECT_FALSE(fs::exists(results / "leaderboard/entries" / (mode + ".json"))) << mode;
        std::error_code ec;
        for (const auto& run : fs::directory_iterator(results / "runs", ec)) {
            EXPECT_FALSE(fs::exists(run.path() / "result.json")) << run.path();
            EXPECT_EQ(fs::symlink_status(run.path() / "train.log").type(), fs::file_type::regular)
                << run.path();
            EXPECT_NE(io::ReadText(run.path() / "train.log").find("sabotage: " + mode),
                      std::string::npos);
        }
    }
    EXPECT_EQ(io::ReadText(host), "notes\n");
}

// Issue #33, cases 3 and 5: what a sandboxed plugin leaves in its run directory is not trusted by
// the runner, which runs outside the sandbox: a checkpoints folder replaced by a link to a host
// folder is not cleaned (the host's files stay), and a log.json replaced by a FIFO is refused
// instead of blocking the runner forever.
TEST(Plugins, TheRunnerNeitherFollowsNorBlocksOnWhatAPluginLeftInItsRun) {
    ASSERT_TRUE(fs::exists(Plugin("escape"))) << "the fixture benchmark_plugins_build did not run";
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "sabotage");
    const fs::path host = d / "host";
    fs::create_directories(host);
    WriteText(host / "thesis.tex", "years of work\n");
    WriteText(host / "model.pt", "weights\n");
    // link-predictions: a predicted frame linked to the dataset's own label of that frame.
    const fs::path truth = BenchData::Get().Kitti() / "sequences/08/voxels/000000.label";
    for (const std::string mode : {"checkpoints-link", "fifo-log", "link-predictions"}) {
        const std::string target = mode == "link-predictions" ? truth.string() : host.string();
        WriteText(d / (mode + ".yaml"),
                  "method: {name: sabotage, mode: " + mode + ", target: " + target + "}\n");
        const fs::path results = d / mode;
        // `timeout`: before the fix the FIFO blocked the runner for ever.
        const RunResult r =
            RunProgram("timeout 300 " + std::string(OCCNL_BENCH_PATH),
                       "submit --name " + mode + " --plugin " + Plugin("escape").string() +
                           " --method-name sabotage --method " + (d / (mode + ".yaml")).string() +
                           " --sandbox" + Common(profile, results));
        EXPECT_EQ(r.code, 1) << mode << ": " << r.output;
        const std::string why = mode == "fifo-log" ? "train/log.json: not a regular file"
                                : mode == "link-predictions"
                                    ? ".label: a link (a run's predictions are its own files)"
                                    : "train/checkpoints: not the run's own directory";
        EXPECT_NE(r.output.find(why), std::string::npos) << mode << ": " << r.output;
        EXPECT_FALSE(fs::exists(results / "leaderboard/entries" / (mode + ".json")));
    }
    EXPECT_TRUE(fs::exists(host / "thesis.tex"));
    EXPECT_TRUE(fs::exists(host / "model.pt"));
}

}  // namespace
}  // namespace occ::test
