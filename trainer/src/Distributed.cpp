#include "Distributed.hpp"

// The one translation unit with the c10d headers. Debian's LibTorch has ProcessGroupGloo in
// libtorch_cpu.so; its header needs USE_C10D_GLOO (set by trainer/CMakeLists.txt) and Gloo's
// headers (libgloo-dev). NCCL comes with a CUDA LibTorch that defines USE_C10D_NCCL.
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <cstdlib>
#include <cstring>

#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"

namespace occ::train {

namespace {

const char* Env(const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0' ? v : nullptr;
}

int EnvInt(const char* name, int lo, int hi) {
    const char* v = Env(name);
    if (v == nullptr) Fail("the environment variable ", name, " is not set");
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (end == v || *end != '\0' || n < lo || n > hi)
        Fail("the environment variable ", name, "=", v, ": expected an integer in [", lo, ", ", hi,
             "]");
    return static_cast<int>(n);
}

std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

bool IsLoopback(const std::string& addr) {
    return addr == "localhost" || addr.rfind("127.", 0) == 0 || addr == "::1";
}

class Local : public Collective {
  public:
    int Rank() const override { return 0; }
    int World() const override { return 1; }
    void AllReduceSum(torch::Tensor& /*t*/) override {}
    void Broadcast(torch::Tensor& /*t*/, int /*root*/) override {}
};

class ProcessGroup : public Collective {
  public:
    ProcessGroup(const DistEnv& env, std::chrono::seconds timeout, const torch::Device& device)
        : rank_(env.rank), world_(env.world), timeout_(timeout), host_copy_(true) {
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout);
        try {
            c10d::TCPStoreOptions so;
            so.port = static_cast<std::uint16_t>(env.port);
            so.isServer = env.rank == 0;
            so.numWorkers = static_cast<std::size_t>(env.world);
            so.waitWorkers = true;
            so.timeout = ms;
            auto store = c10::make_intrusive<c10d::TCPStore>(env.addr, so);
#ifdef USE_C10D_NCCL
            if (device.is_cuda()) {
                auto o = c10d::ProcessGroupNCCL::Options::create();
                o->timeout = ms;
                group_ = c10::make_intrusive<c10d::ProcessGroupNCCL>(store, env.rank, env.world, o);
                host_copy_ = false;
                backend_ = "nccl";
                return;
            }
#endif
            (void)device;
            auto o = c10d::ProcessGroupGloo::Options::create(ms);
            if (const char* ifname = Env("GLOO_SOCKET_IFNAME"))
                o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
            else if (IsLoopback(env.addr))
                o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
            else
                o->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
            group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store, env.rank, env.world, o);
            backend_ = "gloo";
        } catch (const c10::Error& e) {
            Fail(Where(), ": cannot join the process group at ", env.addr, ":", env.port, " (",
                 FirstLine(e.what_without_backtrace()), ")");
        } catch (const std::exception& e) {
            Fail(Where(), ": cannot join the process group at ", env.addr, ":", env.port, " (",
                 FirstLine(e.what()), ")");
        }
    }

    int Rank() const override { return rank_; }
    int World() const override { return world_; }

    void AllReduceSum(torch::Tensor& t) override {
        Run("all-reduce", t, [&](std::vector<at::Tensor>& v) { return group_->allreduce(v); });
    }
    void Broadcast(torch::Tensor& t, int root) override {
        c10d::BroadcastOptions o;
        o.rootRank = root;
        Run("broadcast", t, [&](std::vector<at::Tensor>& v) { return group_->broadcast(v, o); });
    }

  private:
    std::string Where() const { return Str("rank ", rank_, " of ", world_); }

    template <typename Op>
    void Run(const char* name, torch::Tensor& t, Op op) {
        const bool copy = host_copy_ && !t.device().is_cpu();
        std::vector<at::Tensor> v{copy ? t.to(torch::kCPU).contiguous() : t.contiguous()};
        try {
            op(v)->wait();
        } catch (const c10::Error& e) {
            Lost(name, FirstLine(e.what_without_backtrace()));
        } catch (const std::exception& e) {
            Lost(name, FirstLine(e.what()));
        }
        if (copy || !v[0].is_same(t)) t.copy_(v[0]);
    }

    [[noreturn]] void Lost(const char* name, const std::string& why) const {
        Fail(Where(), ": ", name, " failed: another rank stopped, or none answered within ",
             timeout_.count(), " s (", backend_, ": ", why, ")");
    }

