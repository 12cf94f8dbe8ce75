// Multi-process training over c10d (Gloo, localhost), end to end through occnl-train: two
// processes with batch 1 each reach the parameters of one process that averages the same two
// per-sample gradients itself (gradient accumulation, batch 1: BatchNorm sees one sample in both);
// rank 1 writes nothing; a rank killed mid-run fails the other within its time-out, and the run
// resumes as one process.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "Distributed.hpp"
#include "ProtoOccFixture.hpp"
#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A port nobody listens on now (the kernel's pick for port 0).
int FreePort() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t n = sizeof a;
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
    ::close(s);
    return ntohs(a.sin_port);
}

// Starts `occnl-train args` with `env` (VAR=value words) in the background, output to `log`.
pid_t Start(const std::string& env, const std::string& args, const fs::path& log) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        const std::string cmd = "exec env " + env + " " + OCCNL_TRAIN_PATH + " " + args + " > " +
                                log.string() + " 2>&1";
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    return pid;
}

// The exit status of `pid`, or -1 when it has not ended within `seconds` (it is then killed).
int Wait(pid_t pid, double seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
        if (::waitpid(pid, &status, WNOHANG) == pid)
            return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return -1;
}

// Every tensor of a checkpoint's sub-archive `part` ("model", "ema"), by its dotted name. The
// checkpoint's first line (OCCNL-CHECKPOINT ...) is skipped; the rest is LibTorch's archive.
void Collect(torch::serialize::InputArchive& a, const std::string& prefix,
             std::map<std::string, torch::Tensor>& out) {
    for (const std::string& k : a.keys()) {
        torch::Tensor t;
        if (a.try_read(k, t)) {
            out[prefix + k] = t;
            continue;
        }
        torch::serialize::InputArchive sub;
        if (a.try_read(k, sub)) Collect(sub, prefix + k + ".", out);
    }
}

std::map<std::string, torch::Tensor> Tensors(const fs::path& checkpoint, const std::string& part) {
    const std::string file = io::ReadText(checkpoint);
    std::istringstream payload(file.substr(file.find('\n') + 1));
    torch::serialize::InputArchive archive;
    archive.load_from(payload);
    torch::serialize::InputArchive sub;
    archive.read(part, sub);
    std::map<std::string, torch::Tensor> out;
    Collect(sub, "", out);
    return out;
}

bool IsRunningStatistic(const std::string& name) {
    return name.find("running_") != std::string::npos ||
           name.find("num_batches") != std::string::npos;
}

class Distributed : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = test::PackData::Get().Root();
        pack::BuildOptions o;
        o.variants = {"refined", "asym-90"};
        pack::BuildPack(root_, d_ / "pack", test::PackData::Get().MakeRecipe(),
                        io::DefaultClassTable(), o);
    }
    // A configuration of `epochs` epochs of batch 1 on four frames (flips on, so each sample's
    // flips must follow it to its rank), validated on two frames.
    fs::path Config(const std::string& name, int epochs, const std::string& extra,
                    const std::string& method = "base") {
        const fs::path p = d_ / (name + ".yaml");
        test::WriteText(p, "name: " + name +
                               "\n"
                               "data: {train_variant: asym-90, train_sequences: [0], "
                               "valid_sequences: [8], downsample: 2,\n"
                               "       workers: 0, max_train_frames: 4, max_valid_frames: 2}\n"
                               "train: {epochs: " +
                               std::to_string(epochs) +
                               ", batch_size: 1, lr: 0.003, threads: 1, lr_steps: [50]" + extra +
                               "}\n"
                               "method: {name: " +
                               method + "}\n");
        return p;
    }
    std::string Args(const fs::path& config, const fs::path& out) const {
        return "--config " + config.string() + " --pack " + (d_ / "pack").string() + " --input " +
               root_.string() + " --out " + out.string();
    }
    /// Trains `config` as two ranks into `out0` (rank 0) and `out1`, and expects both to succeed;
    /// their output goes to LOG.0 and LOG.1.
    void TwoRanks(const fs::path& config, const fs::path& out0, const fs::path& out1,
                  const std::string& log) {
        const int port = FreePort();
        const pid_t r0 =
            Start(RankEnv(0, port), Args(config, out0) + " --dist-timeout 60", d_ / (log + ".0"));
        const pid_t r1 =
            Start(RankEnv(1, port), Args(config, out1) + " --dist-timeout 60", d_ / (log + ".1"));
        const int c0 = Wait(r0, 300), c1 = Wait(r1, 300);
        ASSERT_EQ(c0, 0) << io::ReadText(d_ / (log + ".0"));
        ASSERT_EQ(c1, 0) << io::ReadText(d_ / (log + ".1"));
    }
    static std::string RankEnv(int rank, int port) {
        return "RANK=" + std::to_string(rank) + " WORLD_SIZE=2 LOCAL_RANK=" + std::to_string(rank) +
               " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " OMP_NUM_THREADS=1";
    }
    test::TempDir d_;
    fs::path root_;
};

