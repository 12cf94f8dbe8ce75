#include "methods/Method.hpp"

#include "methods/Factories.hpp"
#include "occ/core/Error.hpp"

namespace occ::train {

void TermLog::Add(const std::string& name, const torch::Tensor& value) {
    auto& [sum, n] = sums_[name];
    const torch::Tensor v = value.detach().to(torch::kDouble);
    sum = sum.defined() ? sum + v : v;
    ++n;
}

std::map<std::string, double> TermLog::Means() const {
    std::map<std::string, double> out;
    for (const auto& [name, s] : sums_)
        out[name] = s.first.item<double>() / static_cast<double>(s.second);
    return out;
}

void TermLog::Reset() { sums_.clear(); }

torch::Tensor LossMethod::Base(const StepContext& step) const {
    if (step.model != nullptr && step.targets != nullptr)
        return step.model->BaseLossOf(*step.student, *step.targets, loss_, step.log);
    return loss_(step.student->logits, *step.target, step.student->aux_logits, *step.aux_targets);
}

torch::Tensor LossMethod::Loss(const StepContext& step, TermLog& log) {
    const torch::Tensor loss = Base(step);
    log.Add("base", loss);
    return loss;
}

BaseLoss MakeBaseLoss(std::shared_ptr<SemanticLoss> semantic, const MethodSetup& setup) {
    return BaseLoss{std::move(semantic), setup.sem_scal, setup.geo_scal, setup.ce_weight};
}

SscOutput TeacherForward(SscBackbone& teacher, const ModelInput& input) {
    torch::NoGradGuard no_grad;
    const bool was_training = teacher.is_training();
    teacher.eval();
    SscOutput out = teacher.Forward(input);
    teacher.train(was_training);
    return out;
}

torch::Tensor L1OfParameters(const SscBackbone& model) {
    torch::Tensor sum;
    for (const torch::Tensor& p : model.parameters()) {
        const torch::Tensor a = p.abs().sum();
        sum = sum.defined() ? sum + a : a;
    }
    return sum;
}

namespace {

std::map<std::string, MethodFactory>& Registered() {
    static std::map<std::string, MethodFactory> m;
    return m;
}

}  // namespace

void RegisterMethod(const std::string& name, MethodResolver resolve, MethodFactory make) {
    RegisterMethodKeys(name, std::move(resolve));
    Registered()[name] = std::move(make);
}

std::unique_ptr<Method> MakeMethod(const MethodConfig& config, const MethodSetup& setup,
                                   const SscBackbone& model) {
    const std::string& n = config.name;
    if (n == "base")
        return std::make_unique<LossMethod>(
            "base",
            MakeBaseLoss(std::make_shared<WeightedCrossEntropy>(setup.class_weights), setup));
    if (n == "agce") return MakeAgce(config.params, setup);
    if (n == "anl") return MakeAnl(config.params, setup);
    if (n == "jal") return MakeJal(config.params, setup);
    if (n == "vbl") return MakeVbl(config.params, setup);
    if (n == "sntd") return MakeSntd(config.params, setup);
    if (n == "dpr-occ") return MakeDprOcc(config.params, setup, model);
    const auto r = Registered().find(n);
    if (r != Registered().end()) return r->second(config.params, setup, model);
    Fail("method '", n, "' is not a known method");
}

}  // namespace occ::train
