// bench_protoocc_step: the camera model's training step (forward, the backbone's whole L_base,
// backward, AdamW) on the CPU, per configuration: its parameter count, the median step time and
// the process's peak resident memory. Inputs are random images with KITTI's calibration and
// random labels (the step's cost does not depend on their values), batch 2 (the depth net's
// BatchNorm1d needs two samples). Then the same network's step in PyTorch (Debian's
// python3-torch, tcmalloc preloaded as the trainer's allocator; benchmark/perf/protoocc_step.py
// on tests/trainer/protoocc_network.py) in the same run, after checking that its parameters'
// names and shapes are the C++ model's. Run one configuration per process for its own peak memory:
//   bench_protoocc_step --config trainer/configs/protoocc-small.yaml [--steps 3] [--batch 2]
//                       [--threads 2] [--python benchmark/perf/protoocc_step.py | --python none]
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "BenchTimer.hpp"
#include "Config.hpp"
#include "Downsample.hpp"
#include "methods/Method.hpp"
#include "occ/core/Sha256.hpp"
#include "protoocc/ProtoOccModel.hpp"

namespace {

using namespace occ::train;

torch::Tensor KittiP2(std::int64_t b, double scale) {
    // sequence 00's P2, scaled to the input image.
    torch::Tensor p = torch::tensor({718.856, 0.0, 607.1928, 45.38225, 0.0, 718.856, 185.2157,
                                     -0.1130887, 0.0, 0.0, 1.0, 0.003779761},
                                    torch::kDouble)
                          .view({3, 4});
    p.narrow(0, 0, 2).mul_(scale);
    return p.unsqueeze(0).repeat({b, 1, 1});
}

torch::Tensor KittiTr(std::int64_t b) {
    torch::Tensor t = torch::eye(4, torch::kDouble);
    t.narrow(0, 0, 3).copy_(
        torch::tensor(
            {4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02,
             -7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02,
             9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01},
            torch::kDouble)
            .view({3, 4}));
    return t.unsqueeze(0).repeat({b, 1, 1});
}

double PeakRssGiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / (1024.0 * 1024.0);  // KiB -> GiB
}

// SHA-256 of the model's sorted "name AxBxC" lines (protoocc_network.parameter_names).
std::string NamesDigest(const torch::nn::Module& model) {
    std::vector<std::string> lines;
    for (const auto& p : model.named_parameters()) {
        std::string shape;
        for (const std::int64_t d : p.value().sizes())
            shape += (shape.empty() ? "" : "x") + std::to_string(d);
        lines.push_back(p.key() + " " + shape);
    }
    std::sort(lines.begin(), lines.end());
    std::string text;
    for (const std::string& l : lines) text += l + "\n";
    return occ::Sha256::Hex(text.data(), text.size());
}

// The JSON the Python step reads (protoocc_network.CONFIG_KEYS).
std::string PythonConfig(const TrainConfig& c, const ProtoOccModelOptions& o) {
    const occ::GridSpec splat = Coarsen(o.grid, 2);
    const auto dims = [](const occ::GridSpec& g) {
        return "[" + std::to_string(g.dims[0]) + "," + std::to_string(g.dims[1]) + "," +
               std::to_string(g.dims[2]) + "]";
    };
    const ProtoOccConfig& p = c.protoocc;
    std::ostringstream j;
    j.precision(17);
    j << "{\"backbone\":\"" << p.image_backbone << "\",\"stem\":" << p.image_width
      << ",\"neck\":" << p.neck_channels << ",\"context\":" << p.context
      << ",\"voxel\":" << p.voxel_channels << ",\"proto\":" << p.proto_dims
      << ",\"blocks\":" << p.convnext_blocks << ",\"groups\":" << p.noisy_groups
      << ",\"points\":" << p.query_points << ",\"width\":" << c.camera.image.width
      << ",\"height\":" << c.camera.image.height << ",\"d_min\":" << c.camera.depth.d_min
      << ",\"d_step\":" << c.camera.depth.step << ",\"bins\":" << c.camera.depth.Bins()
      << ",\"origin\":[" << double{splat.origin.x()} << "," << double{splat.origin.y()} << ","
      << double{splat.origin.z()} << "],\"splat_voxel\":" << double{splat.voxel_size}
      << ",\"splat_dims\":" << dims(splat) << ",\"grid_dims\":" << dims(o.grid) << "}";
    return j.str();
}

// Runs the Python step; its "key value" lines, empty when it failed.
std::map<std::string, std::string> PythonStep(const std::string& script, const std::string& config,
                                              std::int64_t batch, int steps, int threads,
                                              double lr) {
    std::string cmd = std::string("LD_PRELOAD=") + OCCNL_TCMALLOC_PATH + " /usr/bin/python3 " +
                      script + " '" + config + "' " + std::to_string(batch) + " " +
                      std::to_string(steps) + " " + std::to_string(threads) + " " +
                      std::to_string(lr);
    std::map<std::string, std::string> out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return out;
    char key[64], value[128];
    while (std::fscanf(p, "%63s %127s", key, value) == 2) out[key] = value;
    if (::pclose(p) != 0) out.clear();
    return out;
}

