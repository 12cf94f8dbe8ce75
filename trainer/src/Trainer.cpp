#include "Trainer.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/core/Generator.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "Data.hpp"
#include "Downsample.hpp"
#include "Losses.hpp"
#include "Model.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/eval/Scores.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::train {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string DeviceReport() {
    return Str("LibTorch ", TORCH_VERSION, ", CUDA ",
               torch::cuda::is_available() ? "available" : "not available", " (",
               torch::cuda::device_count(), " device(s))");
}

namespace {

double Since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

torch::Device ParseDevice(const std::string& text) {
    if (text == "cpu") return torch::kCPU;
    if (text.rfind("cuda", 0) == 0) {
        if (!torch::cuda::is_available())
            Fail("--device ", text, ": CUDA is not available in this LibTorch build or machine");
        return torch::Device(text);
    }
    Fail("--device ", text, ": expected cpu, cuda or cuda:N");
}

// EMA update, as timm's ModelEmaV2: ema = d * ema + (1 - d) * model for the parameters and the
// floating-point buffers (BatchNorm statistics, so that they match the averaged weights); integer
// buffers (BatchNorm's step counters) are copied.
void UpdateEma(SscBackbone& ema, const SscBackbone& model, double d) {
    torch::NoGradGuard no_grad;
    const auto params = model.named_parameters(true);
    for (auto& p : ema.named_parameters(true)) p.value().mul_(d).add_(params[p.key()], 1.0 - d);
    const auto buffers = model.named_buffers(true);
    for (auto& b : ema.named_buffers(true)) {
        if (b.value().is_floating_point())
            b.value().mul_(d).add_(buffers[b.key()], 1.0 - d);
        else
            b.value().copy_(buffers[b.key()]);
    }
}

// Multi-scale targets with LMSCNet's label downscaling, from the full-scale batch target.
std::vector<torch::Tensor> AuxTargets(const torch::Tensor& target, const GridSpec& grid,
                                      const torch::Device& device) {
    std::vector<torch::Tensor> out;
    const torch::Tensor cpu = target.to(torch::kCPU).to(torch::kUInt8).contiguous();
    for (const int s : {2, 4, 8}) {
        const GridSpec coarse = Coarsen(grid, s);
        std::vector<torch::Tensor> batch;
        for (std::int64_t b = 0; b < cpu.size(0); ++b) {
            const torch::Tensor one = cpu[b].contiguous();
            const std::vector<std::uint8_t> labels(one.data_ptr<std::uint8_t>(),
                                                   one.data_ptr<std::uint8_t>() + one.numel());
            std::vector<std::uint8_t> d = DownsampleLabels(labels, grid, s);
            batch.push_back(torch::from_blob(d.data(),
                                             {coarse.dims[0], coarse.dims[1], coarse.dims[2]},
                                             torch::kUInt8)
                                .to(torch::kLong));
        }
        out.push_back(torch::stack(batch).to(device));
    }
    return out;
}

struct Scores {
    double iou = 0.0, miou = 0.0;
    eval::SscScores full;
};

// Scores `model` on the valid frames with occ::eval (argmax vs the targets at the training grid).
Scores Validate(SscBackbone& model, const FrameSource& valid, const torch::Device& device) {
    torch::NoGradGuard no_grad;
    model.eval();
    eval::ConfusionMatrix conf;
    for (std::size_t i = 0; i < valid.Size(); ++i) {
        auto [input, target] = valid.Load(i);
        const torch::Tensor pred = model.Forward(input.unsqueeze(0).to(device))
                                       .logits.argmax(1)[0]
                                       .to(torch::kCPU)
                                       .to(torch::kUInt8)
                                       .contiguous();
        const torch::Tensor t = target.to(torch::kUInt8).contiguous();
        eval::AccumulateTrain(pred.data_ptr<std::uint8_t>(), t.data_ptr<std::uint8_t>(),
                              static_cast<std::size_t>(t.numel()), conf);
    }
    model.train();
    Scores s;
    s.full = eval::Score(conf);
    s.iou = s.full.iou_completion;
    s.miou = s.full.iou_mean;
    return s;
}

void SaveCheckpoint(const fs::path& path, SscBackbone& model, SscBackbone& ema,
                    torch::optim::AdamW& opt, int epoch, const std::string& config_yaml) {
    torch::serialize::OutputArchive archive;
    torch::serialize::OutputArchive m, e, o;
    model.save(m);
    ema.save(e);
    opt.save(o);
    archive.write("model", m);
    archive.write("ema", e);
    archive.write("optimizer", o);
    archive.write("epoch", torch::tensor(static_cast<std::int64_t>(epoch)));
    archive.write("config", c10::IValue(config_yaml));
    archive.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
    const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
    archive.save_to(tmp.string());
    fs::rename(tmp, path);
}

int LoadCheckpoint(const fs::path& path, SscBackbone& model, SscBackbone& ema,
                   torch::optim::AdamW& opt, const std::string& config_yaml,
                   const torch::Device& device) {
    torch::serialize::InputArchive archive;
    try {
        archive.load_from(path.string(), device);
    } catch (const c10::Error& e) {
        Fail(path.string(), ": not a readable checkpoint (", e.what_without_backtrace(), ")");
    }
    c10::IValue config;
    archive.read("config", config);
    if (config.toStringRef() != config_yaml)
        Fail(path.string(), ": the run was started with another configuration (see ",
             path.parent_path().parent_path().string(), "/config.yaml); use a fresh run directory");
    torch::serialize::InputArchive m, e, o;
    archive.read("model", m);
    archive.read("ema", e);
    archive.read("optimizer", o);
    model.load(m);
    ema.load(e);
    opt.load(o);
    torch::Tensor epoch, rng;
    archive.read("epoch", epoch);
    archive.read("torch_rng", rng);
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    gen.set_state(rng);
    return static_cast<int>(epoch.item<std::int64_t>());
}

json RecordJson(const EpochRecord& r) {
    json j = {{"epoch", r.epoch},     {"lr", r.lr},
              {"loss", r.loss},       {"first_loss", r.first_loss},
              {"seconds", r.seconds}, {"samples_per_second", r.samples_per_second}};
    if (r.validated) {
        j["valid"] = {{"iou", r.iou}, {"miou", r.miou}};
        j["valid_ema"] = {{"iou", r.ema_iou}, {"miou", r.ema_miou}};
    }
    return j;
}

EpochRecord RecordFromJson(const json& j) {
    EpochRecord r;
    r.epoch = j.at("epoch").get<int>();
    r.lr = j.at("lr").get<double>();
    r.loss = j.at("loss").get<double>();
    r.first_loss = j.at("first_loss").get<double>();
    r.seconds = j.at("seconds").get<double>();
    r.samples_per_second = j.at("samples_per_second").get<double>();
    if (j.contains("valid")) {
        r.validated = true;
        r.iou = j["valid"].at("iou").get<double>();
        r.miou = j["valid"].at("miou").get<double>();
        r.ema_iou = j["valid_ema"].at("iou").get<double>();
        r.ema_miou = j["valid_ema"].at("miou").get<double>();
    }
    return r;
}

void Progress(bool quiet, int epoch, int epochs, std::size_t done, std::size_t total, double loss,
              double rate) {
    if (quiet || ::isatty(2) == 0) return;
    std::fprintf(stderr, "\repoch %d/%d  %zu/%zu  loss %.4f  %.2f samples/s   ", epoch, epochs,
                 done, total, loss, rate);
    std::fflush(stderr);
}

}  // namespace

