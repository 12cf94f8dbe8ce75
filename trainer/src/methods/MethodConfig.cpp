#include "methods/MethodConfig.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::train {

namespace {

// The shortest text that reads back as the same double (what config.yaml records).
std::string Canonical(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string Join(const std::vector<std::string>& items) {
    std::string s;
    for (const std::string& i : items) s += (s.empty() ? "" : ", ") + i;
    return s;
}

}  // namespace

void MethodParams::Set(const std::string& key, std::string scalar) {
    lists_.erase(key);
    scalars_[key] = std::move(scalar);
}

void MethodParams::SetList(const std::string& key, std::vector<std::string> items) {
    scalars_.erase(key);
    lists_[key] = std::move(items);
}

double MethodParams::Number(const std::string& key, double def, double lo, double hi,
                            bool integer) {
    used_.insert(key);
    if (lists_.count(key) != 0) Fail(where, ".", key, ": expected a number, got a list");
    double v = def;
    const auto it = scalars_.find(key);
    if (it != scalars_.end()) {
        const std::string& t = it->second;
        const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v))
            Fail(where, ".", key, ": expected a number, got '", t, "'");
    }
    if (integer && v != std::floor(v)) Fail(where, ".", key, ": expected an integer, got ", v);
    if (v < lo || v > hi) Fail(where, ".", key, ": ", v, " is outside [", lo, ", ", hi, "]");
    Set(key, Canonical(v));
    return v;
}

int MethodParams::Integer(const std::string& key, int def, int lo, int hi) {
    return static_cast<int>(Number(key, def, lo, hi, true));
}

bool MethodParams::Flag(const std::string& key, bool def) {
    const std::string v = Choice(key, def ? "true" : "false", {"true", "false"});
    return v == "true";
}

std::string MethodParams::Text(const std::string& key, const std::string& def) {
    used_.insert(key);
    if (lists_.count(key) != 0) Fail(where, ".", key, ": expected a scalar, not a list");
    const auto it = scalars_.find(key);
    const std::string v = it == scalars_.end() ? def : it->second;
    Set(key, v);
    return v;
}

std::string MethodParams::Choice(const std::string& key, const std::string& def,
                                 const std::vector<std::string>& allowed) {
    used_.insert(key);
    if (lists_.count(key) != 0) Fail(where, ".", key, ": expected one of ", Join(allowed));
    const auto it = scalars_.find(key);
    const std::string v = it == scalars_.end() ? def : it->second;
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
        Fail(where, ".", key, ": '", v, "' is not one of ", Join(allowed));
    Set(key, v);
    return v;
}

std::vector<std::string> MethodParams::Subset(const std::string& key,
                                              const std::vector<std::string>& def,
                                              const std::vector<std::string>& allowed) {
    used_.insert(key);
    if (scalars_.count(key) != 0)
        Fail(where, ".", key, ": expected a list of ", Join(allowed), ", e.g. [", allowed[0], "]");
    const auto it = lists_.find(key);
    const std::vector<std::string> v = it == lists_.end() ? def : it->second;
    if (v.empty()) Fail(where, ".", key, ": must name at least one of ", Join(allowed));
    std::set<std::string> seen;
    for (const std::string& i : v) {
        if (std::find(allowed.begin(), allowed.end(), i) == allowed.end())
            Fail(where, ".", key, ": '", i, "' is not one of ", Join(allowed));
        if (!seen.insert(i).second) Fail(where, ".", key, ": '", i, "' is listed twice");
    }
    SetList(key, v);
    return v;
}

void MethodParams::CheckAllUsed(const std::string& method) const {
    const auto check = [&](const std::string& key) {
        if (used_.count(key) == 0) Fail(where, ": unknown key '", key, "' for method ", method);
    };
    for (const auto& [k, v] : scalars_) check(k);
    for (const auto& [k, v] : lists_) check(k);
}

bool DprOccOptions::Has(const std::string& component) const {
    return std::find(components.begin(), components.end(), component) != components.end();
}

namespace {
constexpr double kInf = 1e300;
}

AgceOptions ParseAgce(MethodParams& p) {
    AgceOptions o;
    o.alpha = p.Number("alpha", o.alpha, 0, kInf);
    o.beta = p.Number("beta", o.beta, 0, kInf);
    o.a = p.Number("a", o.a, 1e-12, kInf);
    o.q = p.Number("q", o.q, 1e-12, kInf);
    return o;
}