    int rank_, world_;
    std::chrono::seconds timeout_;
    bool host_copy_;
    std::string backend_ = "gloo";
    c10::intrusive_ptr<c10d::ProcessGroup> group_;
};

}  // namespace

DistEnv DistEnvFromEnvironment() {
    DistEnv env;
    if (Env("WORLD_SIZE") != nullptr || Env("RANK") != nullptr) {
        env.source = "torchrun";
        env.world = EnvInt("WORLD_SIZE", 1, 1 << 20);
        env.rank = EnvInt("RANK", 0, env.world - 1);
        env.local_rank = Env("LOCAL_RANK") != nullptr ? EnvInt("LOCAL_RANK", 0, 1 << 20) : env.rank;
        if (env.world > 1) {
            if (Env("MASTER_ADDR") == nullptr)
                Fail("WORLD_SIZE=", env.world, ": MASTER_ADDR is not set");
            env.addr = Env("MASTER_ADDR");
            env.port = EnvInt("MASTER_PORT", 1, 65535);
        }
        return env;
    }
    if (Env("SLURM_NTASKS") != nullptr && Env("SLURM_PROCID") != nullptr) {
        env.world = EnvInt("SLURM_NTASKS", 1, 1 << 20);
        if (env.world == 1) return env;
        env.source = "slurm";
        env.rank = EnvInt("SLURM_PROCID", 0, env.world - 1);
        env.local_rank = Env("SLURM_LOCALID") != nullptr ? EnvInt("SLURM_LOCALID", 0, 1 << 20) : 0;
        if (const char* a = Env("MASTER_ADDR")) {
            env.addr = a;
        } else if (Env("SLURM_JOB_NUM_NODES") != nullptr &&
                   std::string(Env("SLURM_JOB_NUM_NODES")) == "1") {
            env.addr = "127.0.0.1";
        } else {
            Fail("SLURM_NTASKS=", env.world,
                 " on several nodes: set MASTER_ADDR to the first node, e.g. "
                 "MASTER_ADDR=$(scontrol show hostnames \"$SLURM_JOB_NODELIST\" | head -n 1)");
        }
        if (Env("MASTER_PORT") != nullptr) {
            env.port = EnvInt("MASTER_PORT", 1, 65535);
        } else {
            // One port per job, so that jobs sharing a node do not meet.
            env.port = 20000 + EnvInt("SLURM_JOB_ID", 0, 2147483647) % 20000;
        }
    }
    return env;
}

std::unique_ptr<Collective> LocalCollective() { return std::make_unique<Local>(); }

std::unique_ptr<Collective> Connect(const DistEnv& env, std::chrono::seconds timeout,
                                    const torch::Device& device) {
    if (env.world <= 1) return LocalCollective();
    return std::make_unique<ProcessGroup>(env, timeout, device);
}

void AgreeNoFailure(Collective& c, bool failed, const std::string& what) {
    if (c.World() == 1) return;
    torch::Tensor flags = torch::zeros({c.World()}, torch::kLong);
    flags[c.Rank()] = failed ? 1 : 0;
    c.AllReduceSum(flags);
    if (failed) return;  // the caller reports its own failure
    for (int r = 0; r < c.World(); ++r)
        if (flags[r].item<std::int64_t>() != 0)
            Fail("rank ", c.Rank(), " of ", c.World(), ": rank ", r, " failed ", what,
                 " (its own message says why)");
}

void CheckSameOnAllRanks(Collective& c, const std::string& text, const std::string& what) {
    if (c.World() == 1) return;
    const std::string hex = Sha256::Hex(text.data(), text.size());
    torch::Tensor mine = torch::empty({static_cast<std::int64_t>(hex.size())}, torch::kUInt8);
    std::memcpy(mine.data_ptr<std::uint8_t>(), hex.data(), hex.size());
    torch::Tensor first = mine.clone();
    c.Broadcast(first, 0);
    const bool differs = !torch::equal(first, mine);
    torch::Tensor flags = torch::zeros({c.World()}, torch::kLong);
    flags[c.Rank()] = differs ? 1 : 0;
    c.AllReduceSum(flags);
    std::string ranks;
    for (int r = 0; r < c.World(); ++r)
        if (flags[r].item<std::int64_t>() != 0) ranks += Str(ranks.empty() ? "" : ", ", r);
    if (!ranks.empty())
        Fail("rank ", c.Rank(), " of ", c.World(), ": ", what,
             " differs between rank 0 and rank(s) ", ranks);
}

}  // namespace occ::train
