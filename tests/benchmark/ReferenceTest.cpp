// benchmark/reference/paper.yaml against the paper's .tex, the tables' rows against it, and the
// findings' tests on the paper's own numbers (where every claim must hold).
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>

#include "Report.hpp"
#include "Spec.hpp"
#include "TestUtil.hpp"
#include "occ/io/Files.hpp"

namespace occ::bench {
namespace {

std::string Tex() {
    // Whitespace collapsed, so "6.41  &" and "6.41 &" read alike.
    const std::string t =
        io::ReadText(std::string(OCCNL_TESTS_DIR) + "/data/occnl-paper-tables.tex");
    return std::regex_replace(t, std::regex("[ \\t]+"), " ");
}

std::string Joined(const std::vector<double>& v) {
    std::string s;
    for (const double x : v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.2f", x);
        s += (s.empty() ? "" : " & ") + std::string(buf);
    }
    return s;
}

TEST(Reference, CountsPerTable) {
    const Reference ref = LoadPaperReference();
    // rows, and numbers per row (IoU, mIoU and the 19 classes where printed).
    const std::map<std::string, std::pair<std::size_t, std::size_t>> expected = {
        {"I", {5, 21}}, {"II", {18, 21}}, {"III", {18, 21}}, {"IV", {7, 2}},
        {"V", {7, 2}},  {"VI", {3, 2}},   {"VII", {4, 2}}};
    ASSERT_EQ(ref.tables.size(), expected.size());
    std::size_t total = 0;
    for (const auto& [table, shape] : expected) {
        ASSERT_EQ(ref.tables.count(table), 1u) << table;
        EXPECT_EQ(ref.tables.at(table).size(), shape.first) << table;
        for (const auto& [id, row] : ref.tables.at(table)) {
            EXPECT_EQ(2 + row.classes.size(), shape.second) << table << " " << id;
            total += 2 + row.classes.size();
        }
    }
    EXPECT_EQ(total, 105u + 378u + 378u + 14u + 14u + 6u + 8u);
    EXPECT_EQ(ref.classes.front(), "road");
    EXPECT_EQ(ref.classes.back(), "traffic-sign");
}

TEST(Reference, SampleValuesReadFromTheTex) {
    // Typed from the paper's tables by hand: (table, row, column, value).
    const Reference ref = LoadPaperReference();
    const auto cls = [&](const std::string& name) {
        return static_cast<std::size_t>(std::find(ref.classes.begin(), ref.classes.end(), name) -
                                        ref.classes.begin());
    };
    EXPECT_DOUBLE_EQ(ref.Find("I", "asym-0")->iou, 37.39);
    EXPECT_DOUBLE_EQ(ref.Find("I", "asym-0")->miou, 13.85);
    EXPECT_DOUBLE_EQ(ref.Find("I", "asym-0")->classes[cls("road")], 59.76);
    EXPECT_DOUBLE_EQ(ref.Find("I", "asym-90")->classes[cls("terrain")], 19.78);
    EXPECT_DOUBLE_EQ(ref.Find("II", "asym-50/dpr-occ")->classes[cls("bicyclist")], 6.04);
    EXPECT_DOUBLE_EQ(ref.Find("II", "asym-90/sntd")->iou, 3.48);
    EXPECT_DOUBLE_EQ(ref.Find("II", "asym-90/sntd")->classes[cls("road")], 21.86);
    EXPECT_DOUBLE_EQ(ref.Find("II", "asym-70/anl")->miou, 9.97);
    EXPECT_DOUBLE_EQ(ref.Find("III", "trail-severe/dpr-occ")->classes[cls("truck")], 14.99);
    EXPECT_DOUBLE_EQ(ref.Find("III", "trail-mild/anl")->classes[cls("motorcycle")], 3.69);
    EXPECT_DOUBLE_EQ(ref.Find("IV", "ew-18")->miou, 9.27);
    EXPECT_DOUBLE_EQ(ref.Find("V", "asym-50/fixed-9")->iou, 32.21);
    EXPECT_DOUBLE_EQ(ref.Find("VI", "proto")->iou, 36.24);
    EXPECT_DOUBLE_EQ(ref.Find("VII", "pll")->miou, 11.42);
}

TEST(Reference, EveryPerClassRowAppearsVerbatimInTheTex) {
    const std::string tex = Tex();
    const Reference ref = LoadPaperReference();
    int checked = 0;
    for (const auto& [table, rows] : ref.tables) {
        for (const auto& [id, row] : rows) {
            std::vector<double> v = {row.iou, row.miou};
            v.insert(v.end(), row.classes.begin(), row.classes.end());
            EXPECT_NE(tex.find(Joined(v)), std::string::npos)
                << table << " " << id << ": " << Joined(v);
            ++checked;
        }
    }
    EXPECT_EQ(checked, 62);
}

TEST(Reference, TableRowsAndReferenceRowsAreTheSame) {
    const Reference ref = LoadPaperReference();
    const std::vector<TableSpec> tables = LoadTables();
    ASSERT_EQ(tables.size(), 7u);
    std::size_t rows = 0;
    for (const TableSpec& t : tables) {
        for (const RowSpec& r : t.rows) {
            EXPECT_NE(ref.Find(t.table, r.id), nullptr) << t.table << "/" << r.id;
            ++rows;
        }
        EXPECT_EQ(t.rows.size(), ref.tables.at(t.table).size()) << t.table;
    }
    EXPECT_EQ(rows, 62u);
}

NumbersOf Lookup(const std::map<std::string, std::map<std::string, RowNumbers>>& m) {
    return [&m](const std::string& table, const std::string& row) -> const RowNumbers* {
        const auto t = m.find(table);
        if (t == m.end()) return nullptr;
        const auto r = t->second.find(row);
        return r == t->second.end() ? nullptr : &r->second;
    };
}

TEST(Findings, EveryClaimHoldsOnThePapersNumbers) {
    const auto paper = PaperNumbers(LoadPaperReference());
    const std::vector<Finding> f = CheckFindings(Lookup(paper), Decide::kPoint);
    ASSERT_EQ(f.size(), 15u);
    for (const Finding& x : f) EXPECT_EQ(x.verdict, "holds") << x.claim << ": " << x.evidence;
}

TEST(Findings, AChangedNumberOrAMissingRowChangesTheVerdict) {
    auto paper = PaperNumbers(LoadPaperReference());
    // AGCE's 90 % row better than DPR-Occ's: "best mIoU at 90 %" no longer holds.
    paper["II"]["asym-90/agce"].samples[0].miou = 9.0;
    // SNTD no longer collapses.
    paper["II"]["asym-90/sntd"].samples[0].iou = 30.0;
    paper["VI"].erase("proto");
    const std::vector<Finding> f = CheckFindings(Lookup(paper), Decide::kPoint);
    const auto verdict = [&](const std::string& start) {
        for (const Finding& x : f)
            if (x.claim.rfind(start, 0) == 0) return x.verdict;
        return std::string("absent");
    };
    EXPECT_EQ(verdict("Table II: DPR-Occ has the best mIoU at 90 %"), "does not hold");
    EXPECT_EQ(verdict("Table II: DPR-Occ has the best mIoU at 70 %"), "holds");
    EXPECT_EQ(verdict("Table II: SNTD collapses"), "does not hold");
    EXPECT_EQ(verdict("Table VI:"), "not run");
}

// The paper's numbers as three "seeds" each: the value and the value -+ `spread`, with DPR-Occ
// `shift` above its own numbers at 70 %, paired seed by seed.
std::map<std::string, std::map<std::string, RowNumbers>> Seeded(double spread, double shift) {
    auto paper = PaperNumbers(LoadPaperReference());
    for (auto& [table, rows] : paper)
        for (auto& [id, n] : rows) {
            RowSample x = n.samples[0];
            if (table == "II" && id == "asym-70/dpr-occ") x.miou += shift;
            std::vector<RowSample> s = {x, x, x};
            s[1].miou -= spread;
            s[1].iou -= spread;
            s[2].miou += spread;
            s[2].iou += spread;
            n = Summarize({1, 2, 3}, s, n.has_classes);
        }
    return paper;
}

std::string VerdictOf(const std::vector<Finding>& f, const std::string& start) {
    for (const Finding& x : f)
        if (x.claim.rfind(start, 0) == 0) return x.verdict;
    return "absent";
}

TEST(Findings, OnSeedsAClaimHoldsOnlyWhenEveryIntervalExcludesZero) {
    // The same spread on every row, paired by seed: a difference of two rows is the same on
    // each seed (an interval of no width), the scaled ones vary a little, and the paper's
    // verdicts stand.
    const auto same = Seeded(1.0, 0.0);
    for (const Finding& x : CheckFindings(Lookup(same), Decide::kInterval))
        EXPECT_EQ(x.verdict, "holds") << x.claim << ": " << x.evidence;
    // DPR-Occ at 70 % raised by 3 on seed 1 only: its lead over AGCE and JAL (11.47 vs 10.32)
    // is +4.15 on seed 1 and +1.15 on seeds 2 and 3: mean +2.15, sd sqrt(3), standard error 1,
    // t(0.975, 2) = 4.303, so the interval +2.15 -+ 4.30 contains zero.
    auto one = Seeded(1.0, 0.0);
    RowNumbers& dpr = one["II"]["asym-70/dpr-occ"];
    std::vector<RowSample> s = dpr.samples;
    s[0].miou += 3.0;
    dpr = Summarize({1, 2, 3}, s, true);
    const std::vector<Finding> f = CheckFindings(Lookup(one), Decide::kInterval);
    EXPECT_EQ(VerdictOf(f, "Table II: DPR-Occ has the best mIoU at 70 %"),
              "not resolved at 3 seeds");
    EXPECT_EQ(VerdictOf(f, "Table II: DPR-Occ has the best mIoU at 90 %"), "holds");
    // Seeds a row does not share are left out: with only seed 2 in common, one seed is left.
    auto partial = Seeded(1.0, 0.0);
    RowNumbers& agce = partial["II"]["asym-90/agce"];
    agce = Summarize({2}, {agce.samples[1]}, true);
    EXPECT_EQ(VerdictOf(CheckFindings(Lookup(partial), Decide::kInterval),
                        "Table II: DPR-Occ has the best mIoU at 90 %"),
              "not resolved at 1 seed");
    // A method clearly behind on every seed: does not hold.
    auto behind = Seeded(1.0, -3.0);
    EXPECT_EQ(VerdictOf(CheckFindings(Lookup(behind), Decide::kInterval),
                        "Table II: DPR-Occ has the best mIoU at 70 %"),
              "does not hold");
}

TEST(Findings, ASeedWhoseCleanRowScoresZeroLeavesTheShareClaimUnresolvedAndSaysWhy) {
    // A collapsed clean run (mIoU 0 on seed 1, as a cpu-camera seed gave): the share of its
    // clean value is undefined on that seed, which neither supports nor refutes the claim.
    auto zero = Seeded(1.0, 0.0);
    RowNumbers& clean = zero["I"]["asym-0"];
    std::vector<RowSample> s = clean.samples;
    s[0].miou = 0.0;
    clean = Summarize({1, 2, 3}, s, true);
    const std::string claim = "Table I: semantics degrade before structure";
    for (const Finding& x : CheckFindings(Lookup(zero), Decide::kInterval)) {
        if (x.claim.rfind(claim, 0) != 0) continue;
        EXPECT_EQ(x.verdict, "not resolved at 3 seeds");
        EXPECT_NE(x.evidence.find("IoU share - mIoU share undefined on 1 of 3 seeds (a clean IoU "
                                  "or mIoU of 0 keeps no share)"),
                  std::string::npos)
            << x.evidence;
        EXPECT_EQ(x.evidence.find("inf"), std::string::npos) << x.evidence;
        EXPECT_EQ(x.evidence.find("nan"), std::string::npos) << x.evidence;
    }
    EXPECT_EQ(VerdictOf(CheckFindings(Lookup(Seeded(1.0, 0.0)), Decide::kInterval), claim),
              "holds");
}

TEST(PairedComparisons, AMethodAgainstItselfDiffersByZeroAndTheIntervalContainsZero) {
    const auto seeded = Seeded(1.0, 0.0);
    const RowNumbers& dpr = seeded.at("II").at("asym-70/dpr-occ");
    const Comparison self = Compare("asym-70", "dpr-occ", dpr, "dpr-occ", dpr);
    EXPECT_EQ(self.seeds.size(), 3u);
    EXPECT_EQ(self.miou.difference.mean, 0.0);
    EXPECT_LE(self.miou.difference.Low(), 0.0);
    EXPECT_GE(self.miou.difference.High(), 0.0);
    EXPECT_EQ(self.miou.p, 1.0);
    EXPECT_EQ(self.finding, "not resolved at 3 seeds");
    // Every Table II / III setting: 6 methods against base where Table I has the variant (the
    // three asymmetric rates), and DPR-Occ against 5 baselines everywhere.
    const std::vector<Comparison> all = PairedComparisons(Lookup(seeded));
    EXPECT_EQ(all.size(), 3u * 6u + 6u * 5u);
    // DPR-Occ against SNTD at 70 %: 11.47 - 7.20 on every seed.
    int found = 0;
    for (const Comparison& c : all)
        if (c.setting == "asym-70" && c.a == "dpr-occ" && c.b == "sntd") {
            ++found;
            EXPECT_NEAR(c.miou.difference.mean, 4.27, 1e-9);
            EXPECT_NEAR(c.iou.difference.mean, 35.86 - 19.89, 1e-9);
            EXPECT_EQ(c.finding, "dpr-occ better");
        }
    EXPECT_EQ(found, 1);
}

}  // namespace
}  // namespace occ::bench