int Run(int argc, char** argv) {
    std::string config_path, python = OCCNL_BENCH_DIR "/perf/protoocc_step.py";
    int steps = 3;
    std::int64_t batch = 2;
    int threads = 2;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--config") config_path = argv[i + 1];
        if (a == "--steps") steps = std::stoi(argv[i + 1]);
        if (a == "--batch") batch = std::stoll(argv[i + 1]);
        if (a == "--threads") threads = std::stoi(argv[i + 1]);
        if (a == "--python") python = argv[i + 1];
    }
    const int default_threads = torch::get_num_threads();
    torch::set_num_threads(threads);
    if (config_path.empty()) {
        std::fprintf(
            stderr,
            "usage: bench_protoocc_step --config FILE [--steps N] [--batch B] [--threads T] "
            "[--python FILE|none]\n");
        return 2;
    }
    const TrainConfig c = LoadTrainConfig(config_path);
    if (c.model != "protoocc") {
        std::fprintf(stderr, "bench_protoocc_step: %s: model.name is %s, not protoocc\n",
                     config_path.c_str(), c.model.c_str());
        return 2;
    }
    occ::GridSpec pack;  // SemanticKITTI's grid
    pack.voxel_size = 0.2f;
    pack.dims = {256, 256, 32};
    ProtoOccModelOptions o;
    o.config = c.protoocc;
    o.config.image_weights.clear();
    o.camera = c.camera;
    o.grid = Coarsen(pack, c.downsample);
    torch::manual_seed(1);
    const std::shared_ptr<SscBackbone> model = MakeProtoOcc(o);
    model->train();
    torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(c.lr));
    const int w = c.camera.image.width, h = c.camera.image.height;
    ModelInput in;
    in.image = torch::randn({batch, 3, h, w});
    in.p2 = KittiP2(batch, static_cast<double>(w) / 1241.0);
    in.lidar2cam = KittiTr(batch);
    in.post_rot = torch::eye(3, torch::kDouble).unsqueeze(0).repeat({batch, 1, 1});
    in.post_tran = torch::zeros({batch, 3}, torch::kDouble);
    in.bda = torch::eye(4, torch::kDouble).unsqueeze(0).repeat({batch, 1, 1});
    const auto& d = o.grid.dims;
    StepTargets t;
    t.output = torch::randint(0, 20, {batch, d[0], d[1], d[2]}, torch::kLong);
    t.output.masked_fill_(t.output > 12, 0);  // mostly empty, as scenes are
    t.target = t.output.view({batch, d[0] / 2, 2, d[1] / 2, 2, d[2] / 2, 2})
                   .amax({2, 4, 6});  // the largest class id: the released x2 rule's first case
    t.depth = torch::randint(-1, c.camera.depth.Bins(), {batch, h / 16, w / 16}, torch::kLong);
    const BaseLoss base{std::make_shared<WeightedCrossEntropy>(), c.sem_scal, c.geo_scal,
                        c.ce_weight};
    double loss = 0.0;
    const auto step = [&] {
        opt.zero_grad();
        const SscOutput out = model->Forward(in);
        const torch::Tensor l = model->BaseLossOf(out, t, base, nullptr);
        l.backward();
        opt.step();
        loss = l.item<double>();
    };
    step();  // the first step allocates; not timed
    const double s = occ::bench::MedianSeconds(steps, step);
    std::printf(
        "config %s (%s, stem %d, voxel channels %d, %d x %d images, grid %lld x %lld x %lld)\n",
        config_path.c_str(), c.protoocc.image_backbone.c_str(), c.protoocc.image_width,
        c.protoocc.voxel_channels, w, h, static_cast<long long>(d[0]), static_cast<long long>(d[1]),
        static_cast<long long>(d[2]));
    std::printf("cpu %s, %d threads (LibTorch's default here: %d), batch %lld\n",
                occ::bench::CpuModel().c_str(), torch::get_num_threads(), default_threads,
                static_cast<long long>(batch));
    std::printf("parameters %lld\n", static_cast<long long>(CountParameters(*model)));
    std::printf("C++ step %.3f s (median of %d), loss %.3f, peak RSS %.2f GiB\n", s, steps, loss,
                PeakRssGiB());
    std::fflush(stdout);
    if (python == "none") return 0;
    const auto py = PythonStep(python, PythonConfig(c, o), batch, steps, threads, c.lr);
    if (py.count("step") == 0) {
        std::printf("Python step: %s failed (python3-torch and python3-scipy installed?)\n",
                    python.c_str());
        return 1;
    }
    if (py.at("parameters") != std::to_string(CountParameters(*model)) ||
        py.at("names") != NamesDigest(*model)) {
        std::printf("Python step: not the same network (parameters %s, names %s; C++ names %s)\n",
                    py.at("parameters").c_str(), py.at("names").c_str(),
                    NamesDigest(*model).c_str());
        return 1;
    }
    const double py_s = std::stod(py.at("step"));
    std::printf(
        "Python step %.3f s (median of %d; the same parameter names and shapes), loss %s, peak "
        "RSS %.2f GiB\n",
        py_s, steps, py.at("loss").c_str(), std::stod(py.at("rss")));
    std::printf("Python / C++ %.2fx\n", py_s / s);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return Run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_protoocc_step: %s\n", e.what());
        return 1;
    }
}
