#pragma once

// The statistics of the report and the leaderboard (docs/benchmark.md "Seeds and intervals"):
// a mean over seeds with Student's t-interval, and the paired t-test of two methods run on the
// same seeds. Student's t distribution is computed here (the regularised incomplete beta
// function), so no statistics library is needed.
#include <string>
#include <vector>

namespace occ::bench {

/// The confidence level of every interval the runner prints.
constexpr double kConfidence = 0.95;

/// P(T <= t) for Student's t with `df` degrees of freedom (df > 0).
double StudentTCdf(double t, double df);
/// The t with P(T <= t) = p, for 0 < p < 1.
double StudentTQuantile(double p, double df);

/// A mean over n values with its two-sided t-interval at kConfidence (n - 1 degrees of freedom).
/// With n = 1 the interval is undefined (half_width NaN, has_interval false).
struct Interval {
    int n = 0;
    double mean = 0.0;
    double sd = 0.0;          ///< sample standard deviation (n - 1 in the denominator)
    double half_width = 0.0;  ///< t_{(1+c)/2, n-1} * sd / sqrt(n)
    bool has_interval = false;
    double Low() const { return mean - half_width; }
    double High() const { return mean + half_width; }
    bool Overlaps(const Interval& o) const;
};

Interval MeanInterval(const std::vector<double>& values);

/// The paired t-test of differences d_i = a_i - b_i (the same seed on both sides): the mean
/// difference with its t-interval, the t statistic and the two-sided p-value.
struct PairedTest {
    Interval difference;
    double t = 0.0;
    double p = 1.0;  ///< two-sided; 1 when the differences are all equal to zero, 0 when they are
                     ///< equal and non-zero
};

PairedTest PairedT(const std::vector<double>& a, const std::vector<double>& b);

/// "12.34 ± 0.56" (the interval's half-width), or "12.34" with one value.
std::string MeanPm(const Interval& i);

}  // namespace occ::bench
