// The paper's qualitative claims, each as a test on a table's numbers (docs/benchmark.md
// "Findings"). The same tests run on the paper's own numbers, where every claim holds (a test
// checks that), so a "does not hold" on ours is a difference of the reproduction, not of wording.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "Report.hpp"
#include "Util.hpp"
#include "occ/core/Error.hpp"

namespace occ::bench {

namespace {

const std::vector<std::string> kBaselines = {"agce", "anl", "jal", "vbl"};
const std::vector<std::string> kMethods = {"agce", "anl", "jal", "vbl", "sntd", "dpr-occ"};
constexpr double kAlive = 0.5;  // a class "survives" with an IoU of at least 0.5 %

int Alive(const RowNumbers& n) {
    int k = 0;
    for (int c = 1; c < 20; ++c)
        if (n.classes[static_cast<std::size_t>(c)] >= kAlive) ++k;
    return k;
}

// Rows a claim needs; nullopt (and the missing rows named) when one is absent.
struct Need {
    const NumbersOf& numbers;
    std::vector<std::string> missing;
    const RowNumbers* operator()(const std::string& table, const std::string& row) {
        const RowNumbers* n = numbers(table, row);
        if (n == nullptr) missing.push_back(table + "/" + row);
        return n;
    }
};

Finding Verdict(std::string claim, Need& need, bool holds, std::string evidence) {
    Finding f;
    f.claim = std::move(claim);
    if (!need.missing.empty()) {
        f.verdict = "not run";
        std::string m;
        for (const std::string& k : need.missing) m += (m.empty() ? "" : ", ") + k;
        f.evidence = "needs " + m;
        return f;
    }
    f.verdict = holds ? "holds" : "does not hold";
    f.evidence = std::move(evidence);
    return f;
}

// The method with the best value among `methods` at `prefix` of `table` (nullptr if any is
// missing).
std::string Best(Need& need, const std::string& table, const std::string& prefix,
                 const std::vector<std::string>& methods, bool by_miou, std::string& evidence) {
    std::string best;
    double best_v = -1;
    for (const std::string& m : methods) {
        const RowNumbers* n = need(table, prefix + m);
        if (n == nullptr) continue;
        const double v = by_miou ? n->miou : n->iou;
        evidence += (evidence.empty() ? "" : ", ") + m + " " + Fixed2(v);
        if (v > best_v) {
            best_v = v;
            best = m;
        }
    }
    return best;
}

}  // namespace

std::vector<Finding> CheckFindings(const NumbersOf& numbers) {
    std::vector<Finding> out;
    {
        Need need{numbers, {}};
        const RowNumbers* a0 = need("I", "asym-0");
        const RowNumbers* a50 = need("I", "asym-50");
        bool holds = false;
        std::string ev;
        if (a0 != nullptr && a50 != nullptr) {
            holds = a50->iou >= 0.9 * a0->iou && a50->miou < a0->miou;
            ev = "IoU " + Fixed2(a50->iou) + " at 50 % vs " + Fixed2(a0->iou) + " at 0 %; mIoU " +
                 Fixed2(a50->miou) + " vs " + Fixed2(a0->miou);
        }
        out.push_back(Verdict(
            "Table I: geometry survives 50 % noise (IoU keeps at least 90 % of its clean value) "
            "while mIoU drops",
            need, holds, ev));
    }
    {
        Need need{numbers, {}};
        const RowNumbers* a0 = need("I", "asym-0");
        const RowNumbers* a90 = need("I", "asym-90");
        bool holds = false;
        std::string ev;
        if (a0 != nullptr && a90 != nullptr && a0->iou > 0 && a0->miou > 0) {
            const double ki = a90->iou / a0->iou, km = a90->miou / a0->miou;
            holds = km < ki;
            ev = "at 90 % IoU keeps " + Fixed2(100 * ki) + " % of its clean value, mIoU " +
                 Fixed2(100 * km) + " %";
        }
        out.push_back(
            Verdict("Table I: semantics degrade before structure: at 90 % noise mIoU loses a "
                    "larger share than IoU",
                    need, holds, ev));
    }
    {
        Need need{numbers, {}};
        bool holds = true;
        std::string ev;
        for (const std::string& m : kBaselines) {
            const RowNumbers* lo = need("II", "asym-50/" + m);
            const RowNumbers* hi = need("II", "asym-90/" + m);
            if (lo == nullptr || hi == nullptr) continue;
            holds = holds && Alive(*hi) < Alive(*lo);
            ev += (ev.empty() ? "" : "; ") + m + " " + std::to_string(Alive(*lo)) + " -> " +
                  std::to_string(Alive(*hi));
        }
        out.push_back(Verdict(
            "Table II: the image-domain losses (AGCE, ANL, JAL, VBL) lose classes at 90 %: each "
            "has fewer classes with IoU >= 0.5 at 90 % than at 50 %",
            need, holds, "classes with IoU >= 0.5, 50 % -> 90 %: " + ev));
    }
    {
        Need need{numbers, {}};
        const RowNumbers* sntd = need("II", "asym-90/sntd");
        std::vector<double> others;
        for (const char* m : {"agce", "anl", "jal", "vbl", "dpr-occ"})
            if (const RowNumbers* n = need("II", "asym-90/" + std::string(m)))
                others.push_back(n->iou);
        bool holds = false;
        std::string ev;
        if (sntd != nullptr && others.size() == 5) {
            std::sort(others.begin(), others.end());
            holds = sntd->iou < 0.5 * others[2];
            ev = "SNTD IoU " + Fixed2(sntd->iou) + " vs the others' median " + Fixed2(others[2]);
        }
        out.push_back(Verdict(
            "Table II: SNTD collapses at 90 %: its IoU is below half the other methods' median",
            need, holds, ev));
    }
    for (const std::string rate : {"90", "70", "50"}) {
        Need need{numbers, {}};
        std::string ev;
        const std::string best = Best(need, "II", "asym-" + rate + "/", kMethods, true, ev);
        out.push_back(Verdict("Table II: DPR-Occ has the best mIoU at " + rate + " %", need,
                              best == "dpr-occ", "mIoU: " + ev));
    }
    {
        Need need{numbers, {}};
        std::string ev;
        const std::string best = Best(need, "II", "asym-90/", kMethods, false, ev);
        out.push_back(Verdict("Table II: DPR-Occ keeps the geometry at 90 %: the best IoU", need,
                              best == "dpr-occ", "IoU: " + ev));
    }
    for (const std::string level : {"mild", "moderate", "severe"}) {
        Need need{numbers, {}};
        std::string ev;
        const std::string best = Best(need, "III", "trail-" + level + "/", kMethods, true, ev);
        out.push_back(Verdict("Table III: DPR-Occ has the best mIoU under " + level + " trailing",
                              need, best == "dpr-occ", "mIoU: " + ev));
    }
    {
        Need need{numbers, {}};
        std::vector<const RowNumbers*> rows;
        std::string ev;
        for (int e = 6; e <= 18; e += 2) {
            rows.push_back(need("IV", "ew-" + std::to_string(e)));
            if (rows.back() != nullptr)
                ev += (ev.empty() ? "" : ", ") + std::to_string(e) + ": " +
                      Fixed2(rows.back()->iou) + " / " + Fixed2(rows.back()->miou);
        }
        bool holds = need.missing.empty();
        if (holds) {
            for (std::size_t i = 0; i + 1 < rows.size(); ++i)
                holds =
                    holds && rows.back()->iou < rows[i]->iou && rows.back()->miou < rows[i]->miou;
        }
        out.push_back(
            Verdict("Table IV: too long a warm-up hurts: E_w = 18 has the lowest IoU and mIoU",
                    need, holds, "E_w: IoU / mIoU " + ev));
    }
    {
        Need need{numbers, {}};
        const RowNumbers* lin70 = need("V", "asym-70/linear");
        const RowNumbers* fix2 = need("V", "asym-70/fixed-2");
        const RowNumbers* lin50 = need("V", "asym-50/linear");
        const RowNumbers* fix9 = need("V", "asym-50/fixed-9");
        bool holds = false;
        std::string ev;
        if (need.missing.empty()) {
            holds = lin70->miou > fix2->miou && lin50->miou > fix9->miou;
            ev = "mIoU at 70 %: linear " + Fixed2(lin70->miou) + ", fixed 2 " + Fixed2(fix2->miou) +
                 "; at 50 %: linear " + Fixed2(lin50->miou) + ", fixed 9 " + Fixed2(fix9->miou);
        }
        out.push_back(Verdict(
            "Table V: the linear K schedule beats a fixed small K at 70 % and a fixed large K at "
            "50 % (mIoU)",
            need, holds, ev));
    }
    {
        Need need{numbers, {}};
        const RowNumbers* pred = need("VI", "pred");
        const RowNumbers* proto = need("VI", "proto");
        const RowNumbers* both = need("VI", "both");
        bool holds = false;
        std::string ev;
        if (need.missing.empty()) {
            holds = both->miou > pred->miou && both->miou > proto->miou;
            ev = "mIoU: pred " + Fixed2(pred->miou) + ", proto " + Fixed2(proto->miou) + ", both " +
                 Fixed2(both->miou);
        }
        out.push_back(Verdict("Table VI: both evidence sources together beat either alone (mIoU)",
                              need, holds, ev));
    }
    {
        Need need{numbers, {}};
        const RowNumbers* standard = need("VII", "standard");
        const RowNumbers* pll = need("VII", "pll");
        const RowNumbers* pn = need("VII", "pll-nl");
        const RowNumbers* full = need("VII", "pll-nl-sntd");
        bool holds = false;
        std::string ev;
        if (need.missing.empty()) {
            holds = pll->miou > standard->miou && full->miou > standard->miou &&
                    full->miou >= std::max(pll->miou, pn->miou);
            ev = "mIoU: standard " + Fixed2(standard->miou) + ", +PLL " + Fixed2(pll->miou) +
                 ", +NL " + Fixed2(pn->miou) + ", +SNTD " + Fixed2(full->miou);
        }
        out.push_back(Verdict(
            "Table VII: PLL alone improves on standard training, and the full method is the best",
            need, holds, ev));
    }
    return out;
}

}  // namespace occ::bench
