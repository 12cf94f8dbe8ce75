#pragma once

// The training method's configuration (the `method:` section of a trainer config), without
// LibTorch: the benchmark runner resolves and hashes configurations without linking the trainer.
// Every method's keys, defaults and ranges are declared once, in its `Parse*` function; resolving
// a configuration fills in the defaults, so the recorded config.yaml names every value used.
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace occ::train {

/// The key/value pairs of a method section. Values are YAML scalars (kept as text) or lists of
/// scalars. Typed getters check the range and record the resolved value.
class MethodParams {
  public:
    /// Sets a scalar (as YAML text) or a list.
    void Set(const std::string& key, std::string scalar);
    void SetList(const std::string& key, std::vector<std::string> items);

    /// A number in [lo, hi]; `integer` refuses fractions. Missing: `def`.
    double Number(const std::string& key, double def, double lo, double hi, bool integer = false);
    int Integer(const std::string& key, int def, int lo, int hi);
    bool Flag(const std::string& key, bool def);
    /// Any scalar text (a path, a name). Missing: `def`.
    std::string Text(const std::string& key, const std::string& def);
    /// One of `allowed`.
    std::string Choice(const std::string& key, const std::string& def,
                       const std::vector<std::string>& allowed);
    /// A non-empty list whose items are among `allowed` (no repeats).
    std::vector<std::string> Subset(const std::string& key, const std::vector<std::string>& def,
                                    const std::vector<std::string>& allowed);

    /// Throws naming the first key that no getter asked for (an unknown key for this method).
    void CheckAllUsed(const std::string& where) const;

    const std::map<std::string, std::string>& Scalars() const { return scalars_; }
    const std::map<std::string, std::vector<std::string>>& Lists() const { return lists_; }
    bool operator==(const MethodParams& o) const {
        return scalars_ == o.scalars_ && lists_ == o.lists_;
    }

    std::string where;  ///< "FILE: method" for messages

  private:
    std::map<std::string, std::string> scalars_;
    std::map<std::string, std::vector<std::string>> lists_;
    std::set<std::string> used_;
};

/// The method section: a registered name and its parameters.
struct MethodConfig {
    std::string name = "base";
    MethodParams params;
};

// Every method's options, with the defaults for voxels (docs/training.md says where each comes
// from). The robust losses replace the CE terms of L_base on every head; the scal terms stay.

/// NCE + AGCE (Zhou et al.): alpha * NCE + beta * [(a + 1)^q - (a + p_y)^q] / q.
struct AgceOptions {
    double alpha = 1.0, beta = 4.0, a = 6.0, q = 1.5;  ///< CIFAR-10 NCE+AGCE values
};
/// ANL-CE (Ye et al.): alpha * NCE + beta * NNCE + delta * sum |theta|; weight decay forced to 0.
struct AnlOptions {
    double alpha = 5.0, beta = 5.0, delta = 5e-5;  ///< CIFAR-10 values
    double min_prob = 1e-7;                        ///< NNCE's clamp of p
};
/// JAL-CE (Wang et al.): alpha * NCE + beta * (1/K) sum_k (p_k - a [k = y])^2 + delta * sum
/// |theta|.
struct JalOptions {
    double alpha = 1.0, beta = 1.0, a = 30.0, delta = 5e-5;  ///< CIFAR-10 values
};
/// VBL (Wang et al.), reconstructed: alpha * NCE + beta * VCE, VCE = -log(a + p_y).
struct VblOptions {
    double alpha = 1.0, beta = 1.0, a = 0.5;  ///< variation ratio (1 + a) / a = 3
};
/// SNTD (Lan et al.): CE + beta * tau^2 KL over the not-true logits, the previous epoch's model
/// as the teacher.
struct SntdOptions {
    double beta = 1.0, tau = 3.0;  ///< FedNTD's class defaults
};

/// DPR-Occ (paper IV, Alg. 1); defaults are the paper's (shared/spec/protocol.md "Training").
struct DprOccOptions {
    int warmup_epochs = 12;             ///< E_w: L_base alone for epochs e <= E_w
    std::string k_schedule = "linear";  ///< linear | fixed | random
    int k_start = 9, k_end = 2;         ///< Eq. (dynamic K)
    double gamma = 2;                   ///< K's decrease per epoch (a fraction when scaled)
    int k_fixed = 5;                    ///< K for k_schedule: fixed
    std::string evidence = "both";      ///< pred | proto | both (Table VI)
    std::vector<std::string> components = {"pll", "nl", "sntd"};  ///< Table VII
    double tau = 3.0;                                             ///< tau_s of L_SNTD
    double proto_momentum = 0.01;  ///< scene-agnostic EMA weight (ProtoOcc)
    /// > 0: the bank's weight is 1 / (horizon x steps per epoch) (a horizon that scales with a
    /// profile's epochs); 0: proto_momentum per step.
    double proto_horizon_epochs = 0.0;
    /// valid: the prototype top-K is taken among the classes that have a prototype (fewer than K
    /// when fewer have one); all: every class, those without one ranked last (before #28).
    std::string proto_topk = "valid";
    /// logsumexp: log(1 - p_c) = log sum_{j != c} e^z_j - log sum_j e^z_j, which keeps its
    /// gradient for a saturated class; clamp: log1p(-min(p, 1 - 1e-6)) (before #28).
    std::string nl_form = "logsumexp";
    double robust_weight = 1.0;           ///< weight of L_PLL + L_NL + L_SNTD (the paper: 1)
    std::string proto_assign = "margin";  ///< argmax | margin: which voxels define a class mean
    double proto_margin = 0.1;            ///< top-1 minus top-2 teacher probability (ProtoOcc)
    double proto_mix = 0.5;    ///< fused p_c = (1 - mix) adaptive + mix agnostic (class in scene)
    bool proto_warmup = true;  ///< keep the prototypes up to date during the warm-up too
    bool Has(const std::string& component) const;
};

AgceOptions ParseAgce(MethodParams& p);
AnlOptions ParseAnl(MethodParams& p);
JalOptions ParseJal(MethodParams& p);
VblOptions ParseVbl(MethodParams& p);
SntdOptions ParseSntd(MethodParams& p);
DprOccOptions ParseDprOcc(MethodParams& p);

/// Checks a method's keys and fills in their defaults (through MethodParams' getters).
using MethodResolver = std::function<void(MethodParams&)>;

/// Adds a method's keys (a plugin's method; methods/Plugin.hpp). Throws if the name is taken.
void RegisterMethodKeys(const std::string& name, MethodResolver resolve);

/// Method names the trainer knows (built-in, then registered), in a stable order.
std::vector<std::string> MethodNames();

/// Checks the method's name and keys and fills in every default (so that the recorded
/// configuration is complete). Throws occ::Error naming the file and key.
void ResolveMethod(MethodConfig& method);

}  // namespace occ::train
