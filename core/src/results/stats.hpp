// Statistics over independent replications: mean, sample standard deviation,
// Student-t confidence intervals, paired differences (common random numbers)
// and Welch's unpaired interval for comparison.
#ifndef MRTA_STATS_HPP
#define MRTA_STATS_HPP

#include <cstddef>
#include <span>

#include <mrta/results.hpp>

namespace mrta::stats {

// Regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1],
// by the continued fraction of Numerical Recipes (Press et al., 3rd ed.,
// section 6.4) evaluated with the modified Lentz method.
double incomplete_beta(double a, double b, double x);

// P(T <= t) for Student's t with `df` > 0 degrees of freedom (df need not be
// an integer): 1 - I_{df/(df+t^2)}(df/2, 1/2) / 2 for t >= 0, by symmetry
// below 0.
double student_t_cdf(double t, double df);

// The p-quantile of Student's t, p in (0, 1), df > 0: the numeric inverse of
// student_t_cdf by bisection (bracket doubled until it holds the root, then
// halved until the bracket no longer shrinks), so it is accurate to the
// precision of incomplete_beta for any df, including Welch's fractional one.
double student_t_quantile(double p, double df);

// Mean, sample standard deviation (divisor n - 1) and the two-sided 95%
// interval mean -/+ t(0.975, n - 1) * sd / sqrt(n). With n = 1 there is no
// spread to estimate: sd is 0 and the interval is the mean itself. The
// public type (mrta/results.hpp), so results need no conversion.
using Estimate = ::mrta::Estimate;

// REQUIRES: !values.empty() (throws std::invalid_argument otherwise).
Estimate estimate(std::span<const double> values);

// Welch's two-sided 95% interval for mean(a) - mean(b) from independent
// samples: standard error sqrt(va/na + vb/nb), degrees of freedom by
// Welch-Satterthwaite. When both standard errors are 0 (e.g. na = nb = 1)
// the interval is the difference of the means.
struct Interval {
  double low = 0;
  double high = 0;
};
// REQUIRES: both non-empty (throws std::invalid_argument otherwise).
Interval welch_interval95(std::span<const double> a, std::span<const double> b);

// A paired comparison of a and b measured on the same replications:
// `difference` estimates a[i] - b[i]; `welch` is the unpaired interval of the
// same samples, to show how much pairing (common random numbers) tightens it.
struct Paired {
  Estimate difference;
  Interval welch;
};
// REQUIRES: a.size() == b.size() > 0 (throws std::invalid_argument otherwise).
Paired compare_paired(std::span<const double> a, std::span<const double> b);

}  // namespace mrta::stats

#endif  // MRTA_STATS_HPP
