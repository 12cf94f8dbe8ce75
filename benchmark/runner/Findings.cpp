// The paper's qualitative claims, each as a test on a table's numbers (docs/benchmark.md
// "Findings"). The same tests run on the paper's own numbers, where every claim holds (a test
// checks that), so a "does not hold" on ours is a difference of the reproduction, not of wording.
//
// Every claim is a set of differences that it says are positive ("DPR-Occ's mIoU minus AGCE's"),
// each a function of one seed's numbers of the rows involved. On the paper's numbers (one run per
// cell) they are decided as they stand; on ours each difference is taken per seed, on the seeds
// all the rows share, and decided by its t-interval (Decide).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>

#include "Report.hpp"
#include "Util.hpp"
#include "occ/core/Error.hpp"

namespace occ::bench {

namespace {

const std::vector<std::string> kBaselines = {"agce", "anl", "jal", "vbl"};
const std::vector<std::string> kMethods = {"agce", "anl", "jal", "vbl", "sntd", "dpr-occ"};
constexpr double kAlive = 0.5;  // a class "survives" with an IoU of at least 0.5 %

int Alive(const RowSample& n) {
    int k = 0;
    for (int c = 1; c < 20; ++c)
        if (n.classes[static_cast<std::size_t>(c)] >= kAlive) ++k;
    return k;
}

// The rows a claim uses, by position; one sample of each (the same seed) for a difference.
using Samples = std::vector<const RowSample*>;

struct Difference {
    std::string what;  ///< "dpr-occ - agce"
    /// NaN where a seed's numbers do not define it (a share of a clean value of 0): such a seed
    /// can neither support the claim nor refute it, so the claim is not resolved.
    std::function<double(const Samples&)> value;
    bool strict = true;  ///< the claim is value > 0 (false: value >= 0, on the paper's numbers)
    std::string undefined_why;  ///< what makes a seed's value undefined, for the evidence
};

class Claim {
  public:
    Claim(const NumbersOf& numbers, std::string text) : numbers_(numbers) {
        finding_.claim = std::move(text);
    }

    // The row's position in Samples (the row is recorded as missing when absent).
    std::size_t Row(const std::string& table, const std::string& row) {
        const RowNumbers* n = numbers_(table, row);
        if (n == nullptr) missing_.push_back(table + "/" + row);
        rows_.push_back(n);
        return rows_.size() - 1;
    }
    const RowNumbers* Get(std::size_t i) const { return rows_[i]; }
    bool Complete() const { return missing_.empty(); }

    void Add(std::string what, std::function<double(const Samples&)> value, bool strict = true,
             std::string undefined_why = {}) {
        differences_.push_back(
            {std::move(what), std::move(value), strict, std::move(undefined_why)});
    }

