#include "Config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "methods/MethodYaml.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/StrictYaml.hpp"

namespace occ::train {

double TrainConfig::EmaMomentum(std::int64_t step, std::int64_t steps_per_epoch) const {
    // A horizon in epochs: the per-step d whose mean lag 1 / (1 - d) is that many epochs' steps
    // (the paper's d = 0.999 is a horizon of 1,000 steps, 4.2 of its 240-step epochs).
    const double d = ema_horizon_epochs > 0
                         ? 1.0 - 1.0 / std::max(1.0, ema_horizon_epochs *
                                                         static_cast<double>(std::max<std::int64_t>(
                                                             1, steps_per_epoch)))
                         : ema_momentum;
    // Mean Teacher's ramp (Tarvainen & Valpola 2017): d_t = min(d, 1 - 1 / (t + 1)), t the
    // number of steps taken, so the teacher starts as the student and never averages in the
    // random initialisation.
    if (!ema_ramp) return d;
    return std::min(d, 1.0 - 1.0 / static_cast<double>(step + 1));
}

double TrainConfig::LearningRate(int epoch) const {
    double lr_e = lr;
    for (const int s : lr_steps) {
        if (epoch >= s) lr_e *= lr_gamma;
    }
    return lr_e;
}

namespace {

std::vector<std::string> Sequences(const std::vector<int>& numbers) {
    std::vector<std::string> out;
    for (const int s : numbers) out.push_back(io::NormalizeSequence(std::to_string(s)));
    return out;
}

std::vector<int> Numbers(const std::vector<std::string>& sequences) {
    std::vector<int> n;
    for (const std::string& s : sequences) n.push_back(std::stoi(s));
    return n;
}

template <typename T>
yaml::Rule<T> Is(const char* text, std::function<bool(const T&)> ok) {
    return {text, std::move(ok)};
}

bool Positive(const double& v) { return v > 0 && std::isfinite(v); }
bool NonNegative(const double& v) { return v >= 0 && std::isfinite(v); }

// The camera section's keys (ProtoOcc's SemanticKITTI values by default).
void BindCamera(CameraDataConfig& c, yaml::Fields& f) {
    f("enabled", c.enabled);
    const auto size =
        Is<int>("a positive multiple of 16", [](const int& v) { return v > 0 && v % 16 == 0; });
    f("width", c.image.width, size);
    f("height", c.image.height, size);
    std::vector<double> resize = {c.image.resize_lo, c.image.resize_hi};
    const auto range =
        Is<std::vector<double>>("[lo, hi] with lo <= hi", [](const std::vector<double>& r) {
            return r.size() == 2 && r[0] <= r[1] && std::isfinite(r[0]) && std::isfinite(r[1]);
        });
    f("resize", resize, range);
    std::vector<double> crop_h = {c.image.crop_h_lo, c.image.crop_h_hi};
    f("crop_h", crop_h, range);
    if (f.Reading()) {
        c.image.resize_lo = resize.at(0);
        c.image.resize_hi = resize.at(1);
        c.image.crop_h_lo = crop_h.at(0);
        c.image.crop_h_hi = crop_h.at(1);
    }
    f("rotate_deg", c.image.rotate_deg, Is<double>(">= 0", NonNegative));
    f("flip", c.image.flip);
    f("bda_flip", c.bda_flip);
    f("depth_min", c.depth.d_min, Is<double>("positive", Positive));
    f("depth_max", c.depth.d_max, Is<double>("positive", Positive));
    f("depth_step", c.depth.step, Is<double>("positive", Positive));
    f("depth_patch", c.depth.patch, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
    const auto three = Is<std::vector<double>>(
        "three numbers (R, G, B)", [](const std::vector<double>& v) { return v.size() == 3; });
    f("mean", c.mean, three);
    f("std", c.std, three);
}

// The protoocc section's keys.
void BindProtoOcc(ProtoOccConfig& c, yaml::Fields& f) {
    f("image_backbone", c.image_backbone,
      Is<std::string>("resnet18, resnet34, resnet50 or resnet101", [](const std::string& v) {
          return v == "resnet18" || v == "resnet34" || v == "resnet50" || v == "resnet101";
      }));
    const auto width = Is<int>("in [1, 4096]", [](const int& v) { return v >= 1 && v <= 4096; });
    f("image_width", c.image_width, width);
    f("neck_channels", c.neck_channels, width);
    f("context", c.context, width);
    f("voxel_channels", c.voxel_channels,
      Is<int>("a positive multiple of 8 (8 attention heads)",
              [](const int& v) { return v >= 8 && v % 8 == 0 && v <= 4096; }));
    f("proto_dims", c.proto_dims, width);
    f("convnext_blocks", c.convnext_blocks, Is<int>(">= 0", [](const int& v) { return v >= 0; }));
    f("noisy_groups", c.noisy_groups,
      Is<int>("in [0, 8]", [](const int& v) { return v >= 0 && v <= 8; }));
    f("lovasz_weight", c.lovasz_weight, Is<double>(">= 0", NonNegative));
    f("query_class_weight", c.query_class_weight, Is<double>(">= 0", NonNegative));
    f("mask_weight", c.mask_weight, Is<double>(">= 0", NonNegative));
    f("dice_weight", c.dice_weight, Is<double>(">= 0", NonNegative));
    f("depth_weight", c.depth_weight, Is<double>(">= 0", NonNegative));
    f("query_points", c.query_points, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
    if (f.Reading() || !c.image_weights.empty()) f("image_weights", c.image_weights);
    if (f.Reading() || !c.init_from.empty()) f("init_from", c.init_from);
}

// Every key of a configuration, declared once with its range: the reader, the checks and the
// writer (ToYaml, whose text the run records and the benchmark hashes) all come from here. The
// order is the order ToYaml writes. `method` is written and read by its own code.
void BindFields(TrainConfig& c, yaml::Fields& root) {
    root("name", c.name);
    root.Section("model", [&](yaml::Fields& f) {
        f("name", c.model);
        std::string heads = c.multi_scale ? "multi" : "single";
        f("heads", heads, Is<std::string>("single or multi", [](const std::string& h) {
              return h == "single" || h == "multi";
          }));
        c.multi_scale = heads == "multi";
        f("head_width", c.head_width,
          Is<int>("8, 16 or 32", [](const int& w) { return w == 8 || w == 16 || w == 32; }));
    });
    root.Section("data", [&](yaml::Fields& f) {
        f("train_variant", c.train_variant);
        std::vector<int> train = Numbers(c.train_sequences);
        f("train_sequences", train);
        c.train_sequences = Sequences(train);
        f("valid_variant", c.valid_variant);
        std::vector<int> valid = Numbers(c.valid_sequences);
        f("valid_sequences", valid);
        c.valid_sequences = Sequences(valid);
        f("downsample", c.downsample, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
        f("label_downscale", c.label_downscale,
          Is<std::string>("lmscnet, monoscene or protoocc", [](const std::string& v) {
              return v == "lmscnet" || v == "monoscene" || v == "protoocc";
          }));
        f("flip", c.flip);
        f("workers", c.workers, Is<int>(">= 0", [](const int& v) { return v >= 0; }));
        f("max_train_frames", c.max_train_frames,
          Is<int>(">= 0 (0 = all)", [](const int& v) { return v >= 0; }));
        f("max_valid_frames", c.max_valid_frames,
          Is<int>(">= 0 (0 = all)", [](const int& v) { return v >= 0; }));
    });
    root.Section("train", [&](yaml::Fields& f) {
        f("epochs", c.epochs, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
        f("batch_size", c.batch_size, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
        // Written out only when set, so that every configuration from before it keeps its text
        // (and the benchmark its run ids).
        if (f.Reading() || c.accumulate != 1)
            f("accumulate", c.accumulate, Is<int>(">= 1", [](const int& v) { return v >= 1; }));
        f("lr", c.lr, Is<double>("positive", Positive));
        f("weight_decay", c.weight_decay, Is<double>(">= 0", NonNegative));
        f("lr_steps", c.lr_steps,
          Is<std::vector<int>>("epochs >= 1", [](const std::vector<int>& s) {
              return std::all_of(s.begin(), s.end(), [](int e) { return e >= 1; });
          }));
        f("lr_gamma", c.lr_gamma, Is<double>("positive", Positive));
        f("grad_clip", c.grad_clip, Is<double>(">= 0 (0 = off)", NonNegative));
        f("ema_momentum", c.ema_momentum,
          Is<double>("in [0, 1)", [](const double& d) { return d >= 0 && d < 1; }));
        f("ema_ramp", c.ema_ramp);
        f("ema_horizon_epochs", c.ema_horizon_epochs,
          Is<double>(">= 0 (0 = ema_momentum per step)", NonNegative));
        f("ema_buffers", c.ema_buffers,
          Is<std::string>("copy or average",
                          [](const std::string& v) { return v == "copy" || v == "average"; }));
        f("seed", c.seed);
        if (f.Reading() || c.amp != "off")
            f("amp", c.amp, Is<std::string>("off, bf16 or fp16", [](const std::string& v) {
                  return v == "off" || v == "bf16" || v == "fp16";
              }));
        f("validate_every", c.validate_every,
          Is<int>(">= 0 (0 = never)", [](const int& v) { return v >= 0; }));
        f("threads", c.threads,
          Is<int>(">= 0 (0 = LibTorch's default)", [](const int& v) { return v >= 0; }));
    });
    root.Section("loss", [&](yaml::Fields& f) {
        f("class_weights", c.class_weights,
          Is<std::string>("pack or none",
                          [](const std::string& v) { return v == "pack" || v == "none"; }));
        f("sem_scal", c.sem_scal);
        f("geo_scal", c.geo_scal);
        f("ce_weight", c.ce_weight, Is<double>("positive", Positive));
    });
    if (root.Reading() || c.camera.enabled)
        root.Section("camera", [&](yaml::Fields& f) { BindCamera(c.camera, f); });
    if (root.Reading() || c.model == "protoocc")
        root.Section("protoocc", [&](yaml::Fields& f) { BindProtoOcc(c.protoocc, f); });
    root.Declare("method");
}

// The method section: `name` (base when absent) plus the method's own keys, resolved.
void ReadMethod(const YAML::Node& node, const std::string& what, MethodConfig& m) {
    m.params.where = what + ": method";
    if (node) {
        MethodConfig read = ReadMethodSection(node, m.params.where);
        if (!read.name.empty()) m.name = read.name;
        m.params = std::move(read.params);
    }
    ResolveMethod(m);
}

}  // namespace

TrainConfig ParseTrainConfig(const std::string& text, const std::string& what) {
    const YAML::Node root = yaml::LoadText(text, what);
    TrainConfig c;
    c.source = what;
    yaml::Fields fields = yaml::Fields::Reader(root, {what, ""});
    BindFields(c, fields);
    fields.Close();
    if (c.model != "lmscnet" && c.model != "protoocc")
        Fail(what, ": model.name '", c.model, "' is not a known backbone (lmscnet, protoocc)");
    if (c.train_sequences.empty()) Fail(what, ": data.train_sequences must be a non-empty list");
    if (!(c.camera.depth.d_min < c.camera.depth.d_max))
        Fail(what, ": camera.depth_min must be below camera.depth_max");
    if (c.camera.image.width % c.camera.depth.patch != 0 ||
        c.camera.image.height % c.camera.depth.patch != 0)
        Fail(what, ": camera.width and camera.height must be multiples of camera.depth_patch");
    if (c.camera.enabled && c.model == "lmscnet")
        Fail(what,
             ": camera.enabled: model.name lmscnet reads LiDAR voxels, not images (the camera "
             "model is model.name protoocc)");
    if (c.model == "protoocc" && !c.camera.enabled)
        Fail(what, ": model.name protoocc reads image_2: set camera.enabled: true");
    if (c.model == "protoocc" && c.batch_size < 2)
        Fail(what,
             ": train.batch_size must be at least 2 for protoocc (its depth net's BatchNorm1d over "
             "the camera numbers cannot train on one sample)");
    if (c.model == "protoocc" && c.multi_scale)
        Fail(what, ": model.heads multi is LMSCNet's; protoocc has its voxel head and queries");
    if (c.model != "protoocc" && root["protoocc"])
        Fail(what, ": a protoocc section, but model.name is ", c.model);
    ReadMethod(root["method"], what, c.method);
    return c;
}

std::vector<std::string> ConfigDifferences(const std::string& a, const std::string& b) {
    const YAML::Node na = YAML::Load(a), nb = YAML::Load(b);
    std::set<std::string> out;
    const auto text = [](const YAML::Node& n) { return n ? YAML::Dump(n) : std::string("~"); };
    const auto keys = [](const YAML::Node& x, const YAML::Node& y) {
        std::set<std::string> k;
        for (const YAML::Node& n : {x, y}) {
            if (!n || !n.IsMap()) continue;
            for (const auto& e : n) k.insert(e.first.as<std::string>());
        }
        return k;
    };
    for (const std::string& top : keys(na, nb)) {
        const YAML::Node sa = na[top], sb = nb[top];
        const bool maps = sa && sb && sa.IsMap() && sb.IsMap();
        if (!maps) {
            if (text(sa) != text(sb)) out.insert(top);
            continue;
        }
        for (const std::string& k : keys(sa, sb)) {
            if (text(sa[k]) != text(sb[k])) out.insert(top + "." + k);
        }
    }
    return {out.begin(), out.end()};
}

TrainConfig LoadTrainConfig(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) Fail(path, ": cannot open");
    return ParseTrainConfig(io::ReadText(path), path);
}

std::string TrainConfig::ToYaml() const {
    YAML::Emitter out;
    out << YAML::BeginMap;
    TrainConfig copy = *this;
    yaml::Fields fields = yaml::Fields::Writer(out);
    BindFields(copy, fields);
    out << YAML::Key << "method" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << method.name;
    for (const auto& [k, v] : method.params.Scalars()) out << YAML::Key << k << YAML::Value << v;
    for (const auto& [k, v] : method.params.Lists())
        out << YAML::Key << k << YAML::Value << YAML::Flow << v;
    out << YAML::EndMap << YAML::EndMap;
    return std::string(out.c_str()) + "\n";
}

}  // namespace occ::train
