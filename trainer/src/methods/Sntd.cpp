// SNTD (Lan et al., TPAMI 2025) as the paper adapts it: CE + beta * tau^2 KL over the not-true
// classes, the teacher being the model as it was at the end of the previous epoch. The original's
// per-class teacher choice and dynamic weights have no public code; one snapshot is the baseline
// (shared/spec/losses.md). Epoch 1 has no previous epoch: L_NTD starts at epoch 2.
#include "methods/Factories.hpp"

namespace occ::train {

namespace {

class Sntd : public LossMethod {
  public:
    Sntd(SntdOptions o, const MethodSetup& setup)
        : LossMethod(
              "sntd",
              MakeBaseLoss(std::make_shared<WeightedCrossEntropy>(setup.class_weights), setup)),
          o_(o),
          weights_(setup.class_weights),
          device_(setup.device) {}

    void OnEpochStart(int epoch, const SscBackbone& model) override {
        if (epoch > 1) snapshot_ = model.Copy(device_);
    }

    torch::Tensor Loss(const StepContext& step, TermLog& log) override {
        const torch::Tensor base = Base(step);
        log.Add("base", base);
        if (!snapshot_) return base;
        // Every head is distilled against the snapshot's same head, class-weighted like the CE.
        const SscOutput t = TeacherForward(*snapshot_, step.input);
        torch::Tensor ntd = Ntd(step.student->logits, t.logits, *step.target);
        for (std::size_t s = 0; s < t.aux_logits.size(); ++s)
            ntd = ntd + Ntd(step.student->aux_logits[s], t.aux_logits[s], (*step.aux_targets)[s]);
        ntd = ntd / static_cast<double>(1 + t.aux_logits.size());
        log.Add("ntd", ntd);
        return base + o_.beta * ntd;
    }

    void Save(torch::serialize::OutputArchive& archive) const override {
        archive.write("has_snapshot", torch::tensor(snapshot_ ? 1 : 0));
        if (!snapshot_) return;
        torch::serialize::OutputArchive s;
        snapshot_->save(s);
        archive.write("snapshot", s);
    }
    void Load(torch::serialize::InputArchive& archive, const SscBackbone& model,
              const torch::Device& device) override {
        torch::Tensor has;
        archive.read("has_snapshot", has);
        snapshot_.reset();
        if (has.item<int>() == 0) return;
        snapshot_ = model.Copy(device);
        torch::serialize::InputArchive s;
        archive.read("snapshot", s);
        snapshot_->load(s);
        snapshot_->to(device);
    }

  private:
    torch::Tensor Ntd(const torch::Tensor& z, const torch::Tensor& zt,
                      const torch::Tensor& y) const {
        return WeightedMean(VoxelNtd(z, zt, SafeTarget(y), o_.tau), y, weights_);
    }

    SntdOptions o_;
    torch::Tensor weights_;
    torch::Device device_;
    std::shared_ptr<SscBackbone> snapshot_;
};

}  // namespace

std::unique_ptr<Method> MakeSntd(MethodParams params, const MethodSetup& setup) {
    return std::make_unique<Sntd>(ParseSntd(params), setup);
}

}  // namespace occ::train