    // `evidence` describes the rows' means.
    Finding Decide(bench::Decide mode, const std::string& evidence) {
        if (!missing_.empty()) {
            std::string m;
            for (const std::string& k : missing_) m += (m.empty() ? "" : ", ") + k;
            finding_.verdict = "not run";
            finding_.evidence = "needs " + m;
            return finding_;
        }
        // The seeds every row has (the paper's rows have one unnamed sample).
        std::vector<std::vector<std::size_t>> picks;  // per shared seed: the sample of each row
        if (std::all_of(rows_.begin(), rows_.end(),
                        [](const RowNumbers* r) { return r->seeds.empty(); })) {
            picks.push_back(std::vector<std::size_t>(rows_.size(), 0));
        } else {
            std::set<std::uint64_t> shared(rows_[0]->seeds.begin(), rows_[0]->seeds.end());
            for (const RowNumbers* r : rows_) {
                std::set<std::uint64_t> mine(r->seeds.begin(), r->seeds.end()), both;
                std::set_intersection(shared.begin(), shared.end(), mine.begin(), mine.end(),
                                      std::inserter(both, both.begin()));
                shared = both;
            }
            for (const std::uint64_t seed : shared) {
                std::vector<std::size_t> pick;
                for (const RowNumbers* r : rows_)
                    pick.push_back(static_cast<std::size_t>(
                        std::find(r->seeds.begin(), r->seeds.end(), seed) - r->seeds.begin()));
                picks.push_back(pick);
            }
        }
        const int n = static_cast<int>(picks.size());
        bool all_above = n > 0, any_below = false, point_holds = n > 0;
        std::string diffs;
        for (const Difference& d : differences_) {
            std::vector<double> values;
            for (const std::vector<std::size_t>& pick : picks) {
                Samples s;
                for (std::size_t i = 0; i < rows_.size(); ++i)
                    s.push_back(&rows_[i]->samples[pick[i]]);
                values.push_back(d.value(s));
            }
            const auto undefined =
                std::count_if(values.begin(), values.end(), [](double v) { return std::isnan(v); });
            if (undefined > 0) {
                all_above = false;
                point_holds = false;
                diffs += (diffs.empty() ? "" : ", ") + d.what +
                         Str(" undefined on ", undefined, " of ", n, n == 1 ? " seed" : " seeds");
                if (!d.undefined_why.empty()) diffs += " (" + d.undefined_why + ")";
                continue;
            }
            const Interval i = MeanInterval(values);
            point_holds = point_holds && (d.strict ? i.mean > 0 : i.mean >= 0);
            if (i.has_interval) {
                all_above = all_above && i.Low() > 0;
                any_below = any_below || i.High() < 0;
                diffs += (diffs.empty() ? "" : ", ") + d.what + " " + SignedPm(i);
            } else {
                all_above = false;
                diffs += (diffs.empty() ? "" : ", ") + d.what + " " + Signed(i.mean);
            }
        }
        finding_.evidence = evidence;
        if (mode == bench::Decide::kPoint) {
            finding_.verdict = point_holds ? "holds" : "does not hold";
            return finding_;
        }
        finding_.evidence += Str("; claimed-positive differences over ", n,
                                 n == 1 ? " seed: " : " shared seeds (mean ± 95 % t): ", diffs);
        if (n >= 2 && all_above) {
            finding_.verdict = "holds";
        } else if (n >= 2 && any_below) {
            finding_.verdict = "does not hold";
        } else {
            finding_.verdict = Str("not resolved at ", n, n == 1 ? " seed" : " seeds");
            if (n == 1)
                finding_.evidence += point_holds ? " (holds on that seed)" : " (fails on it)";
        }
        return finding_;
    }

  private:
    static std::string Signed(double v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%+.2f", v);
        return buf;
    }
    static std::string SignedPm(const Interval& i) {
        return Signed(i.mean) + " ± " + Fixed2(i.half_width);
    }