TEST_F(Distributed, TwoProcessesEqualOneAveragingTheTwoPerSampleGradients) {
    {
        const std::string method = "base";
        const fs::path two = Config(method + "-two", 2, "", method);
        const fs::path one = Config(method + "-one", 2, ", accumulate: 2", method);
        const fs::path a = d_ / (method + "-a"), b = d_ / (method + "-b-rank1"),
                       c = d_ / (method + "-c");
        TwoRanks(two, a, b, "r");
        if (HasFatalFailure()) return;
        EXPECT_NE(io::ReadText(d_ / "r.1").find("rank 1 of 2"), std::string::npos);
        // Rank 1 was given its own --out: it wrote nothing there.
        EXPECT_FALSE(fs::exists(b)) << "rank 1 wrote its run directory";

        const test::RunResult single = test::RunProgram(
            std::string("env OMP_NUM_THREADS=1 ") + OCCNL_TRAIN_PATH, Args(one, c));
        ASSERT_EQ(single.code, 0) << single.output;

        // The same parameters (student and EMA teacher) to float tolerance; BatchNorm's running
        // statistics differ by construction (averaged over ranks vs updated twice), so they are
        // not compared.
        for (const std::string part : {"model", "ema"}) {
            const auto pa = Tensors(a / "checkpoints/last.pt", part);
            const auto pc = Tensors(c / "checkpoints/last.pt", part);
            ASSERT_EQ(pa.size(), pc.size());
            int compared = 0;
            for (const auto& [name, t] : pa) {
                if (IsRunningStatistic(name)) continue;
                ASSERT_TRUE(pc.count(name)) << name;
                const double scale = t.abs().max().item<double>() + 1e-6;
                const double diff = (t - pc.at(name)).abs().max().item<double>();
                EXPECT_LE(diff, 1e-4 * scale + 1e-6) << part << " " << name;
                ++compared;
            }
            EXPECT_GT(compared, 10);
            // ... and they moved: two steps per epoch of two samples each changed every weight.
            const auto initial = Tensors(a / "checkpoints/epoch-1.pt", part);
            double moved = 0;
            for (const auto& [name, t] : pa)
                if (!IsRunningStatistic(name))
                    moved = std::max(moved, (t - initial.at(name)).abs().max().item<double>());
            EXPECT_GT(moved, 1e-5) << part;
        }
        // Sharded validation: the same checkpoint scored by two ranks (one frame each, confusion
        // matrices summed) and by one process gives the same numbers, to the last digit.
        const auto validate = [&](int processes) {
            const std::string args = Args(two, a) + " --resume --validate-only --dist-timeout 60";
            if (processes == 1)
                return test::RunProgram(std::string("env OMP_NUM_THREADS=1 ") + OCCNL_TRAIN_PATH,
                                        args)
                    .output;
            const int vport = FreePort();
            const pid_t v0 = Start(RankEnv(0, vport), args, d_ / "v0.log");
            const pid_t v1 = Start(RankEnv(1, vport), args, d_ / "v1.log");
            EXPECT_EQ(Wait(v1, 120), 0) << io::ReadText(d_ / "v1.log");
            EXPECT_EQ(Wait(v0, 120), 0) << io::ReadText(d_ / "v0.log");
            return io::ReadText(d_ / "v0.log");
        };
        const std::string before = io::ReadText(a / "log.json");
        const auto line = [](const std::string& out) {
            const auto at = out.find("epoch 2 checkpoint on ");
            return at == std::string::npos ? out : out.substr(out.find(':', at));
        };
        const std::string v2 = validate(2), v1 = validate(1);
        EXPECT_NE(v2.find("epoch 2 checkpoint on 2 process(es): valid IoU "), std::string::npos)
            << v2;
        EXPECT_NE(v1.find("epoch 2 checkpoint on 1 process(es): valid IoU "), std::string::npos)
            << v1;
        EXPECT_EQ(line(v2), line(v1));
        EXPECT_EQ(io::ReadText(a / "log.json"), before);  // --validate-only wrote nothing

        // The logs agree: the averaged losses, two optimizer steps of 4 samples per epoch.
        const json la = json::parse(io::ReadText(a / "log.json")),
                   lc = json::parse(io::ReadText(c / "log.json"));
        EXPECT_EQ(la["processes"], 2);
        EXPECT_EQ(lc["processes"], 1);
        ASSERT_EQ(la["epochs"].size(), 2u);
        for (std::size_t e = 0; e < 2; ++e) {
            const json& ea = la["epochs"][e];
            const json& ec = lc["epochs"][e];
            EXPECT_EQ(ea["steps"], 2);
            EXPECT_EQ(ec["steps"], 2);
            EXPECT_NEAR(ea["loss"].get<double>(), ec["loss"].get<double>(),
                        1e-4 * ec["loss"].get<double>());
            // Validation ran on both (each rank scored one of the two frames). Its numbers are
            // not compared: they use BatchNorm's running statistics, which differ here by
            // construction, and an early model's argmax flips with them.
            EXPECT_TRUE(ea.contains("valid"));
            EXPECT_GE(ea["sync_seconds"].get<double>(), 0.0);
        }
    }
}

