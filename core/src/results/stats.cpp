#include "stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace mrta::stats {
namespace {

// The continued fraction for I_x(a, b) (Numerical Recipes, 3rd ed., eq.
// 6.4.5, `betacf`), by the modified Lentz method; converges fast for
// x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr int kMaxIterations = 1000;
  constexpr double kEpsilon = 1e-16;
  constexpr double kTiny = 1e-300;
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::abs(d) < kTiny) {
    d = kTiny;
  }
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIterations; ++m) {
    const double m2 = 2.0 * m;
    // Even step.
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    d = std::abs(d) < kTiny ? kTiny : d;
    c = 1.0 + aa / c;
    c = std::abs(c) < kTiny ? kTiny : c;
    d = 1.0 / d;
    h *= d * c;
    // Odd step.
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    d = std::abs(d) < kTiny ? kTiny : d;
    c = 1.0 + aa / c;
    c = std::abs(c) < kTiny ? kTiny : c;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEpsilon) {
      break;
    }
  }
  return h;
}

double sum(std::span<const double> values) {
  double total = 0;
  for (const double v : values) {
    total += v;
  }
  return total;
}

double variance(std::span<const double> values, double mean) {
  if (values.size() < 2) {
    return 0;
  }
  double squares = 0;
  for (const double v : values) {
    squares += (v - mean) * (v - mean);
  }
  return squares / static_cast<double>(values.size() - 1);
}

}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (!(a > 0) || !(b > 0) || !(x >= 0 && x <= 1)) {
    throw std::invalid_argument("incomplete_beta: needs a, b > 0 and x in [0, 1]");
  }
  if (x == 0 || x == 1) {
    return x;
  }
  // The prefactor x^a (1-x)^b / B(a, b). std::lgamma is called from one
  // thread only (statistics are computed after the simulations have joined).
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  // Use the fraction where it converges fast, the symmetry
  // I_x(a, b) = 1 - I_{1-x}(b, a) elsewhere.
  if (x < (a + 1.0) / (a + b + 2.0)) {
    return front * beta_continued_fraction(a, b, x) / a;
  }
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

double student_t_cdf(double t, double df) {
  if (!(df > 0)) {
    throw std::invalid_argument("student_t_cdf: needs df > 0");
  }
  const double tail = 0.5 * incomplete_beta(df / 2.0, 0.5, df / (df + t * t));
  return t >= 0 ? 1.0 - tail : tail;
}

double student_t_quantile(double p, double df) {
  if (!(p > 0 && p < 1) || !(df > 0)) {
    throw std::invalid_argument("student_t_quantile: needs p in (0, 1) and df > 0");
  }
  if (p < 0.5) {
    return -student_t_quantile(1.0 - p, df);
  }
  if (p == 0.5) {
    return 0;
  }
  // The upper tail 1 - p, computed from the tail directly (no cancellation
  // near p = 1): tail(t) = I_{df/(df+t^2)}(df/2, 1/2) / 2, decreasing in t.
  const double target = 1.0 - p;
  const auto tail = [df](double t) {
    return 0.5 * incomplete_beta(df / 2.0, 0.5, df / (df + t * t));
  };
  double low = 0;
  double high = 1;
  while (tail(high) > target) {
    low = high;
    high *= 2;
    if (!std::isfinite(high)) {
      return std::numeric_limits<double>::infinity();
    }
  }
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (low + high);
    if (mid <= low || mid >= high) {
      break;
    }
    if (tail(mid) > target) {
      low = mid;
    } else {
      high = mid;
    }
  }
  return 0.5 * (low + high);
}

Estimate estimate(std::span<const double> values) {
  if (values.empty()) {
    throw std::invalid_argument("estimate: no values");
  }
  Estimate out;
  out.n = values.size();
  const auto n = static_cast<double>(values.size());
  out.mean = sum(values) / n;
  out.sd = std::sqrt(variance(values, out.mean));
  out.ci95_low = out.mean;
  out.ci95_high = out.mean;
  if (values.size() >= 2 && out.sd > 0) {
    const double half = student_t_quantile(0.975, n - 1.0) * out.sd / std::sqrt(n);
    out.ci95_low = out.mean - half;
    out.ci95_high = out.mean + half;
  }
  return out;
}

Interval welch_interval95(std::span<const double> a, std::span<const double> b) {
  if (a.empty() || b.empty()) {
    throw std::invalid_argument("welch_interval95: a sample is empty");
  }
  const auto na = static_cast<double>(a.size());
  const auto nb = static_cast<double>(b.size());
  const double mean_a = sum(a) / na;
  const double mean_b = sum(b) / nb;
  const double diff = mean_a - mean_b;
  // Squared standard errors of each mean.
  const double sa = variance(a, mean_a) / na;
  const double sb = variance(b, mean_b) / nb;
  const double se2 = sa + sb;
  if (!(se2 > 0)) {
    return {diff, diff};
  }
  // Welch-Satterthwaite; a sample of size 1 has no variance and adds nothing
  // to the denominator (its term is 0).
  double denominator = 0;
  if (a.size() > 1) {
    denominator += sa * sa / (na - 1.0);
  }
  if (b.size() > 1) {
    denominator += sb * sb / (nb - 1.0);
  }
  const double df = se2 * se2 / denominator;
  const double half = student_t_quantile(0.975, df) * std::sqrt(se2);
  return {diff - half, diff + half};
}

Paired compare_paired(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.empty()) {
    throw std::invalid_argument("compare_paired: needs two non-empty samples of equal size");
  }
  std::vector<double> differences(a.size());
  std::transform(a.begin(), a.end(), b.begin(), differences.begin(),
                 [](double x, double y) { return x - y; });
  Paired out;
  out.difference = estimate(differences);
  out.welch = welch_interval95(a, b);
  return out;
}

}  // namespace mrta::stats