    const NumbersOf& numbers_;
    Finding finding_;
    std::vector<const RowNumbers*> rows_;
    std::vector<std::string> missing_;
    std::vector<Difference> differences_;
};

double Iou(const RowSample* s) { return s->iou; }
double Miou(const RowSample* s) { return s->miou; }

// "DPR-Occ is the best of `kMethods` at `prefix` by mIoU (or IoU)".
Finding BestIs(const NumbersOf& numbers, Decide mode, const std::string& text,
               const std::string& table, const std::string& prefix, bool by_miou) {
    Claim c(numbers, text);
    std::vector<std::size_t> at;
    for (const std::string& m : kMethods) at.push_back(c.Row(table, prefix + m));
    const std::size_t ours = at.back();
    std::string ev = by_miou ? "mIoU: " : "IoU: ";
    for (std::size_t i = 0; i < kMethods.size(); ++i) {
        if (const RowNumbers* r = c.Get(at[i]))
            ev += (i == 0 ? "" : ", ") + kMethods[i] + " " + Fixed2(by_miou ? r->miou : r->iou);
        if (i + 1 == kMethods.size()) break;
        const std::size_t other = at[i];
        c.Add("dpr-occ - " + kMethods[i], [=](const Samples& s) {
            return by_miou ? Miou(s[ours]) - Miou(s[other]) : Iou(s[ours]) - Iou(s[other]);
        });
    }
    return c.Decide(mode, ev);
}

}  // namespace

std::vector<Finding> CheckFindings(const NumbersOf& numbers, Decide mode) {
    std::vector<Finding> out;
    {
        Claim c(numbers,
                "Table I: geometry survives 50 % noise (IoU keeps at least 90 % of its clean "
                "value) while mIoU drops");
        const std::size_t a0 = c.Row("I", "asym-0"), a50 = c.Row("I", "asym-50");
        std::string ev;
        if (c.Complete())
            ev = "IoU " + Fixed2(c.Get(a50)->iou) + " at 50 % vs " + Fixed2(c.Get(a0)->iou) +
                 " at 0 %; mIoU " + Fixed2(c.Get(a50)->miou) + " vs " + Fixed2(c.Get(a0)->miou);
        c.Add(
            "IoU(50) - 0.9 IoU(0)",
            [=](const Samples& s) { return Iou(s[a50]) - 0.9 * Iou(s[a0]); }, false);
        c.Add("mIoU(0) - mIoU(50)", [=](const Samples& s) { return Miou(s[a0]) - Miou(s[a50]); });
        out.push_back(c.Decide(mode, ev));
    }
    {
        Claim c(numbers,
                "Table I: semantics degrade before structure: at 90 % noise mIoU loses a larger "
                "share than IoU");
        const std::size_t a0 = c.Row("I", "asym-0"), a90 = c.Row("I", "asym-90");
        std::string ev;
        if (c.Complete() && c.Get(a0)->iou > 0 && c.Get(a0)->miou > 0)
            ev = "at 90 % IoU keeps " + Fixed2(100 * c.Get(a90)->iou / c.Get(a0)->iou) +
                 " % of its clean value, mIoU " + Fixed2(100 * c.Get(a90)->miou / c.Get(a0)->miou) +
                 " %";
        c.Add(
            "IoU share - mIoU share",
            [=](const Samples& s) {
                if (!(Iou(s[a0]) > 0 && Miou(s[a0]) > 0)) return std::nan("");
                return Iou(s[a90]) / Iou(s[a0]) - Miou(s[a90]) / Miou(s[a0]);
            },
            true, "a clean IoU or mIoU of 0 keeps no share");
        out.push_back(c.Decide(mode, ev));
    }
    {
        Claim c(numbers,
                "Table II: the image-domain losses (AGCE, ANL, JAL, VBL) lose classes at 90 %: "
                "each has fewer classes with IoU >= 0.5 at 90 % than at 50 %");
        std::string ev;
        for (const std::string& m : kBaselines) {
            const std::size_t lo = c.Row("II", "asym-50/" + m), hi = c.Row("II", "asym-90/" + m);
            if (c.Get(lo) != nullptr && c.Get(hi) != nullptr) {
                std::string counts;
                for (std::size_t k = 0; k < c.Get(lo)->samples.size(); ++k)
                    counts += (k == 0 ? "" : "/") + std::to_string(Alive(c.Get(lo)->samples[k]));
                counts += " -> ";
                for (std::size_t k = 0; k < c.Get(hi)->samples.size(); ++k)
                    counts += (k == 0 ? "" : "/") + std::to_string(Alive(c.Get(hi)->samples[k]));
                ev += (ev.empty() ? "" : "; ") + m + " " + counts;
            }
            c.Add(m + " classes(50) - classes(90)",
                  [=](const Samples& s) { return double(Alive(*s[lo]) - Alive(*s[hi])); });
        }
        out.push_back(c.Decide(mode, "classes with IoU >= 0.5, 50 % -> 90 % (per seed): " + ev));
    }
    {
        Claim c(numbers,
                "Table II: SNTD collapses at 90 %: its IoU is below half the other methods' "
                "median");
        const std::size_t sntd = c.Row("II", "asym-90/sntd");
        std::vector<std::size_t> others;
        for (const char* m : {"agce", "anl", "jal", "vbl", "dpr-occ"})
            others.push_back(c.Row("II", "asym-90/" + std::string(m)));
        const auto median = [=](const std::function<double(std::size_t)>& iou) {
            std::vector<double> v;
            for (const std::size_t o : others) v.push_back(iou(o));
            std::sort(v.begin(), v.end());
            return v[2];
        };
        std::string ev;
        if (c.Complete())
            ev = "SNTD IoU " + Fixed2(c.Get(sntd)->iou) + " vs the others' median " +
                 Fixed2(median([&](std::size_t o) { return c.Get(o)->iou; }));
        c.Add("half the median - SNTD", [=](const Samples& s) {
            return 0.5 * median([&](std::size_t o) { return Iou(s[o]); }) - Iou(s[sntd]);
        });
        out.push_back(c.Decide(mode, ev));
    }
    for (const std::string rate : {"90", "70", "50"})
        out.push_back(BestIs(numbers, mode, "Table II: DPR-Occ has the best mIoU at " + rate + " %",
                             "II", "asym-" + rate + "/", true));
    out.push_back(BestIs(numbers, mode,
                         "Table II: DPR-Occ keeps the geometry at 90 %: the best IoU", "II",
                         "asym-90/", false));
    for (const std::string level : {"mild", "moderate", "severe"})
        out.push_back(BestIs(numbers, mode,
                             "Table III: DPR-Occ has the best mIoU under " + level + " trailing",
                             "III", "trail-" + level + "/", true));
    {
        Claim c(numbers,
                "Table IV: too long a warm-up hurts: E_w = 18 has the lowest IoU and mIoU");
        std::vector<std::size_t> rows;
        std::string ev;
        for (int e = 6; e <= 18; e += 2) {
            rows.push_back(c.Row("IV", "ew-" + std::to_string(e)));
            if (const RowNumbers* r = c.Get(rows.back()))
                ev += (ev.empty() ? "" : ", ") + std::to_string(e) + ": " + Fixed2(r->iou) + " / " +
                      Fixed2(r->miou);
        }
        const std::size_t last = rows.back();
        for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
            const std::size_t e = rows[i];
            const std::string name = "E_w " + std::to_string(6 + 2 * i) + " - 18";
            c.Add(name + " IoU", [=](const Samples& s) { return Iou(s[e]) - Iou(s[last]); });
            c.Add(name + " mIoU", [=](const Samples& s) { return Miou(s[e]) - Miou(s[last]); });
        }
        out.push_back(c.Decide(mode, "E_w: IoU / mIoU " + ev));
    }
    {
        Claim c(numbers,
                "Table V: the linear K schedule beats a fixed small K at 70 % and a fixed large K "
                "at 50 % (mIoU)");
        const std::size_t lin70 = c.Row("V", "asym-70/linear"),
                          fix2 = c.Row("V", "asym-70/fixed-2");
        const std::size_t lin50 = c.Row("V", "asym-50/linear"),
                          fix9 = c.Row("V", "asym-50/fixed-9");
        std::string ev;
        if (c.Complete())
            ev = "mIoU at 70 %: linear " + Fixed2(c.Get(lin70)->miou) + ", fixed 2 " +
                 Fixed2(c.Get(fix2)->miou) + "; at 50 %: linear " + Fixed2(c.Get(lin50)->miou) +
                 ", fixed 9 " + Fixed2(c.Get(fix9)->miou);
        c.Add("linear - fixed 2 (70 %)",
              [=](const Samples& s) { return Miou(s[lin70]) - Miou(s[fix2]); });
        c.Add("linear - fixed 9 (50 %)",
              [=](const Samples& s) { return Miou(s[lin50]) - Miou(s[fix9]); });
        out.push_back(c.Decide(mode, ev));
    }
    {
        Claim c(numbers, "Table VI: both evidence sources together beat either alone (mIoU)");
        const std::size_t pred = c.Row("VI", "pred"), proto = c.Row("VI", "proto"),
                          both = c.Row("VI", "both");
        std::string ev;
        if (c.Complete())
            ev = "mIoU: pred " + Fixed2(c.Get(pred)->miou) + ", proto " +
                 Fixed2(c.Get(proto)->miou) + ", both " + Fixed2(c.Get(both)->miou);
        c.Add("both - pred", [=](const Samples& s) { return Miou(s[both]) - Miou(s[pred]); });
        c.Add("both - proto", [=](const Samples& s) { return Miou(s[both]) - Miou(s[proto]); });
        out.push_back(c.Decide(mode, ev));
    }
    {
        Claim c(numbers,
                "Table VII: PLL alone improves on standard training, and the full method is the "
                "best");
        const std::size_t standard = c.Row("VII", "standard"), pll = c.Row("VII", "pll"),
                          pn = c.Row("VII", "pll-nl"), full = c.Row("VII", "pll-nl-sntd");
        std::string ev;
        if (c.Complete())
            ev = "mIoU: standard " + Fixed2(c.Get(standard)->miou) + ", +PLL " +
                 Fixed2(c.Get(pll)->miou) + ", +NL " + Fixed2(c.Get(pn)->miou) + ", +SNTD " +
                 Fixed2(c.Get(full)->miou);
        c.Add("+PLL - standard",
              [=](const Samples& s) { return Miou(s[pll]) - Miou(s[standard]); });
        c.Add("full - standard",
              [=](const Samples& s) { return Miou(s[full]) - Miou(s[standard]); });
        c.Add(
            "full - +PLL", [=](const Samples& s) { return Miou(s[full]) - Miou(s[pll]); }, false);
        c.Add(
            "full - +NL", [=](const Samples& s) { return Miou(s[full]) - Miou(s[pn]); }, false);
        out.push_back(c.Decide(mode, ev));
    }
    return out;
}

}  // namespace occ::bench