// The methods with state (DPR-Occ's prototype bank, fed by both ranks' batches; SNTD's
// snapshots) keep it identical on every rank: the trainer compares a digest of the whole state
// (student, teacher, optimizer, method) across ranks after every epoch and fails on a difference.
TEST_F(Distributed, MethodStateStaysIdenticalAcrossRanks) {
    for (const std::string method : {"dpr-occ, warmup_epochs: 1", "sntd"}) {
        SCOPED_TRACE(method);
        const fs::path config = Config("state", 3, "", method);
        const fs::path run = d_ / ("state-" + std::to_string(FreePort()));
        TwoRanks(config, run, run, "s");
        if (HasFatalFailure()) return;
        const json l = json::parse(io::ReadText(run / "log.json"));
        ASSERT_EQ(l["epochs"].size(), 3u);
        EXPECT_EQ(l["epochs"][2]["processes"], 2);
        EXPECT_FALSE(l["epochs"][2]["terms"].empty());
    }
}

TEST_F(Distributed, TheCameraModelsRanksKeepOneModel) {
    // ProtoOcc's decoder moves its prototype bank inside the forward, each rank on its own batch:
    // the bank is averaged over the ranks with the gradients (the trainer's state check would fail
    // the run after the first epoch otherwise).
    const fs::path config = d_ / "cam.yaml";
    test::WriteText(
        config, test::TinyProtoOccYaml("asym-90", "method: {name: dpr-occ, warmup_epochs: 1}\n"));
    const fs::path run = d_ / "cam";
    TwoRanks(config, run, run, "cam");
    if (HasFatalFailure()) return;
    const json l = json::parse(io::ReadText(run / "log.json"));
    ASSERT_EQ(l["epochs"].size(), 2u);
    EXPECT_EQ(l["epochs"][1]["processes"], 2);
    EXPECT_TRUE(l["epochs"][1]["terms"].contains("pll"));
}

