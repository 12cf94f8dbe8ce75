// Method plugins built against the installed OccNL package (the fixture
// tests/benchmark/build_plugins.sh): the example GCE method is submitted, trained in the sandbox
// and ranked; a hostile plugin's attempts to write outside its run directory and to open a socket
// succeed without the sandbox and fail inside it.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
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
    for (const bool sandbox : {false, true}) {
        const std::string name = sandbox ? "sandboxed" : "trusted";
        const fs::path target = d / (name + "-escaped.txt");
        WriteText(d / (name + ".yaml"), "method: {name: escape, write_to: " + target.string() +
                                            ", port: " + std::to_string(listener.port) + "}\n");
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
            EXPECT_NE(log.find("escape: write refused"), std::string::npos) << log;
            EXPECT_NE(log.find("escape: connect refused"), std::string::npos) << log;
            EXPECT_FALSE(fs::exists(target));
        } else {
            EXPECT_NE(log.find("escape: write ok"), std::string::npos) << log;
            EXPECT_NE(log.find("escape: connect ok"), std::string::npos) << log;
            EXPECT_TRUE(fs::exists(target));
        }
    }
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
    for (const std::string mode : {"checkpoints-link", "fifo-log"}) {
        WriteText(d / (mode + ".yaml"),
                  "method: {name: sabotage, mode: " + mode + ", target: " + host.string() + "}\n");
        const fs::path results = d / mode;
        // `timeout`: before the fix the FIFO blocked the runner for ever.
        const RunResult r =
            RunProgram("timeout 300 " + std::string(OCCNL_BENCH_PATH),
                       "submit --name " + mode + " --plugin " + Plugin("escape").string() +
                           " --method-name sabotage --method " + (d / (mode + ".yaml")).string() +
                           " --sandbox" + Common(profile, results));
        EXPECT_EQ(r.code, 1) << mode << ": " << r.output;
        const std::string why = mode == "fifo-log"
                                    ? "train/log.json: not a regular file"
                                    : "train/checkpoints: not the run's own directory";
        EXPECT_NE(r.output.find(why), std::string::npos) << mode << ": " << r.output;
        EXPECT_FALSE(fs::exists(results / "leaderboard/entries" / (mode + ".json")));
    }
    EXPECT_TRUE(fs::exists(host / "thesis.tex"));
    EXPECT_TRUE(fs::exists(host / "model.pt"));
}

}  // namespace
}  // namespace occ::test
