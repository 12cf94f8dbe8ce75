#include "Trainer.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/core/Generator.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "Amp.hpp"
#include "Distributed.hpp"
#include "Downsample.hpp"
#include "Losses.hpp"
#include "Model.hpp"
#include "RunData.hpp"
#include "methods/Method.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/eval/Scores.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/VoxelIo.hpp"
#include "protoocc/ProtoOccModel.hpp"

namespace occ::train {

namespace fs = std::filesystem;
using nlohmann::json;

std::string DeviceReport() {
    return Str("LibTorch ", TORCH_VERSION, ", CUDA ",
               torch::cuda::is_available() ? "available" : "not available", " (",
               torch::cuda::device_count(), " device(s))");
}

namespace {

// "cuda" in a multi-process run is the rank's own GPU: cuda:LOCAL_RANK when the process sees
// every GPU of its node, cuda:0 when it sees one (Slurm's --gpus-per-task=1 gives each task its
// own as CUDA_VISIBLE_DEVICES).
std::string DeviceOfRank(const std::string& device, const DistEnv& env) {
    if (device != "cuda" || env.world == 1 || !torch::cuda::is_available()) return device;
    const auto visible = static_cast<int>(torch::cuda::device_count());
    if (visible == 1) return "cuda:0";
    if (env.local_rank >= visible)
        Fail("--device cuda: local rank ", env.local_rank, " but only ", visible,
             " GPUs are visible; start one process per GPU");
    return Str("cuda:", env.local_rank);
}

torch::Device ParseDevice(const std::string& text) {
    if (text == "cpu") return torch::kCPU;
    if (text.rfind("cuda", 0) == 0) {
        if (!torch::cuda::is_available())
            Fail("--device ", text, ": CUDA is not available in this LibTorch build or machine");
        return torch::Device(text);
    }
    FailUsage("--device ", text, ": expected cpu, cuda or cuda:N");
}

// The argmax of `model` on valid frame i, on the CPU as train ids.
torch::Tensor PredictFrame(SscBackbone& model, const RunData& data, std::size_t i,
                           const torch::Device& device) {
    return model.Forward(data.Valid(i).first.To(device))
        .Prediction()
        .argmax(1)[0]
        .to(torch::kCPU)
        .to(torch::kUInt8)
        .contiguous();
}

// Scores `model` on the valid frames with occ::eval (argmax vs the targets at the training grid).
// With several processes each scores every world-th frame and the confusion matrices are summed
// (integer counts: the same scores as one process).
eval::SscScores Validate(SscBackbone& model, const RunData& data, const torch::Device& device,
                         Collective& comm) {
    torch::NoGradGuard no_grad;
    model.eval();
    eval::ConfusionMatrix conf;
    const auto world = static_cast<std::size_t>(comm.World());
    for (std::size_t i = static_cast<std::size_t>(comm.Rank()); i < data.ValidSize(); i += world) {
        const torch::Tensor pred = PredictFrame(model, data, i, device);
        const torch::Tensor t = data.Valid(i).second;
        eval::AccumulateTrain(pred.data_ptr<std::uint8_t>(), t.data_ptr<std::uint8_t>(),
                              static_cast<std::size_t>(t.numel()), conf);
    }
    if (comm.World() > 1) {
        torch::Tensor counts =
            torch::from_blob(conf.Data(), {eval::kNumClasses * eval::kNumClasses}, torch::kLong)
                .clone();
        comm.AllReduceSum(counts);
        std::memcpy(conf.Data(), counts.data_ptr<std::int64_t>(),
                    sizeof(std::uint64_t) * static_cast<std::size_t>(counts.numel()));
    }
    model.train();
    return eval::Score(conf);
}

json RecordJson(const EpochRecord& r) {
    json j = {{"epoch", r.epoch},
              {"lr", r.lr},
              {"loss", r.loss},
              {"first_loss", r.first_loss},
              {"seconds", r.seconds},
              {"samples_per_second", r.samples_per_second},
              {"processes", r.processes},
              {"steps", r.steps},
              {"sync_seconds", r.sync_seconds},
              {"terms", r.terms}};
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
    r.processes = j.value("processes", 1);
    r.steps = j.value("steps", std::int64_t{0});
    r.sync_seconds = j.value("sync_seconds", 0.0);
    if (j.contains("terms")) r.terms = j["terms"].get<std::map<std::string, double>>();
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

// A checkpoint file: the line "OCCNL-CHECKPOINT 1 sha256 <hex> bytes <n>", then the LibTorch
// archive. The hash is checked before a byte of it is loaded, so a damaged or altered checkpoint
// is refused instead of resuming into different numbers.
constexpr const char* kCheckpointMagic = "OCCNL-CHECKPOINT 1";

std::string SealCheckpoint(const std::string& archive) {
    return Str(kCheckpointMagic, " sha256 ", Sha256::Hex(archive.data(), archive.size()), " bytes ",
               archive.size(), "\n", archive);
}

std::string OpenCheckpoint(const fs::path& path) {
    const std::string file = io::ReadText(path);
    const auto eol = file.find('\n');
    const std::string head = file.substr(0, eol == std::string::npos ? 0 : eol);
    char hex[65] = {};
    unsigned long long size = 0;
    const std::string format = std::string(kCheckpointMagic) + " sha256 %64[0-9a-f] bytes %llu";
    if (eol == std::string::npos || std::sscanf(head.c_str(), format.c_str(), hex, &size) != 2)
        Fail(path.string(), ": not an OccNL checkpoint (no \"", kCheckpointMagic, "\" header)");
    const std::string archive = file.substr(eol + 1);
    if (archive.size() != size)
        Fail(path.string(), ": ", archive.size(), " bytes of archive, the header says ", size,
             " (truncated?)");
    if (Sha256::Hex(archive.data(), archive.size()) != hex)
        Fail(path.string(), ": its SHA-256 does not match its header; the checkpoint is damaged");
    return archive;
}

// One training run: set-up, resume, the epoch loop, validation, checkpoints and predictions, each
// a member; the method (methods/) turns every batch into the loss.
class Trainer {
  public:
    Trainer(const TrainConfig& config, const RunPaths& paths, const RunOptions& options)
        : config_(config),
          paths_(paths),
          options_(options),
          env_(DistEnvFromEnvironment()),
          device_(ParseDevice(DeviceOfRank(options.device, env_))),
          rule_(ParseLabelDownscale(config.label_downscale)),
          amp_(ParseAmpMode(config.amp)),
          scaler_(amp_ == AmpMode::kFp16) {
        if (amp_ == AmpMode::kFp16 && !device_.is_cuda())
            Fail("train.amp fp16 needs --device cuda (autocast on the CPU is bf16)");
        ResolveMethod(config_.method);  // a no-op for parsed configurations
        if (config_.threads > 0) torch::set_num_threads(config_.threads);
        comm_ = Connect(env_, std::chrono::seconds(options_.dist_timeout), device_);
        lead_ = comm_->Rank() == 0;
        result_.rank = comm_->Rank();
        result_.world = comm_->World();
        SetUpData();
        SetUpModel();
        config_yaml_ = config_.ToYaml();
    }

    RunResult Run() {
        const int start = Start();
        if (options_.validate_only) {
            if (data_->ValidSize() == 0)
                Fail("--validate-only: the configuration has no valid_sequences");
            EpochRecord rec;
            rec.epoch = start - 1;
            rec.processes = comm_->World();
            ValidateInto(rec);
            result_.validation = rec;
            return result_;
        }
        int ran = 0;
        for (int epoch = start; epoch <= config_.epochs; ++epoch) {
            if (options_.stop_after > 0 && ran == options_.stop_after) break;
            EpochRecord rec = TrainEpoch(epoch);
            if (data_->ValidSize() > 0 && config_.validate_every > 0 &&
                (epoch % config_.validate_every == 0 || epoch == config_.epochs))
                ValidateInto(rec);
            result_.epochs.push_back(rec);
            CheckSameState(Str("after epoch ", epoch));
            if (lead_) {
                SaveCheckpoint(paths_.out / "checkpoints" / Str("epoch-", epoch, ".pt"), epoch);
                SaveCheckpoint(LastCheckpoint(), epoch);
                WriteLog();
            }
            ++ran;
        }
        if (!lead_) return result_;  // rank 0 alone writes the log and the predictions
        WriteLog();
        if (options_.predict) result_.predictions = Predict();
        return result_;
    }

  private:
    void SetUpData() {
        pack_ = std::make_shared<const pack::Pack>(pack::Pack::Open(paths_.pack));
        data_ = MakeRunData(config_, pack_, paths_.input, config_.model == "protoocc");
        grid_ = data_->Grid();
        if (config_.model == "lmscnet" && (grid_.dims[0] % 8 != 0 || grid_.dims[1] % 8 != 0))
            Fail("training grid ", grid_.Describe(),
                 ": LMSCNet needs x and y dims that are multiples of 8");
    }

    std::shared_ptr<SscBackbone> MakeModel() const {
        if (config_.model == "protoocc") {
            ProtoOccModelOptions o;
            o.config = config_.protoocc;
            o.camera = config_.camera;
            o.grid = grid_;
            o.classes = ClassTable::kNumTrain;
            return MakeProtoOcc(o);
        }
        return MakeLmscnet(grid_.dims[2], ClassTable::kNumTrain, config_.multi_scale,
                           config_.head_width);
    }

    // protoocc.image_weights and protoocc.init_from (before the EMA copy and the optimizer).
    void LoadInitialWeights() {
        const ProtoOccConfig& p = config_.protoocc;
        if (config_.model != "protoocc") return;
        std::error_code ec;
        if (!p.image_weights.empty() && !fs::exists(p.image_weights, ec))
            Fail("protoocc.image_weights ", p.image_weights,
                 ": missing; write it where there is internet with scripts/export_resnet50.py "
                 "--out ",
                 p.image_weights, " (torchvision's ImageNet ", p.image_backbone,
                 "; --depth for another), or give its path");
        if (!p.image_weights.empty())
            image_weights_sha_ = LoadImageWeights(*model_, p.image_weights);
        if (!p.init_from.empty()) {
            const std::string bytes = OpenCheckpoint(p.init_from);
            std::istringstream payload(bytes);
            torch::serialize::InputArchive archive, m;
            try {
                archive.load_from(payload, torch::kCPU);
                archive.read("model", m);
                model_->load(m);
            } catch (const c10::Error& e) {
                std::string what = e.what_without_backtrace();
                Fail(p.init_from, ": protoocc.init_from: not a checkpoint of this model (",
                     what.substr(0, what.find('\n')), ")");
            }
            const std::vector<std::uint8_t> file = io::ReadBytes(p.init_from);  // as sha256sum
            init_from_sha_ = Sha256::Hex(file.data(), file.size());
        }
    }

    void SetUpModel() {
        torch::manual_seed(config_.seed);
        model_ = MakeModel();
        LoadInitialWeights();
        model_->to(device_);
        ema_ = model_->Copy(device_);
        ema_buffers_ = ParseEmaBuffers(config_.ema_buffers);
        MethodSetup setup;
        // Class weights from the training variant's own counts (losses.md).
        if (config_.class_weights == "pack") {
            const pack::ClassCounts& c = pack_->GetManifest().Variant(config_.train_variant).counts;
            std::array<std::int64_t, ClassTable::kNumTrain> counts{};
            for (std::size_t k = 0; k < counts.size(); ++k) counts[k] = c[k];
            setup.class_weights = ClassWeights(counts);
        }
        setup.sem_scal = config_.sem_scal;
        setup.geo_scal = config_.geo_scal;
        setup.ce_weight = config_.ce_weight;
        setup.steps_per_epoch = StepsPerEpoch();
        setup.seed = config_.seed;
        setup.device = device_;
        if (comm_->World() > 1)
            setup.all_reduce_sum = [this](torch::Tensor& t) { comm_->AllReduceSum(t); };
        method_ = MakeMethod(config_.method, setup, *model_);
        weight_decay_ = method_->ForcesZeroWeightDecay() ? 0.0 : config_.weight_decay;
        opt_ = std::make_unique<torch::optim::AdamW>(
            model_->parameters(),
            torch::optim::AdamWOptions(config_.lr).weight_decay(weight_decay_));
        result_.parameters = CountParameters(*model_);
    }

    fs::path LastCheckpoint() const { return paths_.out / "checkpoints" / "last.pt"; }

    // Optimizer steps in one epoch of this process: its shard of the frames (padded to a
    // multiple of the world, as EpochDataset::Shard), in batches, `accumulate` batches a step.
    std::int64_t StepsPerEpoch() const {
        const auto ceil_div = [](std::size_t a, std::size_t b) { return (a + b - 1) / b; };
        const std::size_t batches = ceil_div(data_->EpochSize(comm_->Rank(), comm_->World()),
                                             static_cast<std::size_t>(config_.batch_size));
        return static_cast<std::int64_t>(
            ceil_div(batches, static_cast<std::size_t>(config_.accumulate)));
    }

    // The first epoch to train, on every rank: rank 0 checks and prepares the run directory (and
    // reads the checkpoint with --resume); once every rank knows that it succeeded, the others
    // read the same checkpoint. Then all must hold the same configuration, data and state.
    int Start() {
        int start = 1;
        std::exception_ptr failure;
        try {
            if (lead_)
                start = LeadStart();
            else if (options_.resume)
                start = LoadCheckpoint(LastCheckpoint()) + 1;
        } catch (...) {
            failure = std::current_exception();
        }
        AgreeNoFailure(*comm_, failure != nullptr, "to start the run");
        if (failure) std::rethrow_exception(failure);
        CheckSameOnAllRanks(*comm_,
                            Str(config_yaml_, "\npack ", pack_->GetManifest().pack_id, "\nstart ",
                                start, "\n", ToolString("occnl-train")),
                            "the configuration, pack, first epoch or occnl-train build");
        CheckSameState("at the start");
        return start;
    }

    // Every rank must hold the same student, EMA teacher, optimizer and method state (they see
    // the same averaged gradients); a difference is a bug or a mixed installation, and is fatal.
    void CheckSameState(const std::string& when) {
        if (comm_->World() == 1) return;
        CheckSameOnAllRanks(*comm_, StateDigest(),
                            "the model, EMA teacher, optimizer or method state " + when);
    }

    // SHA-256 over every tensor of the training state, and the method's own saved state.
    std::string StateDigest() const {
        Sha256 h;
        const auto add = [&](const torch::Tensor& t) {
            if (!t.defined()) return;
            const torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
            h.Update(c.data_ptr(), static_cast<std::size_t>(c.numel() * c.element_size()));
        };
        for (const SscBackbone* m : {model_.get(), ema_.get()}) {
            for (const torch::Tensor& p : m->parameters()) add(p);
            for (const torch::Tensor& b : m->buffers()) add(b);
        }
        for (const auto& group : opt_->param_groups()) {
            for (const torch::Tensor& p : group.params()) {
                const auto it = opt_->state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
                if (it == opt_->state().end()) continue;
                const auto& st = static_cast<const torch::optim::AdamWParamState&>(*it->second);
                add(st.exp_avg());
                add(st.exp_avg_sq());
                const std::int64_t step = st.step();
                h.Update(&step, sizeof step);
            }
        }
        torch::serialize::OutputArchive method;
        method_->Save(method);
        std::ostringstream bytes;
        method.save_to(bytes);
        const std::string m = bytes.str();
        h.Update(m.data(), m.size());
        return h.HexDigest();
    }

    // Rank 0's part of Start: the run directory's checks, and the checkpoint with --resume.
    int LeadStart() {
        std::error_code ec;
        io::CheckOutsideInputs(paths_.out, {paths_.pack, paths_.input});
        // A run directory holds config.yaml and checkpoints/ (and the temporaries of a killed
        // run, which go now); anything else is not ours to write into.
        io::RemoveStaleTemps(paths_.out);
        io::RemoveStaleTemps(paths_.out / "checkpoints");
        if (fs::is_directory(paths_.out, ec) && !io::IsEmptyDirectory(paths_.out) &&
            !fs::exists(paths_.out / "config.yaml", ec) &&
            !fs::exists(paths_.out / "checkpoints", ec))
            Fail(paths_.out.string(),
                 ": not empty and not an occnl-train run directory (no config.yaml); choose a new "
                 "or empty directory");
        const bool exists = fs::exists(LastCheckpoint(), ec);
        int start = 1;
        if (options_.resume) {
            if (!exists) Fail(LastCheckpoint().string(), ": no checkpoint to resume from");
            start = LoadCheckpoint(LastCheckpoint()) + 1;
        } else if (exists) {
            Fail(paths_.out.string(), ": holds a run already (use --resume, or a fresh directory)");
        }
        if (options_.validate_only) return start;  // writes nothing
        fs::create_directories(paths_.out / "checkpoints");
        io::WriteAtomic(paths_.out / "config.yaml", config_yaml_);
        return start;
    }

    void SetLearningRate(double lr) {
        for (auto& group : opt_->param_groups())
            static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
    }

    EpochRecord TrainEpoch(int epoch) {
        const Stopwatch clock;
        EpochRecord rec;
        rec.epoch = epoch;
        rec.lr = config_.LearningRate(epoch);
        SetLearningRate(rec.lr);
        const std::size_t epoch_size = data_->EpochSize(comm_->Rank(), comm_->World());
        const auto batch_size = static_cast<std::size_t>(config_.batch_size);
        const std::size_t batches = (epoch_size + batch_size - 1) / batch_size;
        const auto accumulate = static_cast<std::size_t>(config_.accumulate);
        model_->train();
        method_->OnEpochStart(epoch, *model_);
        terms_.Reset();
        double sum = 0.0, group_sum = 0.0;
        std::size_t steps = 0, samples = 0, batch_index = 0;
        sync_seconds_ = 0.0;
        const auto world = static_cast<std::size_t>(comm_->World());
        data_->Epoch(epoch, comm_->Rank(), comm_->World(), device_, [&](TrainBatch& batch) {
            // Batches are grouped `accumulate` at a time (the last group of the epoch may be
            // shorter); each group is one optimizer step.
            const std::size_t first = batch_index / accumulate * accumulate;
            const std::size_t group = std::min(accumulate, batches - first);
            const bool last = batch_index + 1 == first + group;
            const double l = Step(epoch, batch, batch_index == first, last, group, group_sum);
            ++batch_index;
            samples += batch.frames.size();
            if (last) {
                if (steps == 0) rec.first_loss = l;
                sum += l;
                ++steps;
            }
            if (lead_)
                Progress(options_.quiet, epoch, config_.epochs, samples * world, epoch_size * world,
                         sum / static_cast<double>(std::max<std::size_t>(1, steps)),
                         static_cast<double>(samples * world) / clock.Seconds());
        });
        if (lead_ && !options_.quiet && ::isatty(2) != 0) std::fprintf(stderr, "\n");
        rec.loss = sum / static_cast<double>(std::max<std::size_t>(1, steps));
        rec.terms = AverageTerms(terms_.Means());
        rec.seconds = clock.Seconds();
        rec.samples_per_second = static_cast<double>(samples * world) / rec.seconds;
        rec.processes = comm_->World();
        rec.steps = static_cast<std::int64_t>(steps);
        rec.sync_seconds = sync_seconds_;
        return rec;
    }

    // The epoch means of the logged terms over every rank (each rank's mean is over the same
    // number of steps).
    std::map<std::string, double> AverageTerms(std::map<std::string, double> terms) {
        if (comm_->World() == 1 || terms.empty()) return terms;
        std::string keys;
        for (const auto& [k, v] : terms) keys += k + "\n";
        CheckSameOnAllRanks(*comm_, keys, "the method's logged terms");
        torch::Tensor values =
            torch::empty({static_cast<std::int64_t>(terms.size())}, torch::kDouble);
        std::int64_t i = 0;
        for (const auto& [k, v] : terms) values[i++] = v;
        comm_->AllReduceSum(values);
        i = 0;
        for (auto& [k, v] : terms) v = values[i++].item<double>() / comm_->World();
        return terms;
    }

    // Sums the gradients, the floating-point buffers (BatchNorm's running statistics) and the
    // loss over the ranks in one all-reduce, and divides by the world size: every rank then
    // holds the same averaged gradient, buffers and loss. Returns the averaged loss.
    double Synchronise(double loss) {
        if (comm_->World() == 1) return loss;
        const Stopwatch clock;
        torch::NoGradGuard no_grad;
        std::vector<torch::Tensor> parts;
        const std::vector<torch::Tensor> params = model_->parameters();
        for (const torch::Tensor& p : params)
            parts.push_back(p.grad().defined() ? p.grad().reshape({-1})
                                               : torch::zeros({p.numel()}, p.options()));
        std::vector<torch::Tensor> buffers;
        for (const torch::Tensor& b : model_->buffers())
            if (b.is_floating_point()) {
                buffers.push_back(b);
                parts.push_back(b.reshape({-1}).to(params.front().dtype()));
            }
        // Parameters the forward moved in place (ProtoOcc's bank) are averaged like buffers.
        for (const torch::Tensor& p : model_->ChangedByForward()) {
            buffers.push_back(p);
            parts.push_back(p.detach().reshape({-1}).to(params.front().dtype()));
        }
        parts.push_back(torch::full({1}, loss, params.front().options()));
        torch::Tensor flat = torch::cat(parts);
        comm_->AllReduceSum(flat);
        flat.div_(comm_->World());
        std::int64_t at = 0;
        for (const torch::Tensor& p : params) {
            const torch::Tensor g = flat.narrow(0, at, p.numel()).view_as(p);
            if (p.grad().defined())
                p.mutable_grad().copy_(g);
            else
                p.mutable_grad() = g.clone();
            at += p.numel();
        }
        for (torch::Tensor& b : buffers) {
            b.copy_(flat.narrow(0, at, b.numel()).view_as(b));
            at += b.numel();
        }
        const double mean = flat[at].item<double>();
        sync_seconds_ += clock.Seconds();
        return mean;
    }

    // One batch: its loss and gradient, added to the group's (`first` starts a group of `group`
    // batches, `last` ends it with the optimizer step). Returns the group's loss, averaged over
    // its batches and the ranks, at its last batch. A non-finite loss stops the run, on every
    // rank, before it reaches the weights or the EMA teacher.
    // The targets of a batch at the grids of the model's heads.
    StepTargets TargetsOf(const TrainBatch& batch) const {
        StepTargets t;
        const int scale = model_->HeadScale();
        if (scale > 1) {
            // ProtoOcc's voxel head: its own x2 rule (shared/spec/protoocc.md).
            t.output = batch.target;
            t.target =
                DownsampleTargets(batch.target, grid_, scale, LabelDownscale::kProtoOcc, device_);
        } else {
            t.target = batch.target;
        }
        if (config_.multi_scale)
            for (const int s : {2, 4, 8})
                t.aux.push_back(DownsampleTargets(batch.target, grid_, s, rule_, device_));
        t.depth = batch.depth;
        return t;
    }

    double Step(int epoch, const TrainBatch& batch, bool first, bool last, std::size_t group,
                double& group_sum) {
        const StepTargets targets = TargetsOf(batch);
        SscOutput out;
        StepContext ctx(epoch, step_, batch.input, targets.target, targets.aux, batch.frames, out,
                        *ema_);
        ctx.model = model_.get();
        ctx.targets = &targets;
        ctx.log = &terms_;
        torch::Tensor loss;
        {
            const AutocastScope autocast(amp_, device_);  // the forward and the losses
            out = model_->Forward(batch.input);
            loss = method_->Loss(ctx, terms_).to(torch::kFloat);
        }
        const torch::Tensor reg = method_->Regulariser(*model_);
        if (reg.defined()) {
            terms_.Add("regulariser", reg);
            loss = loss + reg;
        }
        const double l = loss.item<double>();  // the batch's one host synchronisation
        if (first) {
            opt_->zero_grad();
            group_sum = 0.0;
        }
        if (std::isfinite(l)) (loss * (scaler_.Scale() / static_cast<double>(group))).backward();
        group_sum += l;
        if (!last) return l;
        const double mean = Synchronise(group_sum / static_cast<double>(group));
        if (!std::isfinite(mean))
            Fail("epoch ", epoch, " step ", step_ + 1, ": the loss is ", mean,
                 comm_->World() > 1 ? " (averaged over the ranks; " : " (",
                 "nothing of this step was applied)");
        // fp16: a step whose scaled gradients overflowed is skipped (the scale halves).
        const bool apply = scaler_.Unscale(model_->parameters());
        if (apply && config_.grad_clip > 0)
            torch::nn::utils::clip_grad_norm_(model_->parameters(), config_.grad_clip);
        if (apply) {
            opt_->step();
            UpdateEma(*ema_, *model_, config_.EmaMomentum(step_ + 1, StepsPerEpoch()),
                      ema_buffers_);
        } else {
            ++skipped_steps_;
        }
        method_->AfterStep(ctx);
        ++step_;
        return mean;
    }

    void ValidateInto(EpochRecord& rec) {
        const eval::SscScores s = Validate(*model_, *data_, device_, *comm_);
        const eval::SscScores e = Validate(*ema_, *data_, device_, *comm_);
        rec.validated = true;
        rec.iou = s.iou_completion;
        rec.miou = s.iou_mean;
        rec.ema_iou = e.iou_completion;
        rec.ema_miou = e.iou_mean;
    }

    void SaveCheckpoint(const fs::path& path, int epoch) {
        torch::serialize::OutputArchive archive;
        torch::serialize::OutputArchive m, e, o, method;
        model_->save(m);
        ema_->save(e);
        opt_->save(o);
        method_->Save(method);
        archive.write("model", m);
        archive.write("ema", e);
        archive.write("optimizer", o);
        archive.write("method", method);
        archive.write("epoch", torch::tensor(static_cast<std::int64_t>(epoch)));
        archive.write("step", torch::tensor(step_));
        archive.write("config", c10::IValue(config_yaml_));
        archive.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
        if (scaler_.Enabled()) {
            archive.write("loss_scale", torch::tensor(scaler_.State()));
            archive.write("loss_scale_good", torch::tensor(scaler_.Good()));
        }
        // The epoch's log and the run's provenance travel in the checkpoint: the checkpoint is the
        // epoch's one record, and log.json is rewritten from it on resume.
        archive.write("log", c10::IValue(EpochsJson().dump()));
        archive.write("pack_id", c10::IValue(pack_->GetManifest().pack_id));
        archive.write("input", c10::IValue(InputIdentity()));
        std::ostringstream bytes;
        archive.save_to(bytes);
        io::WriteAtomic(path, SealCheckpoint(bytes.str()));
    }

    // Restores everything of the checkpoint; returns its epoch.
    int LoadCheckpoint(const fs::path& path) {
        std::istringstream payload(OpenCheckpoint(path));
        torch::serialize::InputArchive archive;
        try {
            archive.load_from(payload, device_);
        } catch (const c10::Error& e) {
            Fail(path.string(), ": not a readable checkpoint (", e.what_without_backtrace(), ")");
        }
        c10::IValue config, log, pack_id, input;
        archive.read("config", config);
        archive.read("log", log);
        archive.read("pack_id", pack_id);
        archive.read("input", input);
        torch::Tensor epoch, step, rng;
        archive.read("epoch", epoch);
        archive.read("step", step);
        const int done = static_cast<int>(epoch.item<std::int64_t>());
        CheckResumable(path, config.toStringRef(), done);
        CheckSameData(path, pack_id.toStringRef(), input.toStringRef());
        for (const json& e : json::parse(log.toStringRef())) {
            if (e.at("epoch").get<int>() <= done) result_.epochs.push_back(RecordFromJson(e));
        }
        torch::serialize::InputArchive m, e, o, method;
        archive.read("model", m);
        archive.read("ema", e);
        archive.read("optimizer", o);
        archive.read("method", method);
        model_->load(m);
        ema_->load(e);
        opt_->load(o);
        method_->Load(method, *model_, device_);
        step_ = step.item<std::int64_t>();
        archive.read("torch_rng", rng);
        if (scaler_.Enabled()) {
            torch::Tensor scale, good;
            archive.read("loss_scale", scale);
            archive.read("loss_scale_good", good);
            scaler_.State() = scale.item<double>();
            scaler_.Good() = good.item<std::int64_t>();
        }
        at::Generator gen = at::detail::getDefaultCPUGenerator();
        gen.set_state(rng);
        return done;
    }

    // The same configuration, or the same one with more epochs (the schedule is absolute in
    // epochs, so a longer run is the recorded one continued).
    void CheckResumable(const fs::path& path, const std::string& recorded, int done) const {
        if (recorded == config_yaml_) return;
        const std::vector<std::string> diff = ConfigDifferences(recorded, config_yaml_);
        if (diff == std::vector<std::string>{"train.epochs"} && config_.epochs >= done) return;
        std::string keys;
        for (const std::string& k : diff) keys += (keys.empty() ? "" : ", ") + k;
        Fail(path.string(), ": the run was started with another configuration (differs in ",
             keys.empty() ? std::string("its text") : keys, "; see ",
             path.parent_path().parent_path().string(), "/config.yaml); use a fresh run directory");
    }

    // The run's data must be the data it was started on: the pack (by id) and the input root.
    void CheckSameData(const fs::path& path, const std::string& pack_id,
                       const std::string& input) const {
        std::string diff;
        if (pack_id != pack_->GetManifest().pack_id)
            diff += Str("--pack (the run's pack is ", pack_id, ", this one is ",
                        pack_->GetManifest().pack_id, ")");
        if (input != InputIdentity())
            diff += Str(diff.empty() ? "" : "; ", "--input (the run's is ", input, ", this one ",
                        InputIdentity(), ")");
        if (!diff.empty())
            Fail(path.string(), ": the run was started on other data: ", diff,
                 "; resume with the same --pack and --input, or use a fresh run directory");
    }

    // The input root as the run records it: its resolved path.
    std::string InputIdentity() const { return io::ResolvedPath(paths_.input).string(); }

    json EpochsJson() const {
        json epochs = json::array();
        for (const EpochRecord& r : result_.epochs) epochs.push_back(RecordJson(r));
        return epochs;
    }

    void WriteLog() const {
        const json epochs = EpochsJson();
        const json log = {
            {"tool", ToolString("occnl-train")},
            {"torch", TORCH_VERSION},
            {"device", options_.device},
            {"conv3d", GetConv3dKernel() == Conv3dKernel::kOneDnn ? "onednn" : "native"},
            {"model", model_->Name()},
            {"method", method_->Name()},
            {"weight_decay", weight_decay_},
            {"parameters", result_.parameters},
            {"pack", pack_->GetManifest().pack_id},
            {"train_variant", config_.train_variant},
            {"grid",
             {{"dims", grid_.dims},
              {"voxel_size", grid_.voxel_size},
              {"downsample", config_.downsample},
              {"label_downscale", config_.label_downscale}}},
            {"processes", comm_->World()},
            {"accumulate", config_.accumulate},
            {"amp",
             {{"mode", config_.amp},
              {"loss_scale", scaler_.Scale()},
              {"skipped_steps", skipped_steps_}}},
            // The teacher's per-step d once any ramp is over (ema_horizon_epochs resolved).
            {"steps_per_epoch", StepsPerEpoch()},
            {"ema_momentum",
             config_.EmaMomentum(std::numeric_limits<std::int32_t>::max(), StepsPerEpoch())},
            {"image_weights",
             config_.protoocc.image_weights.empty()
                 ? json(nullptr)
                 : json{{"file", config_.protoocc.image_weights}, {"sha256", image_weights_sha_}}},
            {"init_from",
             config_.protoocc.init_from.empty()
                 ? json(nullptr)
                 : json{{"file", config_.protoocc.init_from}, {"sha256", init_from_sha_}}},
            {"train_frames", data_->TrainSize()},
            {"valid_frames", data_->ValidSize()},
            {"epochs", epochs}};
        io::WriteAtomic(paths_.out / "log.json", log.dump(2) + "\n");
    }

    // Predictions of the trained model (or of its EMA teacher) at the pack's grid, in raw ids
    // (the submission format).
    fs::path Predict() {
        if (data_->ValidSize() == 0) Fail("--predict: the configuration has no valid_sequences");
        torch::NoGradGuard no_grad;
        SscBackbone& predictor = options_.predict_ema ? *ema_ : *model_;
        predictor.eval();
        const ClassTable& classes = io::DefaultClassTable();
        const fs::path root = paths_.out / "predictions";
        for (std::size_t i = 0; i < data_->ValidSize(); ++i) {
            const torch::Tensor pred = PredictFrame(predictor, *data_, i, device_);
            std::vector<std::uint8_t> train_ids(pred.data_ptr<std::uint8_t>(),
                                                pred.data_ptr<std::uint8_t>() + pred.numel());
            if (config_.downsample > 1)
                train_ids = Upsample(train_ids, pack_->Grid(), config_.downsample);
            std::vector<std::uint16_t> raw(train_ids.size());
            for (std::size_t v = 0; v < raw.size(); ++v) raw[v] = classes.RawOfTrain(train_ids[v]);
            const FrameRef f = data_->ValidFrame(i);
            const fs::path dir = root / "sequences" / f.sequence / "predictions";
            fs::create_directories(dir);
            io::WriteVoxelLabels(dir / (io::FrameName(f.frame) + ".label"), raw, pack_->Grid());
        }
        return root;
    }

    TrainConfig config_;
    RunPaths paths_;
    RunOptions options_;
    DistEnv env_;
    torch::Device device_;
    std::unique_ptr<Collective> comm_;
    bool lead_ = true;
    double sync_seconds_ = 0.0;
    LabelDownscale rule_;
    std::shared_ptr<const pack::Pack> pack_;
    std::unique_ptr<RunData> data_;
    AmpMode amp_ = AmpMode::kOff;
    LossScaler scaler_{false};
    std::int64_t skipped_steps_ = 0;
    std::string image_weights_sha_, init_from_sha_;
    GridSpec grid_;
    std::shared_ptr<SscBackbone> model_, ema_;
    EmaBuffers ema_buffers_ = EmaBuffers::kCopy;
    std::unique_ptr<Method> method_;
    std::unique_ptr<torch::optim::AdamW> opt_;
    double weight_decay_ = 0.0;
    std::string config_yaml_;
    RunResult result_;
    TermLog terms_;
    std::int64_t step_ = 0;
};

}  // namespace

RunResult RunTraining(const TrainConfig& config, const RunPaths& paths, const RunOptions& options) {
    try {
        Trainer trainer(config, paths, options);
        return trainer.Run();
    } catch (const c10::Error& e) {
        // LibTorch's messages carry a C++ backtrace: the user gets the first line of the reason.
        std::string what = e.what_without_backtrace();
        what = what.substr(0, what.find('\n'));
        Fail("LibTorch: ", what, " (run ", paths.out.string(), ")");
    }
}

}  // namespace occ::train
