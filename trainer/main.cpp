// occnl-train: the LibTorch trainer. Until the training loop lands (its own issue), this program
// proves the LibTorch build and reports what it would run on.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "occ/core/Version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"occnl-train: train SSC models on OccNL packs (LibTorch)", "occnl-train"};
    app.set_version_flag("--version", std::string("occnl-train ") + occ::Version() + " (commit " +
                                          occ::GitCommit() + ")");
    bool devices = false;
    app.add_flag("--devices", devices, "List the compute devices LibTorch sees and exit");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    std::printf("LibTorch %s, CUDA %s (%d device(s))\n", TORCH_VERSION,
                torch::cuda::is_available() ? "available" : "not available",
                static_cast<int>(torch::cuda::device_count()));
    if (devices) return 0;
    std::fprintf(stderr,
                 "occnl-train: error: training is not implemented yet (see the trainer issue)\n");
    return 1;
}
