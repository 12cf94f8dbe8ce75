// occnl-train: train SSC models on OccNL packs (LibTorch). Exit codes: 0 success, 1 bad input or
// failure, 2 usage error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>

#include "Model.hpp"
#include "Trainer.hpp"
#include "methods/MethodConfig.hpp"
#include "methods/PluginLoader.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"occnl-train: train SSC models on OccNL packs (LibTorch)", "occnl-train"};
    app.set_version_flag("--version", occ::ToolString("occnl-train"));
    std::string config;
    occ::train::RunPaths paths;
    occ::train::RunOptions options;
    bool devices = false;
    std::string pack, input, out;
    int epochs = 0;
    std::string method;
    std::vector<std::string> plugins;
    bool list_methods = false;
    app.add_flag("--devices", devices, "List the compute devices LibTorch sees and exit");
    app.add_option("--config", config, "Training configuration (trainer/configs/*.yaml)");
    app.add_option("--pack", pack, "OccNL pack with the training and validation targets");
    app.add_option("--input", input,
                   "SemanticKITTI root (input occupancy voxels/*.bin, or the scans)");
    app.add_option("--out", out,
                   "Run directory: config.yaml, log.json, checkpoints/, predictions/");
    app.add_option("--device", options.device, "cpu | cuda | cuda:N")->capture_default_str();
    std::string conv3d = "onednn";
    app.add_option("--conv3d", conv3d,
                   "Kernel of the heads' 3-D convolutions on the CPU: onednn (oneDNN at every "
                   "grid size) or native (LibTorch's choice, slow_conv3d below its size "
                   "threshold); they agree to float rounding")
        ->check(CLI::IsMember({"onednn", "native"}))
        ->capture_default_str();
    app.add_flag("--resume", options.resume, "Continue from OUT/checkpoints/last.pt");
    app.add_flag("--validate-only", options.validate_only,
                 "With --resume: score the last checkpoint (student and EMA teacher) on the valid "
                 "frames, write nothing");
    app.add_flag(
        "--predict", options.predict,
        "After training, write the model's predictions of the valid sequences to OUT/predictions "
        "(submission layout, raw ids)");
    app.add_flag("--predict-ema", options.predict_ema,
                 "Predict with the EMA teacher instead of the trained model");
    app.add_option("--method", method,
                   "Replace the configuration's method by this one with its defaults (base, agce, "
                   "anl, jal, vbl, sntd, dpr-occ)");
    app.add_option("--plugin", plugins,
                   "Load a method plugin (a shared library built with find_package(OccNL)); "
                   "repeatable. A plugin is code: it runs with your rights");
    app.add_flag("--list-methods", list_methods,
                 "List the methods (built-in and from --plugin) and exit");
    app.add_option("--dist-timeout", options.dist_timeout,
                   "Multi-process runs (torchrun's or Slurm's variables): seconds a process waits "
                   "for the others before it fails")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--epochs", epochs,
                   "Override the configuration's number of epochs (with --resume: extend the run)")
        ->check(CLI::PositiveNumber);
    app.footer(
        "Example:\n  occnl-train --config trainer/configs/tiny-cpu.yaml --pack "
        "out/demo/pack-occnl-v1 "
        "--input out/demo/kitti --out out/demo/run-tiny --predict");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        for (const std::string& p : plugins) {
            const occ::train::LoadedPlugin loaded = occ::train::LoadMethodPlugin(p);
            std::printf("plugin %s: %s (methods:", p.c_str(), loaded.description.c_str());
            for (const std::string& m : loaded.methods) std::printf(" %s", m.c_str());
            std::printf(")\n");
        }
    } catch (const std::exception& e) {
        return occ::ReportError("occnl-train", e);
    }
    if (list_methods) {
        for (const std::string& m : occ::train::MethodNames())
            std::printf("method %s\n", m.c_str());
        return 0;
    }
    occ::train::SetConv3dKernel(occ::train::ParseConv3dKernel(conv3d));
    std::printf("%s\n", occ::train::DeviceReport().c_str());
    if (devices) return 0;
    if (options.validate_only && (!options.resume || options.predict)) {
        std::fprintf(stderr,
                     "occnl-train: error: --validate-only needs --resume (and no --predict)\n");
        return 2;
    }
    if (options.predict_ema && !options.predict) {
        std::fprintf(stderr, "occnl-train: error: --predict-ema needs --predict\n");
        return 2;
    }

    if (config.empty() || pack.empty() || input.empty() || out.empty()) {
        std::fprintf(stderr,
                     "occnl-train: error: --config, --pack, --input and --out are required\n");
        return 2;
    }
    try {
        occ::train::TrainConfig c = occ::train::LoadTrainConfig(config);
        if (epochs > 0) c.epochs = epochs;
        if (!method.empty()) {
            c.method = occ::train::MethodConfig{};
            c.method.name = method;
            c.method.params.where = "--method";
            occ::train::ResolveMethod(c.method);
        }
        paths.pack = pack;
        paths.input = input;
        paths.out = out;
        const occ::train::RunResult r = occ::train::RunTraining(c, paths, options);
        if (r.validation) {
            if (r.rank == 0)
                std::printf(
                    "epoch %d checkpoint on %d process(es): valid IoU %.4f mIoU %.4f  (EMA %.4f / "
                    "%.4f)\n",
                    r.validation->epoch, r.world, 100 * r.validation->iou, 100 * r.validation->miou,
                    100 * r.validation->ema_iou, 100 * r.validation->ema_miou);
            return 0;
        }
        if (r.rank != 0) {
            std::printf("rank %d of %d: %zu epochs done (rank 0 writes %s)\n", r.rank, r.world,
                        r.epochs.size(), out.c_str());
            return 0;
        }
        std::printf("model %s, method %s, %lld parameters; %zu epochs in %s/log.json\n",
                    c.model.c_str(), c.method.name.c_str(), static_cast<long long>(r.parameters),
                    r.epochs.size(), out.c_str());
        for (const occ::train::EpochRecord& e : r.epochs) {
            std::printf("epoch %3d  lr %.2e  loss %.4f  %.2f samples/s", e.epoch, e.lr, e.loss,
                        e.samples_per_second);
            if (e.processes > 1)
                std::printf(
                    " (%d processes, all-reduce %.1f ms/step)", e.processes,
                    1e3 * e.sync_seconds / static_cast<double>(std::max<std::int64_t>(1, e.steps)));
            if (e.validated)
                std::printf("  valid IoU %.2f mIoU %.2f  (EMA %.2f / %.2f)", 100 * e.iou,
                            100 * e.miou, 100 * e.ema_iou, 100 * e.ema_miou);
            for (const auto& [name, value] : e.terms) std::printf("  %s %.4g", name.c_str(), value);
            std::printf("\n");
        }
        if (!r.predictions.empty())
            std::printf("predictions: %s/sequences/XX/predictions\n", r.predictions.c_str());
    } catch (const std::exception& e) {
        return occ::ReportError("occnl-train", e);
    }
    return 0;
}
