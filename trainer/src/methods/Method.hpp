#pragma once

// A training method turns a batch into the loss (docs/training.md "Methods"). The trainer owns the
// model, the EMA teacher, the optimizer and the loop; a method sees the student's outputs, the
// noisy targets, the frames, the epoch and the step, may run the EMA teacher, and keeps its own
// state (prototypes, snapshots) in the run's checkpoints. A new method is one class here plus a
// line in the registry (methods/Registry.cpp) and its keys in MethodConfig.
#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "Losses.hpp"
#include "Model.hpp"
#include "methods/MethodConfig.hpp"

namespace occ::train {

/// What a method sees of one training step (references to the trainer's tensors, valid during the
/// step).
struct StepContext {
    StepContext(int epoch_, std::int64_t step_, ModelInput input_, const torch::Tensor& target_,
                const std::vector<torch::Tensor>& aux_targets_,
                const std::vector<std::int64_t>& frames_, const SscOutput& student_,
                SscBackbone& teacher_)
        : epoch(epoch_),
          step(step_),
          input(std::move(input_)),
          target(&target_),
          aux_targets(&aux_targets_),
          frames(&frames_),
          student(&student_),
          teacher(&teacher_) {}
    int epoch;                    ///< 1-based
    std::int64_t step;            ///< global optimizer step, 0-based
    ModelInput input;             ///< the batch as the backbones read it (the teacher's input)
    const torch::Tensor* target;  ///< [B, X, Y, Z] noisy train ids at the logits' grid, 255 ignored
    const std::vector<torch::Tensor>* aux_targets;  ///< multi-scale heads' targets
    const std::vector<std::int64_t>* frames;        ///< training-set indices of the samples
    const SscOutput* student;                       ///< the student's forward (with graph)
    SscBackbone* teacher;                           ///< the EMA teacher (forward only)
    /// Set by the trainer: the student backbone, every target of the step and the log, so that
    /// L_base includes the backbone's own terms (SscBackbone::BaseLossOf). Without them (tests
    /// of LiDAR methods) L_base is the loss on the logits and the multi-scale heads.
    const SscBackbone* model = nullptr;
    const StepTargets* targets = nullptr;
    TermLog* log = nullptr;
};

/// Per-epoch means of the terms a method logs. Terms are added as detached tensors and summed on
/// the device; the host sees them once per epoch.
class TermLog {
  public:
    void Add(const std::string& name, const torch::Tensor& value);
    /// The means since the last Reset (one host transfer per term).
    std::map<std::string, double> Means() const;
    void Reset();

  private:
    std::map<std::string, std::pair<torch::Tensor, std::int64_t>> sums_;
};

/// What the trainer gives a method at construction.
struct MethodSetup {
    torch::Tensor class_weights;  ///< [20] or undefined (unweighted)
    bool sem_scal = false;
    bool geo_scal = false;
    double ce_weight = 1.0;            ///< loss.ce_weight: the semantic term of L_base (BaseLoss)
    std::int64_t steps_per_epoch = 1;  ///< optimizer steps an epoch (horizons given in epochs)
    std::uint64_t seed = 1;
    torch::Device device = torch::kCPU;
    /// Multi-process runs: sums a tensor over the ranks in place (every rank calls it at the same
    /// point of the same step), so that a method's state stays the same on every rank. Null in
    /// a one-process run.
    std::function<void(torch::Tensor&)> all_reduce_sum;
};

class Method {
  public:
    virtual ~Method() = default;
    virtual std::string Name() const = 0;
    /// The loss of one step (a scalar with graph). Logs its terms into `log`.
    virtual torch::Tensor Loss(const StepContext& step, TermLog& log) = 0;
    /// Called before an epoch's first step, with the student as it is then.
    virtual void OnEpochStart(int /*epoch*/, const SscBackbone& /*model*/) {}
    /// Called after each optimizer step (and after the EMA update).
    virtual void AfterStep(const StepContext& /*step*/) {}
    /// A regulariser on the student's parameters added to the loss (undefined: none).
    virtual torch::Tensor Regulariser(const SscBackbone& /*model*/) { return {}; }
    /// True when the method replaces the optimizer's weight decay (ANL / JAL's L1).
    virtual bool ForcesZeroWeightDecay() const { return false; }
    /// The method's own state, saved in and restored from the run's checkpoints.
    virtual void Save(torch::serialize::OutputArchive& /*archive*/) const {}
    /// `model`: the restored student (the shape of any module the method keeps).
    virtual void Load(torch::serialize::InputArchive& /*archive*/, const SscBackbone& /*model*/,
                      const torch::Device& /*device*/) {}
};

/// L_base with `semantic` as the CE terms (the base method and the loss-replacing baselines).
class LossMethod : public Method {
  public:
    LossMethod(std::string name, BaseLoss loss) : name_(std::move(name)), loss_(std::move(loss)) {}
    std::string Name() const override { return name_; }
    torch::Tensor Loss(const StepContext& step, TermLog& log) override;

  protected:
    /// L_base on the student's outputs.
    torch::Tensor Base(const StepContext& step) const;

  private:
    std::string name_;
    BaseLoss loss_;
};

/// L_base (class-weighted CE + the configured scal terms) for `setup`.
BaseLoss MakeBaseLoss(std::shared_ptr<SemanticLoss> semantic, const MethodSetup& setup);

/// Makes a registered method from its resolved parameters.
using MethodFactory = std::function<std::unique_ptr<Method>(
    const MethodParams& params, const MethodSetup& setup, const SscBackbone& model)>;

/// Registers a method from outside the trainer (a plugin, methods/Plugin.hpp): its keys
/// (`resolve`, with their defaults and ranges) and its factory. Throws if the name is taken.
void RegisterMethod(const std::string& name, MethodResolver resolve, MethodFactory make);

/// The method of a resolved configuration. Throws occ::Error for an unknown name.
std::unique_ptr<Method> MakeMethod(const MethodConfig& config, const MethodSetup& setup,
                                   const SscBackbone& model);

/// The teacher's forward on the step's input, in eval mode and without a graph, so that its
/// BatchNorm statistics stay untouched (they follow the student through the EMA).
SscOutput TeacherForward(SscBackbone& teacher, const ModelInput& input);

/// sum |theta| over every parameter (ANL / JAL's L1 regulariser).
torch::Tensor L1OfParameters(const SscBackbone& model);

}  // namespace occ::train