TEST_F(Distributed, AKilledRankFailsTheOtherWithinTheTimeOutAndTheRunResumesAsOneProcess) {
    const fs::path config = Config("kill", 8, "");
    const int port = FreePort();
    const fs::path run = d_ / "run";
    const pid_t r0 =
        Start(RankEnv(0, port), Args(config, run) + " --dist-timeout 20", d_ / "r0.log");
    const pid_t r1 =
        Start(RankEnv(1, port), Args(config, run) + " --dist-timeout 20", d_ / "r1.log");
    bool checkpointed = false;
    for (int i = 0; i < 6000 && !checkpointed; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        checkpointed = fs::exists(run / "checkpoints/epoch-1.pt");
    }
    ::kill(r1, SIGKILL);
    ::waitpid(r1, nullptr, 0);
    ASSERT_TRUE(checkpointed) << io::ReadText(d_ / "r0.log");
    const auto t0 = std::chrono::steady_clock::now();
    const int code = Wait(r0, 60);
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string log = io::ReadText(d_ / "r0.log");
    EXPECT_EQ(code, 1) << log;  // an error, not a hang (-1) or a crash
    EXPECT_LT(waited, 40.0) << log;
    EXPECT_NE(log.find("occnl-train: error: "), std::string::npos) << log;
    EXPECT_NE(log.find("rank 0 of 2"), std::string::npos) << log;
    // One line of reason, no LibTorch backtrace.
    EXPECT_EQ(log.find("Exception raised from"), std::string::npos) << log;

    // Resumed by one process to the end.
    const test::RunResult resumed = test::RunProgram(
        std::string("env OMP_NUM_THREADS=1 ") + OCCNL_TRAIN_PATH, Args(config, run) + " --resume");
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    const json l = json::parse(io::ReadText(run / "log.json"));
    ASSERT_EQ(l["epochs"].size(), 8u);
    EXPECT_EQ(l["epochs"][0]["processes"], 2);
    EXPECT_EQ(l["epochs"][7]["processes"], 1);
    EXPECT_EQ(l["epochs"][7]["steps"], 4);  // four frames of batch 1 on one process
}

TEST(DistributedEnv, TorchrunAndSlurmVariables) {
    const auto with = [](const std::map<std::string, std::string>& vars) {
        for (const char* v :
             {"RANK", "WORLD_SIZE", "LOCAL_RANK", "MASTER_ADDR", "MASTER_PORT", "SLURM_PROCID",
              "SLURM_NTASKS", "SLURM_LOCALID", "SLURM_JOB_ID", "SLURM_JOB_NUM_NODES"})
            ::unsetenv(v);
        for (const auto& [k, v] : vars) ::setenv(k.c_str(), v.c_str(), 1);
    };
    with({});
    EXPECT_EQ(DistEnvFromEnvironment().world, 1);
    with({{"RANK", "3"},
          {"WORLD_SIZE", "4"},
          {"LOCAL_RANK", "1"},
          {"MASTER_ADDR", "node7"},
          {"MASTER_PORT", "29400"}});
    DistEnv e = DistEnvFromEnvironment();
    EXPECT_EQ(e.rank, 3);
    EXPECT_EQ(e.world, 4);
    EXPECT_EQ(e.local_rank, 1);
    EXPECT_EQ(e.addr, "node7");
    EXPECT_EQ(e.port, 29400);
    EXPECT_EQ(e.source, "torchrun");
    with({{"RANK", "4"}, {"WORLD_SIZE", "4"}, {"MASTER_ADDR", "x"}, {"MASTER_PORT", "1"}});
    EXPECT_THROW(DistEnvFromEnvironment(), Error);
    with({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "1"}});
    EXPECT_THROW(DistEnvFromEnvironment(), Error);  // no MASTER_ADDR
    // Slurm: srun --ntasks=2 on one node, no MASTER_*: loopback and a port from the job id.
    with({{"SLURM_PROCID", "1"},
          {"SLURM_NTASKS", "2"},
          {"SLURM_LOCALID", "1"},
          {"SLURM_JOB_ID", "12345"},
          {"SLURM_JOB_NUM_NODES", "1"}});
    e = DistEnvFromEnvironment();
    EXPECT_EQ(e.rank, 1);
    EXPECT_EQ(e.world, 2);
    EXPECT_EQ(e.addr, "127.0.0.1");
    EXPECT_EQ(e.port, 20000 + 12345 % 20000);
    EXPECT_EQ(e.source, "slurm");
    // Several nodes need MASTER_ADDR.
    with({{"SLURM_PROCID", "1"},
          {"SLURM_NTASKS", "8"},
          {"SLURM_JOB_ID", "7"},
          {"SLURM_JOB_NUM_NODES", "2"}});
    EXPECT_THROW(DistEnvFromEnvironment(), Error);
    // One Slurm task (an array task running occnl-bench) is one process.
    with({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "1"}});
    EXPECT_EQ(DistEnvFromEnvironment().world, 1);
    with({});
}

}  // namespace
}  // namespace occ::train
