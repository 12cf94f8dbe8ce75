#include "Config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "methods/MethodYaml.hpp"
#include "occ/core/Error.hpp"
#include "occ/eval/GroundTruth.hpp"

namespace occ::train {

double TrainConfig::EmaMomentum(std::int64_t step) const {
    // Mean Teacher's ramp (Tarvainen & Valpola 2017): d_t = min(d, 1 - 1 / (t + 1)), t the
    // number of steps taken, so the teacher starts as the student and never averages in the
    // random initialisation.
    if (!ema_ramp) return ema_momentum;
    return std::min(ema_momentum, 1.0 - 1.0 / static_cast<double>(step + 1));
}

double TrainConfig::LearningRate(int epoch) const {
    double lr_e = lr;
    for (const int s : lr_steps) {
        if (epoch >= s) lr_e *= lr_gamma;
    }
    return lr_e;
}

namespace {

template <typename T>
void Read(const YAML::Node& node, const std::string& key, T& value, const std::string& what,
          const std::string& section) {
    const YAML::Node v = node[key];
    if (!v) return;
    try {
        value = v.as<T>();
    } catch (const YAML::Exception&) {
        Fail(what, ": ", section, ".", key, ": ill-typed value");
    }
}

void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const std::string& what,
              const std::string& section) {
    if (!node) return;
    if (!node.IsMap()) Fail(what, ": ", section, " must be a mapping");
    for (const auto& e : node) {
        const std::string k = e.first.as<std::string>();
        if (keys.count(k) == 0)
            Fail(what, ": ", section.empty() ? "" : section + ": ", "unknown key '", k, "'");
    }
}

std::vector<std::string> Sequences(const std::vector<int>& numbers) {
    std::vector<std::string> out;
    for (const int s : numbers) out.push_back(eval::NormalizeSequence(std::to_string(s)));
    return out;
}

// Every setting's range, checked once (a message names the key and what is allowed).
void Validate(const TrainConfig& c, const std::string& what) {
    const auto need = [&](bool ok, const char* key, const char* rule) {
        if (!ok) Fail(what, ": ", key, " must be ", rule);
    };
    const auto positive = [](double v) { return v > 0 && std::isfinite(v); };
    const auto non_negative = [](double v) { return v >= 0 && std::isfinite(v); };
    need(!c.train_sequences.empty(), "data.train_sequences", "a non-empty list");
    need(c.head_width == 8 || c.head_width == 16 || c.head_width == 32, "model.head_width",
         "8, 16 or 32");
    need(c.epochs >= 1, "train.epochs", ">= 1");
    need(c.batch_size >= 1, "train.batch_size", ">= 1");
    need(positive(c.lr), "train.lr", "positive");
    need(non_negative(c.weight_decay), "train.weight_decay", ">= 0");
    need(positive(c.lr_gamma), "train.lr_gamma", "positive");
    for (const int s : c.lr_steps) need(s >= 1, "train.lr_steps", "epochs >= 1");
    need(non_negative(c.grad_clip), "train.grad_clip", ">= 0 (0 = off)");
    need(c.downsample >= 1, "data.downsample", ">= 1");
    need(c.label_downscale == "lmscnet" || c.label_downscale == "monoscene", "data.label_downscale",
         "lmscnet or monoscene");
    need(c.workers >= 0, "data.workers", ">= 0");
    need(c.max_train_frames >= 0, "data.max_train_frames", ">= 0 (0 = all)");
    need(c.max_valid_frames >= 0, "data.max_valid_frames", ">= 0 (0 = all)");
    need(c.validate_every >= 0, "train.validate_every", ">= 0 (0 = never)");
    need(c.threads >= 0, "train.threads", ">= 0 (0 = LibTorch's default)");
    need(c.ema_momentum >= 0 && c.ema_momentum < 1, "train.ema_momentum", "in [0, 1)");
    need(c.class_weights == "pack" || c.class_weights == "none", "loss.class_weights",
         "pack or none");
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
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        Fail(what, ": not valid YAML (", e.what(), ")");
    }
    OnlyKeys(root, {"name", "model", "data", "train", "loss", "method"}, what, "");
    TrainConfig c;
    c.source = what;
    Read(root, "name", c.name, what, "");
    const YAML::Node model = root["model"];
    OnlyKeys(model, {"name", "heads", "head_width"}, what, "model");
    if (model) {
        Read(model, "name", c.model, what, "model");
        Read(model, "head_width", c.head_width, what, "model");
        std::string heads = "single";
        Read(model, "heads", heads, what, "model");
        if (heads != "single" && heads != "multi")
            Fail(what, ": model.heads must be single or multi");
        c.multi_scale = heads == "multi";
    }
    if (c.model != "lmscnet")
        Fail(what, ": model.name '", c.model, "' is not a known backbone (lmscnet)");
    const YAML::Node data = root["data"];
    OnlyKeys(data,
             {"train_variant", "train_sequences", "valid_variant", "valid_sequences", "downsample",
              "label_downscale", "flip", "workers", "max_train_frames", "max_valid_frames"},
             what, "data");
    if (data) {
        Read(data, "train_variant", c.train_variant, what, "data");
        Read(data, "valid_variant", c.valid_variant, what, "data");
        std::vector<int> seqs;
        Read(data, "train_sequences", seqs, what, "data");
        c.train_sequences = Sequences(seqs);
        seqs.clear();
        Read(data, "valid_sequences", seqs, what, "data");
        c.valid_sequences = Sequences(seqs);
        Read(data, "downsample", c.downsample, what, "data");
        Read(data, "label_downscale", c.label_downscale, what, "data");
        Read(data, "flip", c.flip, what, "data");
        Read(data, "workers", c.workers, what, "data");
        Read(data, "max_train_frames", c.max_train_frames, what, "data");
        Read(data, "max_valid_frames", c.max_valid_frames, what, "data");
    }
    const YAML::Node train = root["train"];
    OnlyKeys(train,
             {"epochs", "batch_size", "lr", "weight_decay", "lr_steps", "lr_gamma", "grad_clip",
              "ema_momentum", "ema_ramp", "seed", "validate_every", "threads"},
             what, "train");
    if (train) {
        Read(train, "epochs", c.epochs, what, "train");
        Read(train, "batch_size", c.batch_size, what, "train");
        Read(train, "lr", c.lr, what, "train");
        Read(train, "weight_decay", c.weight_decay, what, "train");
        Read(train, "lr_steps", c.lr_steps, what, "train");
        Read(train, "lr_gamma", c.lr_gamma, what, "train");
        Read(train, "grad_clip", c.grad_clip, what, "train");
        Read(train, "ema_momentum", c.ema_momentum, what, "train");
        Read(train, "ema_ramp", c.ema_ramp, what, "train");
        Read(train, "seed", c.seed, what, "train");
        Read(train, "validate_every", c.validate_every, what, "train");
        Read(train, "threads", c.threads, what, "train");
    }
    const YAML::Node loss = root["loss"];
    OnlyKeys(loss, {"class_weights", "sem_scal", "geo_scal"}, what, "loss");
    if (loss) {
        Read(loss, "class_weights", c.class_weights, what, "loss");
        Read(loss, "sem_scal", c.sem_scal, what, "loss");
        Read(loss, "geo_scal", c.geo_scal, what, "loss");
    }
    ReadMethod(root["method"], what, c.method);
    Validate(c, what);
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
    std::ifstream in(path);
    if (!in) Fail(path, ": cannot open");
    std::stringstream s;
    s << in.rdbuf();
    return ParseTrainConfig(s.str(), path);
}

