#include "Stats.hpp"

#include <cmath>
#include <limits>

#include "Util.hpp"
#include "occ/core/Error.hpp"

namespace occ::bench {

namespace {

// The continued fraction of the incomplete beta function (modified Lentz), for
// x < (a + 1) / (a + b + 2), where it converges quickly.
double BetaFraction(double a, double b, double x) {
    constexpr double kTiny = 1e-300, kEps = 1e-15;
    double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
    if (std::fabs(d) < kTiny) d = kTiny;
    d = 1.0 / d;
    double h = d;
    for (int m = 1; m <= 500; ++m) {
        const double m2 = 2.0 * m;
        // Even step.
        double num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
        d = 1.0 + num * d;
        c = 1.0 + num / c;
        if (std::fabs(d) < kTiny) d = kTiny;
        if (std::fabs(c) < kTiny) c = kTiny;
        d = 1.0 / d;
        h *= d * c;
        // Odd step.
        num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
        d = 1.0 + num * d;
        c = 1.0 + num / c;
        if (std::fabs(d) < kTiny) d = kTiny;
        if (std::fabs(c) < kTiny) c = kTiny;
        d = 1.0 / d;
        const double step = d * c;
        h *= step;
        if (std::fabs(step - 1.0) < kEps) break;
    }
    return h;
}

// The regularised incomplete beta function I_x(a, b).
double RegularizedBeta(double x, double a, double b) {
    if (x <= 0.0) return 0.0;
    if (x >= 1.0) return 1.0;
    const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                  a * std::log(x) + b * std::log1p(-x));
    if (x < (a + 1.0) / (a + b + 2.0)) return front * BetaFraction(a, b, x) / a;
    return 1.0 - front * BetaFraction(b, a, 1.0 - x) / b;
}

}  // namespace

double StudentTCdf(double t, double df) {
    if (!(df > 0)) Fail("Student's t: degrees of freedom must be positive, got ", df);
    if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
    const double tail = 0.5 * RegularizedBeta(df / (df + t * t), df / 2.0, 0.5);
    return t > 0 ? 1.0 - tail : tail;
}

double StudentTQuantile(double p, double df) {
    if (!(p > 0 && p < 1)) Fail("Student's t quantile: p must be in (0, 1), got ", p);
    if (p == 0.5) return 0.0;
    if (p < 0.5) return -StudentTQuantile(1.0 - p, df);
    double lo = 0.0, hi = 1.0;
    while (StudentTCdf(hi, df) < p) {
        lo = hi;
        hi *= 2.0;
        if (hi > 1e12) return hi;
    }
    for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (StudentTCdf(mid, df) < p ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

bool Interval::Overlaps(const Interval& o) const {
    if (!has_interval || !o.has_interval) return mean == o.mean;
    return Low() <= o.High() && o.Low() <= High();
}

Interval MeanInterval(const std::vector<double>& values) {
    Interval r;
    r.n = static_cast<int>(values.size());
    if (r.n == 0) {
        r.mean = std::numeric_limits<double>::quiet_NaN();
        r.half_width = r.sd = r.mean;
        return r;
    }
    double sum = 0;
    for (const double v : values) sum += v;
    r.mean = sum / r.n;
    if (r.n < 2) {
        r.sd = r.half_width = std::numeric_limits<double>::quiet_NaN();
        return r;
    }
    double ss = 0;
    for (const double v : values) ss += (v - r.mean) * (v - r.mean);
    r.sd = std::sqrt(ss / (r.n - 1));
    const double t = StudentTQuantile(0.5 + kConfidence / 2.0, r.n - 1.0);
    r.half_width = t * r.sd / std::sqrt(static_cast<double>(r.n));
    r.has_interval = true;
    return r;
}

PairedTest PairedT(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size())
        Fail("paired test: ", a.size(), " values against ", b.size(), " (the same seeds needed)");
    std::vector<double> d(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
    PairedTest r;
    r.difference = MeanInterval(d);
    if (!r.difference.has_interval) {
        r.t = std::numeric_limits<double>::quiet_NaN();
        r.p = std::numeric_limits<double>::quiet_NaN();
        return r;
    }
    const double se = r.difference.sd / std::sqrt(static_cast<double>(r.difference.n));
    if (se == 0) {
        r.t = r.difference.mean == 0 ? 0.0 : std::copysign(INFINITY, r.difference.mean);
        r.p = r.difference.mean == 0 ? 1.0 : 0.0;
        return r;
    }
    r.t = r.difference.mean / se;
    r.p = 2.0 * StudentTCdf(-std::fabs(r.t), r.difference.n - 1.0);
    return r;
}

std::string MeanPm(const Interval& i) {
    if (!i.has_interval) return Fixed2(i.mean);
    return Fixed2(i.mean) + " ± " + Fixed2(i.half_width);
}

}  // namespace occ::bench
