// DPR-Occ (paper IV, Alg. 1): L_total = L_base + [e > E_w] w (L_PLL + L_NL + L_SNTD), w the
// robust_weight (the paper: 1), with the candidate sets from the EMA teacher's top-K classes and
// the top-K prototype similarities.
// The robust terms act on the full-scale head (the one whose features define the prototypes);
// L_base keeps every head.
#include "methods/Factories.hpp"
#include "methods/dpr_occ/CandidateSets.hpp"
#include "methods/dpr_occ/KSchedule.hpp"
#include "methods/dpr_occ/Prototypes.hpp"
#include "occ/core/ClassTable.hpp"

namespace occ::train {

namespace {

class DprOcc : public LossMethod {
  public:
    DprOcc(DprOccOptions o, const MethodSetup& setup, std::int64_t feature_dims)
        : LossMethod(
              "dpr-occ",
              MakeBaseLoss(std::make_shared<WeightedCrossEntropy>(setup.class_weights), setup)),
          o_(std::move(o)),
          seed_(setup.seed),
          all_reduce_sum_(setup.all_reduce_sum),
          nl_form_(dpr::ParseNlForm(o_.nl_form)),
          bank_(ClassTable::kNumTrain, feature_dims, BankMomentum(o_, setup.steps_per_epoch),
                setup.device) {}

    torch::Tensor Loss(const StepContext& step, TermLog& log) override {
        const torch::Tensor base = Base(step);
        log.Add("base", base);
        const bool robust = step.epoch > o_.warmup_epochs;
        const bool protos = o_.evidence != "pred";
        if (!robust && !(protos && o_.proto_warmup)) return base;
        const SscOutput teacher = TeacherForward(*step.teacher, step.input);
        torch::Tensor probs, similarity, proto_valid, argmax;
        {
            torch::NoGradGuard no_grad;
            probs = torch::softmax(teacher.logits, 1);
            if (protos) {
                dpr::ScenePrototypes scene = dpr::ComputeScenePrototypes(
                    teacher.features, probs, o_.proto_assign, o_.proto_margin);
                // Several processes: the bank's update is the mean over all of their batches.
                if (all_reduce_sum_) dpr::ReduceBatchPrototypes(scene, all_reduce_sum_);
                // The bank before this batch: "accumulated across training samples" (the others).
                if (robust) {
                    const auto [fused, valid] = bank_.Fuse(scene, o_.proto_mix);
                    similarity = dpr::CosineSimilarity(teacher.features, fused, valid);
                    proto_valid = valid;
                }
                bank_.Update(scene);
                log.Add("bank_classes", bank_.Initialised().sum().to(torch::kFloat));
                argmax = scene.argmax;
            }
        }
        if (!robust) return base;
        return base + o_.robust_weight *
                          Robust(step, teacher, probs, similarity, proto_valid, argmax, log);
    }

    void Save(torch::serialize::OutputArchive& archive) const override { bank_.Save(archive); }
    void Load(torch::serialize::InputArchive& archive, const SscBackbone& /*model*/,
              const torch::Device& device) override {
        bank_.Load(archive, device);
    }

  private:
    // The bank's weight per step: proto_momentum, or one step's share of a horizon in epochs.
    static double BankMomentum(const DprOccOptions& o, std::int64_t steps_per_epoch) {
        if (o.proto_horizon_epochs <= 0) return o.proto_momentum;
        const double steps = o.proto_horizon_epochs *
                             static_cast<double>(std::max<std::int64_t>(1, steps_per_epoch));
        return std::min(1.0, 1.0 / steps);
    }

    // `proto_valid` [B, K]: the classes with a fused prototype in each scene (undefined without
    // the prototype source).
    torch::Tensor Robust(const StepContext& step, const SscOutput& teacher,
                         const torch::Tensor& probs, const torch::Tensor& similarity,
                         const torch::Tensor& proto_valid, const torch::Tensor& argmax,
                         TermLog& log) const {
        const torch::Tensor& z = step.student->logits;
        const torch::Tensor& y = *step.target;
        const int k = dpr::CandidateK(o_, step.epoch, seed_);
        const torch::Tensor pl =
            dpr::CandidateMask(o_.evidence == "proto" ? torch::Tensor() : probs, similarity, k,
                               o_.proto_topk == "valid" ? proto_valid : torch::Tensor());
        if (proto_valid.defined())
            log.Add("proto_classes", proto_valid.sum(1).to(torch::kFloat).mean());
        torch::Tensor robust = torch::zeros({}, z.options());
        if (o_.Has("pll")) {
            const torch::Tensor l = dpr::PartialLabelLoss(z, pl, y);
            log.Add("pll", l);
            robust = robust + l;
        }
        if (o_.Has("nl")) {
            const torch::Tensor l = dpr::NegativeLabelLoss(z, pl, y, nl_form_);
            log.Add("nl", l);
            robust = robust + l;
        }
        if (o_.Has("sntd")) {
            // The paper writes a sum over voxels; the mean keeps the term's scale independent of
            // the grid and batch (docs/training.md).
            const torch::Tensor l =
                WeightedMean(VoxelNtd(z, teacher.logits, SafeTarget(y), o_.tau), y, {});
            log.Add("sntd", l);
            robust = robust + l;
        }
        LogSets(pl, probs, argmax, y, k, log);
        return robust;
    }

    // Candidate-set size, teacher agreement with the noisy label, and how often the noisy label
    // is a candidate, over the evaluated voxels.
    // `argmax`: the teacher's classes when the prototypes computed them already, else undefined.
    static void LogSets(const torch::Tensor& pl, const torch::Tensor& teacher_probs,
                        torch::Tensor argmax, const torch::Tensor& y, int k, TermLog& log) {
        torch::NoGradGuard no_grad;
        const torch::Tensor safe = SafeTarget(y);
        const torch::Tensor none;
        log.Add("k", torch::tensor(static_cast<double>(k)));
        const torch::Tensor pl_size = WeightedMean(pl.sum(1).to(torch::kFloat), y, none);
        log.Add("pl_size", pl_size);
        log.Add("nl_size", static_cast<double>(pl.size(1)) - pl_size);
        // The argmax through TopTwoMargin: torch's argmax over the strided class axis is 5x slower.
        if (!argmax.defined()) argmax = dpr::TopTwoMargin(teacher_probs.flatten(2)).second;
        argmax = argmax.view(safe.sizes());
        log.Add("teacher_agreement", WeightedMean((argmax == safe).to(torch::kFloat), y, none));
        log.Add(
            "label_in_pl",
            WeightedMean(pl.gather(1, safe.unsqueeze(1)).squeeze(1).to(torch::kFloat), y, none));
    }

    DprOccOptions o_;
    std::uint64_t seed_;
    std::function<void(torch::Tensor&)> all_reduce_sum_;
    dpr::NlForm nl_form_;
    dpr::PrototypeBank bank_;
};

}  // namespace

std::unique_ptr<Method> MakeDprOcc(MethodParams params, const MethodSetup& setup,
                                   const SscBackbone& model) {
    return std::make_unique<DprOcc>(ParseDprOcc(params), setup, model.FeatureDims());
}

}  // namespace occ::train
