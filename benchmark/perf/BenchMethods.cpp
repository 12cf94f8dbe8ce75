// bench_methods: the training-step time and peak memory of every method (DPR-Occ and the five
// baselines) relative to the base method, measured in the same run. Each (grid, method) runs in its
// own child process (so that its peak resident memory is its own), the methods interleaved round
// by round; each child times full optimizer steps as occnl-train takes them (student forward, the
// method's loss with its teacher forward and candidate sets, backward, clipping, AdamW, EMA).
// Children allocate with tcmalloc (preloaded), as occnl-train does; the base method and DPR-Occ
// also run on glibc's allocator ("+glibc" rows) to show what the allocator is worth.
//   bench_methods [--grids 64x64x8,128x128x16] [--rounds 3] [--steps 3] [--threads 2] [--batch 2]
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "Model.hpp"
#include "methods/Method.hpp"

namespace {

using namespace occ::train;

// Peak resident memory of this process (VmHWM), MiB.
double PeakMiB() {
    std::ifstream in("/proc/self/status");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
    }
    return 0;
}

// The method as the benchmark runs it: in its robust stage (DPR-Occ past its warm-up, SNTD with a
// snapshot), or DPR-Occ's warm-up with the prototypes kept up to date ("dpr-occ-warmup").
MethodConfig BenchConfig(const std::string& method) {
    MethodConfig m;
    m.name = method == "dpr-occ-warmup" ? "dpr-occ" : method;
    ResolveMethod(m);
    return m;
}

// Median seconds of `steps` timed steps after one warm-up step.
double Child(const std::string& method, int x, int y, int z, int batch, int steps) {
    torch::manual_seed(0);
    auto model = MakeLmscnet(z, 20, false);
    auto ema = model->Copy(torch::kCPU);
    MethodSetup setup;
    setup.class_weights = torch::linspace(0.5, 1.5, 20);
    setup.sem_scal = setup.geo_scal = true;
    auto m = MakeMethod(BenchConfig(method), setup, *model);
    const int epoch = method == "dpr-occ-warmup" ? 1 : 13;  // E_w = 12
    m->OnEpochStart(epoch, *model);
    torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(4e-4));
    const torch::Tensor input = (torch::rand({batch, z, x, y}) > 0.9).to(torch::kFloat);
    torch::Tensor target = torch::randint(0, 20, {batch, x, y, z}, torch::kLong);
    target.index_put_({torch::rand({batch, x, y, z}) < 0.3}, 255);
    const std::vector<torch::Tensor> aux;
    const std::vector<std::int64_t> frames(static_cast<std::size_t>(batch), 0);
    TermLog log;
    std::vector<double> times;
    for (int s = 0; s <= steps; ++s) {
        const auto t0 = std::chrono::steady_clock::now();
        const SscOutput out = model->Forward(input);
        const StepContext c(epoch, s, input, target, aux, frames, out, *ema);
        torch::Tensor loss = m->Loss(c, log);
        const torch::Tensor reg = m->Regulariser(*model);
        if (reg.defined()) loss = loss + reg;
        (void)loss.item<double>();
        opt.zero_grad();
        loss.backward();
        torch::nn::utils::clip_grad_norm_(model->parameters(), 5.0);
        opt.step();
        UpdateEma(*ema, *model, 0.999);
        m->AfterStep(c);
        if (s > 0)
            times.push_back(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

struct Sample {
    std::vector<double> seconds, mib;
};

}  // namespace

int main(int argc, char** argv) {
    std::string grids = "64x64x8,128x128x16";
    int rounds = 3, steps = 3, threads = 2, batch = 2;
    std::string child_method;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--grids") == 0) grids = argv[i + 1];
        if (std::strcmp(argv[i], "--rounds") == 0) rounds = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--steps") == 0) steps = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--threads") == 0) threads = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--batch") == 0) batch = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--child") == 0) child_method = argv[i + 1];
    }
    torch::set_num_threads(threads);
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows as they are measured, also into a file
    if (!child_method.empty()) {
        int x = 0, y = 0, z = 0;
        std::sscanf(grids.c_str(), "%dx%dx%d", &x, &y, &z);
        const double s = Child(child_method, x, y, z, batch, steps);
        std::printf("%.6f %.1f\n", s, PeakMiB());
        return 0;
    }
    const std::vector<std::string> methods = {
        "base",    "agce",           "anl",        "jal",          "vbl", "sntd",
        "dpr-occ", "dpr-occ-warmup", "base+glibc", "dpr-occ+glibc"};
    std::printf(
        "LibTorch %s, %d threads, batch %d, LMSCNet-SS + sem/geo scal + AdamW + EMA; per method "
        "the "
        "median of %d steps in its own process, %d interleaved rounds (median [min, max] over "
        "rounds)\n",
        TORCH_VERSION, threads, batch, steps, rounds);
    std::stringstream list(grids);
    for (std::string g; std::getline(list, g, ',');) {
        std::map<std::string, Sample> samples;
        for (int r = 0; r < rounds; ++r) {
            for (const std::string& m : methods) {
                const bool glibc = m.size() > 6 && m.substr(m.size() - 6) == "+glibc";
                const std::string method = glibc ? m.substr(0, m.size() - 6) : m;
                const std::string preload =
                    glibc ? std::string() : std::string("LD_PRELOAD=") + OCCNL_TCMALLOC_PATH + " ";
                const std::string cmd = preload + argv[0] + " --child " + method + " --grids " + g +
                                        " --steps " + std::to_string(steps) + " --threads " +
                                        std::to_string(threads) + " --batch " +
                                        std::to_string(batch);
                FILE* p = ::popen(cmd.c_str(), "r");
                double s = 0, mib = 0;
                if (p == nullptr || std::fscanf(p, "%lf %lf", &s, &mib) != 2) {
                    std::fprintf(stderr, "bench_methods: child %s failed\n", m.c_str());
                    return 1;
                }
                ::pclose(p);
                samples[m].seconds.push_back(s);
                samples[m].mib.push_back(mib);
            }
        }
        const auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        const double base_s = median(samples["base"].seconds);
        const double base_mib = median(samples["base"].mib);
        std::printf("\n%s\n%-15s %10s %20s %9s %8s %10s %9s\n", g.c_str(), "method", "s/step",
                    "[min, max]", "vs base", "min/min", "peak MiB", "vs base");
        const double base_min =
            *std::min_element(samples["base"].seconds.begin(), samples["base"].seconds.end());
        for (const std::string& m : methods) {
            const Sample& s = samples[m];
            const auto [lo, hi] = std::minmax_element(s.seconds.begin(), s.seconds.end());
            const double t = median(s.seconds), mib = median(s.mib);
            std::printf("%-15s %10.3f   [%7.3f, %7.3f] %8.2fx %7.2fx %10.0f %8.2fx\n", m.c_str(), t,
                        *lo, *hi, t / base_s, *lo / base_min, mib, mib / base_mib);
        }
    }
    return 0;
}