namespace occ::bench {

Comparison Compare(const std::string& setting, const std::string& a_label, const RowNumbers& a,
                   const std::string& b_label, const RowNumbers& b) {
    Comparison c;
    c.setting = setting;
    c.a = a_label;
    c.b = b_label;
    std::vector<double> am, bm, ai, bi;
    for (std::size_t i = 0; i < a.seeds.size(); ++i) {
        const auto j = std::find(b.seeds.begin(), b.seeds.end(), a.seeds[i]);
        if (j == b.seeds.end()) continue;
        const RowSample& y = b.samples[static_cast<std::size_t>(j - b.seeds.begin())];
        c.seeds.push_back(a.seeds[i]);
        am.push_back(a.samples[i].miou);
        bm.push_back(y.miou);
        ai.push_back(a.samples[i].iou);
        bi.push_back(y.iou);
    }
    c.miou = PairedT(am, bm);
    c.iou = PairedT(ai, bi);
    const Interval& d = c.miou.difference;
    const std::size_t n = c.seeds.size();
    if (d.has_interval && d.Low() > 0) {
        c.finding = a_label + " better";
    } else if (d.has_interval && d.High() < 0) {
        c.finding = b_label + " better";
    } else {
        c.finding = Str("not resolved at ", n, n == 1 ? " seed" : " seeds");
    }
    return c;
}

std::vector<Comparison> PairedComparisons(const NumbersOf& ours) {
    const std::vector<std::pair<std::string, std::string>> settings = {
        {"II", "asym-50"},     {"II", "asym-70"},         {"II", "asym-90"},
        {"III", "trail-mild"}, {"III", "trail-moderate"}, {"III", "trail-severe"}};
    std::vector<Comparison> out;
    for (const auto& [table, variant] : settings) {
        const RowNumbers* base = ours("I", variant);
        const auto row = [&](const std::string& m) { return ours(table, variant + "/" + m); };
        if (base != nullptr)
            for (const std::string& m : kMethods)
                if (const RowNumbers* r = row(m))
                    out.push_back(Compare(variant, m, *r, "base", *base));
        if (const RowNumbers* dpr = row("dpr-occ"))
            for (const std::string& m : kMethods)
                if (m != "dpr-occ")
                    if (const RowNumbers* r = row(m))
                        out.push_back(Compare(variant, "dpr-occ", *dpr, m, *r));
    }
    return out;
}

}  // namespace occ::bench
