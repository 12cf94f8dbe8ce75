// bench_train_step: one training step (forward, backward, AdamW) of LMSCNet single-scale with the
// weighted cross-entropy, at reduced grids and at full resolution, on CPU (and on CUDA when
// LibTorch sees a GPU); the heads' 3-D convolutions through oneDNN (the trainer's default) and
// through LibTorch's own kernel choice; against the same model and loss run through PyTorch
// (Debian's python3-torch, the same 1.13 library, with tcmalloc preloaded and without) in the
// same run when it is installed.
//   bench_train_step [--grids 64x64x8,128x128x16,256x256x32] [--steps 3] [--threads 2] [--batch 1]
//                    [--python benchmark/perf/lmscnet_step.py]
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "Losses.hpp"
#include "Model.hpp"

namespace {

double StepSeconds(const torch::Device& device, int x, int y, int z, int batch, int steps) {
    torch::manual_seed(0);
    auto model = occ::train::MakeLmscnet(z, 20, false);
    model->to(device);
    torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(4e-4));
    const torch::Tensor input = (torch::rand({batch, z, x, y}) > 0.9).to(torch::kFloat).to(device);
    const torch::Tensor target = torch::randint(0, 20, {batch, x, y, z}, torch::kLong).to(device);
    const occ::train::WeightedCrossEntropy ce(torch::linspace(0.5, 1.5, 20));
    std::vector<double> times;
    for (int s = 0; s <= steps; ++s) {  // step 0 warms up
        if (device.is_cuda()) torch::cuda::synchronize();
        const auto t0 = std::chrono::steady_clock::now();
        const torch::Tensor loss = ce(model->Forward(input).logits, target);
        opt.zero_grad();
        loss.backward();
        opt.step();
        if (device.is_cuda()) torch::cuda::synchronize();
        if (s > 0)
            times.push_back(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    std::string grids = "64x64x8,128x128x16,256x256x32";
    std::string python = OCCNL_BENCH_DIR "/perf/lmscnet_step.py";
    int steps = 3, threads = 2, batch = 1;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--grids") == 0) grids = argv[i + 1];
        if (std::strcmp(argv[i], "--steps") == 0) steps = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--threads") == 0) threads = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--batch") == 0) batch = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--python") == 0) python = argv[i + 1];
    }
    torch::set_num_threads(threads);
    std::printf(
        "LibTorch %s, %d threads, batch %d, LMSCNet-SS + weighted CE + AdamW, median of %d steps\n",
        TORCH_VERSION, threads, batch, steps);
    const bool have_python =
        std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") == 0;
    if (!have_python)
        std::printf(
            "(python3-torch is not installed: apt-get install python3-torch for the comparison)\n");
    std::printf(
        "C++: the heads' 3-D convolutions through oneDNN (the trainer's default) and through "
        "LibTorch's own choice (native: slow_conv3d / slow_conv_dilated3d below its size "
        "threshold); Python: PyTorch's own choice, with tcmalloc preloaded (the trainer's "
        "allocator) and with glibc's malloc\n");
    std::printf("%-12s %12s %12s %12s %12s %10s %10s\n", "grid", "C++ oneDNN", "C++ native",
                "Py tcmalloc", "Py glibc", "oneDNN/nat", "C++/Py tc");
    const auto python_step = [&](int x, int y, int z, bool tcmalloc) {
        std::string cmd;
        if (tcmalloc) cmd = std::string("LD_PRELOAD=") + OCCNL_TCMALLOC_PATH + " ";
        cmd += "/usr/bin/python3 " + python + " " + std::to_string(x) + " " + std::to_string(y) +
               " " + std::to_string(z) + " " + std::to_string(batch) + " " + std::to_string(steps) +
               " " + std::to_string(threads);
        FILE* p = ::popen(cmd.c_str(), "r");
        double t = 0;
        if (p == nullptr) return t;
        if (std::fscanf(p, "%lf", &t) != 1) t = 0;
        ::pclose(p);
        return t;
    };
    std::stringstream list(grids);
    std::string g;
    while (std::getline(list, g, ',')) {
        int x = 0, y = 0, z = 0;
        if (std::sscanf(g.c_str(), "%dx%dx%d", &x, &y, &z) != 3) {
            std::fprintf(stderr, "bad grid %s\n", g.c_str());
            return 2;
        }
        // Both kernels twice, alternating (native, oneDNN, native, oneDNN), each kept at its
        // faster run: whichever runs first in the process also pays the allocator's first
        // touch of the heap, which at full resolution is several tenths of a second here.
        double onednn = 0, native = 0;
        for (int round = 0; round < 2; ++round) {
            for (const auto k :
                 {occ::train::Conv3dKernel::kNative, occ::train::Conv3dKernel::kOneDnn}) {
                occ::train::SetConv3dKernel(k);
                const double t = StepSeconds(torch::kCPU, x, y, z, batch, steps);
                double& best = k == occ::train::Conv3dKernel::kOneDnn ? onednn : native;
                if (round == 0 || t < best) best = t;
            }
        }
        occ::train::SetConv3dKernel(occ::train::Conv3dKernel::kOneDnn);
        const double py_tc = have_python ? python_step(x, y, z, true) : 0.0;
        const double py_glibc = have_python ? python_step(x, y, z, false) : 0.0;
        std::printf("%-12s %10.3f s %10.3f s %10.3f s %10.3f s %9.2fx %9.2fx\n", g.c_str(), onednn,
                    native, py_tc, py_glibc, native / onednn, py_tc > 0 ? py_tc / onednn : 0.0);
        std::fflush(stdout);
        if (torch::cuda::is_available()) {
            const double gpu = StepSeconds(torch::kCUDA, x, y, z, batch, steps);
            std::printf("%-12s CUDA LibTorch:      %8.4f s/step  %6.2f samples/s\n", g.c_str(), gpu,
                        batch / gpu);
        }
    }
    return 0;
}
