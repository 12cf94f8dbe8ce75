// Student's t and the intervals built on it, against printed tables (Student's t quantiles as in
// any statistics textbook's table, e.g. NIST/SEMATECH e-Handbook 1.3.6.7.2) and sums done by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "Stats.hpp"

namespace occ::bench {
namespace {

TEST(StudentT, QuantilesMatchThePrintedTable) {
    // t_{0.975, df}: df 1, 2, 3, 4, 5, 10, 30, 100.
    const std::vector<std::pair<double, double>> t975 = {{1, 12.706}, {2, 4.303},  {3, 3.182},
                                                         {4, 2.776},  {5, 2.571},  {10, 2.228},
                                                         {30, 2.042}, {100, 1.984}};
    for (const auto& [df, t] : t975) EXPECT_NEAR(StudentTQuantile(0.975, df), t, 5e-4) << df;
    // t_{0.95, df} and t_{0.995, df}.
    EXPECT_NEAR(StudentTQuantile(0.95, 2), 2.920, 5e-4);
    EXPECT_NEAR(StudentTQuantile(0.95, 9), 1.833, 5e-4);
    EXPECT_NEAR(StudentTQuantile(0.995, 4), 4.604, 5e-4);
    EXPECT_NEAR(StudentTQuantile(0.025, 4), -2.776, 5e-4);
    // The Cauchy distribution (df 1) in closed form: F(t) = 1/2 + atan(t) / pi.
    for (const double t : {-3.0, -0.5, 0.0, 0.7, 2.0, 40.0})
        EXPECT_NEAR(StudentTCdf(t, 1), 0.5 + std::atan(t) / M_PI, 1e-12) << t;
    // df 2 in closed form: F(t) = 1/2 + t / (2 sqrt(2 + t^2)).
    for (const double t : {-4.0, -1.0, 0.3, 1.5, 9.0})
        EXPECT_NEAR(StudentTCdf(t, 2), 0.5 + t / (2 * std::sqrt(2 + t * t)), 1e-12) << t;
}

TEST(MeanInterval, IsTheTIntervalOverTheValues) {
    // 10, 12, 14: mean 12, sd 2, half-width 4.303 * 2 / sqrt(3).
    const Interval i = MeanInterval({10, 12, 14});
    EXPECT_EQ(i.n, 3);
    EXPECT_DOUBLE_EQ(i.mean, 12.0);
    EXPECT_NEAR(i.sd, 2.0, 1e-12);
    EXPECT_NEAR(i.half_width, 4.302653 * 2 / std::sqrt(3.0), 1e-5);
    EXPECT_TRUE(i.has_interval);
    EXPECT_EQ(MeanPm(i), "12.00 ± 4.97");
    const Interval one = MeanInterval({7.5});
    EXPECT_FALSE(one.has_interval);
    EXPECT_EQ(MeanPm(one), "7.50");
    // Overlap: [7.03, 16.97] and [17, 19] do not overlap; [7.03, 16.97] and [16, 18] do.
    Interval a = MeanInterval({17, 19, 18});
    a.half_width = 1.0;
    EXPECT_FALSE(i.Overlaps(a));
    a.mean = 17.0;
    EXPECT_TRUE(i.Overlaps(a));
}

TEST(PairedT, StatisticAndPValueByHand) {
    // Differences 1, 2, 3: mean 2, sd 1, t = 2 / (1 / sqrt 3) = 3.4641; df 2:
    // p = 2 (1 - F(3.4641)) = 1 - t / sqrt(2 + t^2) = 1 - 3.4641 / 3.7417 = 0.074180.
    const PairedTest t = PairedT({11, 12, 13}, {10, 10, 10});
    EXPECT_NEAR(t.difference.mean, 2.0, 1e-12);
    EXPECT_NEAR(t.t, 2 * std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(t.p, 1 - std::sqrt(12.0) / std::sqrt(14.0), 1e-10);
    // Identical sides: difference zero, p = 1, the interval is [0, 0].
    const PairedTest same = PairedT({1, 5, 9}, {1, 5, 9});
    EXPECT_EQ(same.difference.mean, 0.0);
    EXPECT_EQ(same.p, 1.0);
    EXPECT_EQ(same.difference.half_width, 0.0);
    // Unequal lengths are refused.
    EXPECT_THROW(PairedT({1, 2}, {1}), std::exception);
}

}  // namespace
}  // namespace occ::bench
