// bench_allreduce: the cost of the data-parallel step's one collective alone, without the
// compute of a step or a slower rank to wait for. Two processes (this program, started twice
// with torchrun's variables) join a Gloo group on 127.0.0.1 and all-reduce a float buffer the size
// of LMSCNet-SS's gradient (+ BatchNorm statistics and the loss, as occnl-train sends them), many
// times. The reference in the same run is what one process does to average two such buffers in
// memory (a + b, then / 2). Prints the median, fastest and slowest milliseconds of each, and the
// ratio.
//   bench_allreduce [--height 16] [--iters 50]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "BenchTimer.hpp"
#include "Distributed.hpp"
#include "Model.hpp"

namespace {

struct Spread {
    double median = 0, fastest = 0, slowest = 0;
};

Spread Of(std::vector<double> t) {
    std::sort(t.begin(), t.end());
    return {t[t.size() / 2], t.front(), t.back()};
}

template <typename F>
std::vector<double> Times(int iters, F&& f) {
    std::vector<double> ms;
    for (int i = 0; i < iters; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
    }
    return ms;
}

// The floats occnl-train all-reduces per step for LMSCNet-SS with `height` z cells.
std::int64_t StepFloats(int height) {
    const auto model = occ::train::MakeLmscnet(height, 20, false, 8);
    std::int64_t n = 1;  // the loss
    for (const torch::Tensor& p : model->parameters()) n += p.numel();
    for (const torch::Tensor& b : model->buffers())
        if (b.is_floating_point()) n += b.numel();
    return n;
}

int Worker(std::int64_t floats, int iters) {
    torch::set_num_threads(1);
    const occ::train::DistEnv env = occ::train::DistEnvFromEnvironment();
    const auto comm = occ::train::Connect(env, std::chrono::seconds(60), torch::kCPU);
    torch::Tensor buffer = torch::ones({floats});
    for (int i = 0; i < 5; ++i) comm->AllReduceSum(buffer);  // warm-up
    const Spread s = Of(Times(iters, [&] {
        comm->AllReduceSum(buffer);
        buffer.div_(comm->World());
    }));
    if (comm->Rank() == 0) std::printf("RESULT %.3f %.3f %.3f\n", s.median, s.fastest, s.slowest);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    int height = 16, iters = 50;
    bool worker = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--height") == 0 && i + 1 < argc)
            height = std::atoi(argv[++i]);
        else if (std::strcmp(argv[i], "--iters") == 0 && i + 1 < argc)
            iters = std::max(5, std::atoi(argv[++i]));
        else if (std::strcmp(argv[i], "--worker") == 0)
            worker = true;
        else {
            std::fprintf(stderr, "usage: bench_allreduce [--height 16] [--iters 50]\n");
            return 2;
        }
    }
    const std::int64_t floats = StepFloats(height);
    if (worker) return Worker(floats, iters);

    std::printf(
        "bench_allreduce: %s, %ld cores; LMSCNet-SS with %d z cells: %lld floats (%.2f MB) "
        "per step\n",
        occ::bench::CpuModel().c_str(), ::sysconf(_SC_NPROCESSORS_ONLN), height,
        static_cast<long long>(floats), 4e-6 * static_cast<double>(floats));
    // The reference: averaging two gradients in one process.
    torch::set_num_threads(1);
    torch::Tensor a = torch::ones({floats}), b = torch::ones({floats});
    const Spread local = Of(Times(iters, [&] { a.add_(b).div_(2); }));

    // Two processes over Gloo; rank 0's output carries the result.
    char exe[4096] = {};
    const ssize_t len = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0) return 1;
    int fds[2];
    if (::pipe(fds) != 0) return 1;
    const std::string port = std::to_string(20000 + ::getpid() % 20000);
    std::vector<pid_t> pids;
    for (int rank = 0; rank < 2; ++rank) {
        const pid_t pid = ::fork();
        if (pid == 0) {
            if (rank == 0) ::dup2(fds[1], 1);
            ::close(fds[0]);
            ::close(fds[1]);
            ::setenv("RANK", std::to_string(rank).c_str(), 1);
            ::setenv("WORLD_SIZE", "2", 1);
            ::setenv("MASTER_ADDR", "127.0.0.1", 1);
            ::setenv("MASTER_PORT", port.c_str(), 1);
            const std::string h = std::to_string(height), n = std::to_string(iters);
            ::execl(exe, exe, "--worker", "--height", h.c_str(), "--iters", n.c_str(),
                    static_cast<char*>(nullptr));
            ::_exit(127);
        }
        pids.push_back(pid);
    }
    ::close(fds[1]);
    std::string out;
    char buf[256];
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;)
        out.append(buf, static_cast<std::size_t>(n));
    ::close(fds[0]);
    int failed = 0;
    for (const pid_t p : pids) {
        int status = 0;
        ::waitpid(p, &status, 0);
        failed += !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    }
    Spread gloo;
    if (failed != 0 || std::sscanf(out.c_str(), "RESULT %lf %lf %lf", &gloo.median, &gloo.fastest,
                                   &gloo.slowest) != 3) {
        std::fprintf(stderr, "bench_allreduce: the two processes failed: %s\n", out.c_str());
        return 1;
    }
    std::printf("%-36s median %8.3f ms  (fastest %.3f, slowest %.3f), %d iterations\n",
                "in-process average of 2 (reference)", local.median, local.fastest, local.slowest,
                iters);
    std::printf("%-36s median %8.3f ms  (fastest %.3f, slowest %.3f)\n",
                "Gloo all-reduce, 2 processes", gloo.median, gloo.fastest, gloo.slowest);
    std::printf("ratio: all-reduce / in-process average = %.1f\n", gloo.median / local.median);
    return 0;
}