std::string TrainConfig::ToYaml() const {
    YAML::Emitter out;
    const auto numbers = [](const std::vector<std::string>& seqs) {
        std::vector<int> n;
        for (const std::string& s : seqs) n.push_back(std::stoi(s));
        return n;
    };
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << name;
    out << YAML::Key << "model" << YAML::Value << YAML::BeginMap << YAML::Key << "name"
        << YAML::Value << model << YAML::Key << "heads" << YAML::Value
        << (multi_scale ? "multi" : "single") << YAML::Key << "head_width" << YAML::Value
        << head_width << YAML::EndMap;
    out << YAML::Key << "data" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "train_variant" << YAML::Value << train_variant;
    out << YAML::Key << "train_sequences" << YAML::Value << YAML::Flow << numbers(train_sequences);
    out << YAML::Key << "valid_variant" << YAML::Value << valid_variant;
    out << YAML::Key << "valid_sequences" << YAML::Value << YAML::Flow << numbers(valid_sequences);
    out << YAML::Key << "downsample" << YAML::Value << downsample;
    out << YAML::Key << "label_downscale" << YAML::Value << label_downscale;
    out << YAML::Key << "flip" << YAML::Value << flip;
    out << YAML::Key << "workers" << YAML::Value << workers;
    out << YAML::Key << "max_train_frames" << YAML::Value << max_train_frames;
    out << YAML::Key << "max_valid_frames" << YAML::Value << max_valid_frames;
    out << YAML::EndMap;
    out << YAML::Key << "train" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "epochs" << YAML::Value << epochs;
    out << YAML::Key << "batch_size" << YAML::Value << batch_size;
    out << YAML::Key << "lr" << YAML::Value << lr;
    out << YAML::Key << "weight_decay" << YAML::Value << weight_decay;
    out << YAML::Key << "lr_steps" << YAML::Value << YAML::Flow << lr_steps;
    out << YAML::Key << "lr_gamma" << YAML::Value << lr_gamma;
    out << YAML::Key << "grad_clip" << YAML::Value << grad_clip;
    out << YAML::Key << "ema_momentum" << YAML::Value << ema_momentum;
    out << YAML::Key << "ema_ramp" << YAML::Value << ema_ramp;
    out << YAML::Key << "seed" << YAML::Value << seed;
    out << YAML::Key << "validate_every" << YAML::Value << validate_every;
    out << YAML::Key << "threads" << YAML::Value << threads;
    out << YAML::EndMap;
    out << YAML::Key << "loss" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "class_weights" << YAML::Value << class_weights;
    out << YAML::Key << "sem_scal" << YAML::Value << sem_scal;
    out << YAML::Key << "geo_scal" << YAML::Value << geo_scal;
    out << YAML::EndMap;
    out << YAML::Key << "method" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << method.name;
    for (const auto& [k, v] : method.params.Scalars()) out << YAML::Key << k << YAML::Value << v;
    for (const auto& [k, v] : method.params.Lists())
        out << YAML::Key << k << YAML::Value << YAML::Flow << v;
    out << YAML::EndMap << YAML::EndMap;
    return std::string(out.c_str()) + "\n";
}

}  // namespace occ::train