RunResult RunTraining(const TrainConfig& config, const RunPaths& paths, const RunOptions& options) {
    const torch::Device device = ParseDevice(options.device);
    if (config.threads > 0) torch::set_num_threads(config.threads);
    const auto pack = std::make_shared<const pack::Pack>(pack::Pack::Open(paths.pack));
    const ClassTable& classes = io::DefaultClassTable();
    const auto train = std::make_shared<const FrameSource>(
        pack, config.train_variant, config.train_sequences, paths.input, config.downsample,
        config.max_train_frames);
    std::shared_ptr<const FrameSource> valid;
    if (!config.valid_sequences.empty())
        valid = std::make_shared<const FrameSource>(pack, config.valid_variant,
                                                    config.valid_sequences, paths.input,
                                                    config.downsample, config.max_valid_frames);
    const GridSpec& grid = train->TrainGrid();
    if (grid.dims[0] % 8 != 0 || grid.dims[1] % 8 != 0)
        Fail("training grid ", grid.Describe(),
             ": LMSCNet needs x and y dims that are multiples of 8");

    torch::manual_seed(config.seed);
    std::shared_ptr<SscBackbone> model =
        MakeLmscnet(grid.dims[2], ClassTable::kNumTrain, config.multi_scale);
    model->to(device);
    std::shared_ptr<SscBackbone> ema = model->Copy(device);
    torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(config.lr).weight_decay(
                                                     config.weight_decay));

    // Class weights from the training variant's own counts (losses.md).
    torch::Tensor weights;
    if (config.class_weights == "pack") {
        const pack::ClassCounts& c = pack->GetManifest().Variant(config.train_variant).counts;
        std::array<std::int64_t, 20> counts{};
        for (std::size_t k = 0; k < 20; ++k) counts[k] = c[k];
        weights = ClassWeights(counts);
    }
    BaseLoss loss_fn{std::make_shared<WeightedCrossEntropy>(weights), config.sem_scal,
                     config.geo_scal};

    fs::create_directories(paths.out / "checkpoints");
    const std::string config_yaml = config.ToYaml();
    const fs::path last = paths.out / "checkpoints" / "last.pt";
    RunResult result;
    result.parameters = CountParameters(*model);
    int start = 1;
    if (options.resume) {
        std::error_code ec;
        if (!fs::exists(last, ec)) Fail(last.string(), ": no checkpoint to resume from");
        start = LoadCheckpoint(last, *model, *ema, opt, config_yaml, device) + 1;
        const json log = json::parse(io::ReadText(paths.out / "log.json"));
        for (const json& e : log.at("epochs")) {
            if (e.at("epoch").get<int>() < start) result.epochs.push_back(RecordFromJson(e));
        }
    } else {
        std::error_code ec;
        if (fs::exists(last, ec))
            Fail(paths.out.string(), ": holds a run already (use --resume, or a fresh directory)");
    }
    io::WriteAtomic(paths.out / "config.yaml", config_yaml);

    const auto write_log = [&] {
        json epochs = json::array();
        for (const EpochRecord& r : result.epochs) epochs.push_back(RecordJson(r));
        const json log = {
            {"tool", std::string("occnl-train ") + Version() + " (commit " + GitCommit() + ")"},
            {"torch", TORCH_VERSION},
            {"device", options.device},
            {"model", model->Name()},
            {"parameters", result.parameters},
            {"pack", pack->GetManifest().pack_id},
            {"train_variant", config.train_variant},
            {"grid",
             {{"dims", grid.dims},
              {"voxel_size", grid.voxel_size},
              {"downsample", config.downsample}}},
            {"train_frames", train->Size()},
            {"valid_frames", valid ? valid->Size() : 0},
            {"epochs", epochs}};
        io::WriteAtomic(paths.out / "log.json", log.dump(2) + "\n");
    };

    int ran = 0;
    for (int epoch = start; epoch <= config.epochs; ++epoch) {
        if (options.stop_after > 0 && ran == options.stop_after) break;
        const auto t0 = Clock::now();
        EpochRecord rec;
        rec.epoch = epoch;
        rec.lr = config.LearningRate(epoch);
        for (auto& group : opt.param_groups())
            static_cast<torch::optim::AdamWOptions&>(group.options()).lr(rec.lr);
        auto loader = torch::data::make_data_loader<torch::data::samplers::SequentialSampler>(
            EpochDataset(train, config.seed, epoch, true, config.flip)
                .map(torch::data::transforms::Stack<>()),
            torch::data::DataLoaderOptions()
                .batch_size(static_cast<std::size_t>(config.batch_size))
                .workers(static_cast<std::size_t>(std::max(0, config.workers))));
        double sum = 0.0;
        std::size_t steps = 0, samples = 0;
        model->train();
        for (auto& batch : *loader) {
            const torch::Tensor input = batch.data.to(device);
            const torch::Tensor target = batch.target.to(device);
            const SscOutput out = model->Forward(input);
            const torch::Tensor loss =
                config.multi_scale
                    ? loss_fn(out.logits, target, out.aux_logits, AuxTargets(target, grid, device))
                    : loss_fn(out.logits, target);
            opt.zero_grad();
            loss.backward();
            if (config.grad_clip > 0)
                torch::nn::utils::clip_grad_norm_(model->parameters(), config.grad_clip);
            opt.step();
            UpdateEma(*ema, *model, config.ema_momentum);
            const double l = loss.item<double>();
            if (!std::isfinite(l)) Fail("epoch ", epoch, " step ", steps + 1, ": the loss is ", l);
            if (steps == 0) rec.first_loss = l;
            sum += l;
            ++steps;
            samples += static_cast<std::size_t>(input.size(0));
            Progress(options.quiet, epoch, config.epochs, samples, train->Size(),
                     sum / static_cast<double>(steps), static_cast<double>(samples) / Since(t0));
        }
        rec.loss = sum / static_cast<double>(std::max<std::size_t>(1, steps));
        rec.seconds = Since(t0);
        rec.samples_per_second = static_cast<double>(samples) / rec.seconds;
        if (valid && config.validate_every > 0 &&
            (epoch % config.validate_every == 0 || epoch == config.epochs)) {
            const Scores s = Validate(*model, *valid, device);
            const Scores e = Validate(*ema, *valid, device);
            rec.validated = true;
            rec.iou = s.iou;
            rec.miou = s.miou;
            rec.ema_iou = e.iou;
            rec.ema_miou = e.miou;
        }
        if (!options.quiet && ::isatty(2) != 0) std::fprintf(stderr, "\n");
        result.epochs.push_back(rec);
        SaveCheckpoint(paths.out / "checkpoints" / Str("epoch-", epoch, ".pt"), *model, *ema, opt,
                       epoch, config_yaml);
        SaveCheckpoint(last, *model, *ema, opt, epoch, config_yaml);
        write_log();
        ++ran;
    }
    write_log();

    if (options.predict) {
        if (!valid) Fail("--predict: the configuration has no valid_sequences");
        // Predictions of the trained model (or of its EMA teacher), at the pack's grid, in raw ids
        // (the submission format).
        torch::NoGradGuard no_grad;
        SscBackbone& predictor = options.predict_ema ? *ema : *model;
        predictor.eval();
        const fs::path root = paths.out / "predictions";
        for (std::size_t i = 0; i < valid->Size(); ++i) {
            auto [input, target] = valid->Load(i);
            const torch::Tensor pred = predictor.Forward(input.unsqueeze(0).to(device))
                                           .logits.argmax(1)[0]
                                           .to(torch::kCPU)
                                           .to(torch::kUInt8)
                                           .contiguous();
            std::vector<std::uint8_t> train_ids(pred.data_ptr<std::uint8_t>(),
                                                pred.data_ptr<std::uint8_t>() + pred.numel());
            if (config.downsample > 1)
                train_ids = Upsample(train_ids, pack->Grid(), config.downsample);
            std::vector<std::uint16_t> raw(train_ids.size());
            for (std::size_t v = 0; v < raw.size(); ++v) raw[v] = classes.RawOfTrain(train_ids[v]);
            const FrameRef& f = valid->Frame(i);
            const fs::path dir = root / "sequences" / f.sequence / "predictions";
            fs::create_directories(dir);
            io::WriteVoxelLabels(dir / (io::FrameName(f.frame) + ".label"), raw, pack->Grid());
        }
        result.predictions = root;
    }
    return result;
}

}  // namespace occ::train