AnlOptions ParseAnl(MethodParams& p) {
    AnlOptions o;
    o.alpha = p.Number("alpha", o.alpha, 0, kInf);
    o.beta = p.Number("beta", o.beta, 0, kInf);
    o.delta = p.Number("delta", o.delta, 0, kInf);
    o.min_prob = p.Number("min_prob", o.min_prob, 1e-30, 0.5);
    return o;
}

JalOptions ParseJal(MethodParams& p) {
    JalOptions o;
    o.alpha = p.Number("alpha", o.alpha, 0, kInf);
    o.beta = p.Number("beta", o.beta, 0, kInf);
    o.a = p.Number("a", o.a, 1, kInf);
    o.delta = p.Number("delta", o.delta, 0, kInf);
    return o;
}

VblOptions ParseVbl(MethodParams& p) {
    VblOptions o;
    o.alpha = p.Number("alpha", o.alpha, 0, kInf);
    o.beta = p.Number("beta", o.beta, 0, kInf);
    o.a = p.Number("a", o.a, 1e-12, kInf);
    return o;
}

SntdOptions ParseSntd(MethodParams& p) {
    SntdOptions o;
    o.beta = p.Number("beta", o.beta, 0, kInf);
    o.tau = p.Number("tau", o.tau, 1e-6, kInf);
    return o;
}

DprOccOptions ParseDprOcc(MethodParams& p) {
    DprOccOptions o;
    o.warmup_epochs = p.Integer("warmup_epochs", o.warmup_epochs, 0, 100000);
    o.k_schedule = p.Choice("k_schedule", o.k_schedule, {"linear", "fixed", "random"});
    o.k_start = p.Integer("k_start", o.k_start, 1, 20);
    o.k_end = p.Integer("k_end", o.k_end, 1, 20);
    o.gamma = p.Number("gamma", o.gamma, 0, 20);
    o.k_fixed = p.Integer("k_fixed", o.k_fixed, 1, 20);
    if (o.k_end > o.k_start)
        Fail(p.where, ": k_end (", o.k_end, ") must not exceed k_start (", o.k_start, ")");
    o.evidence = p.Choice("evidence", o.evidence, {"pred", "proto", "both"});
    o.components = p.Subset("components", o.components, {"pll", "nl", "sntd"});
    o.tau = p.Number("tau", o.tau, 1e-6, kInf);
    o.proto_momentum = p.Number("proto_momentum", o.proto_momentum, 0, 1);
    o.proto_horizon_epochs = p.Number("proto_horizon_epochs", o.proto_horizon_epochs, 0, 1e6);
    o.proto_topk = p.Choice("proto_topk", o.proto_topk, {"valid", "all"});
    o.nl_form = p.Choice("nl_form", o.nl_form, {"logsumexp", "clamp"});
    o.robust_weight = p.Number("robust_weight", o.robust_weight, 0, 1e6);
    o.proto_assign = p.Choice("proto_assign", o.proto_assign, {"argmax", "margin"});
    o.proto_margin = p.Number("proto_margin", o.proto_margin, 0, 1);
    o.proto_mix = p.Number("proto_mix", o.proto_mix, 0, 1);
    o.proto_warmup = p.Flag("proto_warmup", o.proto_warmup);
    return o;
}

namespace {

std::vector<std::pair<std::string, MethodResolver>>& Resolvers() {
    static std::vector<std::pair<std::string, MethodResolver>> r = {
        {"base", [](MethodParams&) {}},
        {"agce", [](MethodParams& p) { ParseAgce(p); }},
        {"anl", [](MethodParams& p) { ParseAnl(p); }},
        {"jal", [](MethodParams& p) { ParseJal(p); }},
        {"vbl", [](MethodParams& p) { ParseVbl(p); }},
        {"sntd", [](MethodParams& p) { ParseSntd(p); }},
        {"dpr-occ", [](MethodParams& p) { ParseDprOcc(p); }},
    };
    return r;
}

}  // namespace

void RegisterMethodKeys(const std::string& name, MethodResolver resolve) {
    if (name.empty()) Fail("a method needs a name");
    for (const auto& [n, r] : Resolvers())
        if (n == name) Fail("method '", name, "' is registered already");
    Resolvers().emplace_back(name, std::move(resolve));
}

std::vector<std::string> MethodNames() {
    std::vector<std::string> n;
    for (const auto& [name, r] : Resolvers()) n.push_back(name);
    return n;
}

void ResolveMethod(MethodConfig& method) {
    for (const auto& [name, resolve] : Resolvers()) {
        if (name != method.name) continue;
        resolve(method.params);
        method.params.CheckAllUsed(name);
        return;
    }
    Fail(method.params.where, ".name: '", method.name, "' is not a known method (",
         Join(MethodNames()), ")");
}

}  // namespace occ::train
