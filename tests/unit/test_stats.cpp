// Statistics over replications (core/src/results/stats.hpp): Student-t quantiles,
// mean / sd / 95% interval, paired differences against Welch's interval.
// Every expected value is worked out in the comments.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "stats.hpp"

using namespace mrta::stats;

namespace {
// Rounded to the 3 decimals of a printed table.
double table(double p, double df) {
  return std::round(student_t_quantile(p, df) * 1000) / 1000;
}
}  // namespace

TEST_CASE("stats: Student t quantiles match the printed tables") {
  // Two-sided 95% critical values t(0.975, df), as printed (3 decimals) in
  // every table, e.g. NIST/SEMATECH e-Handbook, section 1.3.6.7.2.
  CHECK(table(0.975, 1) == doctest::Approx(12.706).epsilon(1e-12));
  CHECK(table(0.975, 2) == doctest::Approx(4.303).epsilon(1e-12));
  CHECK(table(0.975, 10) == doctest::Approx(2.228).epsilon(1e-12));
  CHECK(table(0.975, 30) == doctest::Approx(2.042).epsilon(1e-12));
  CHECK(table(0.975, 100) == doctest::Approx(1.984).epsilon(1e-12));
  // To more digits (df 1 is the Cauchy distribution: tan(0.475 pi)
  // = 12.7062047362; df 2 has the closed form t = (2p - 1) sqrt(2 / (1 - (2p - 1)^2))
  // = 0.95 * sqrt(2 / 0.0975) = 4.3026527297).
  CHECK(student_t_quantile(0.975, 1) ==
        doctest::Approx(std::tan(0.475 * 3.14159265358979323846)).epsilon(1e-9));
  CHECK(student_t_quantile(0.975, 2) ==
        doctest::Approx(0.95 * std::sqrt(2 / 0.0975)).epsilon(1e-9));
  CHECK(student_t_quantile(0.975, 4) == doctest::Approx(2.7764451052).epsilon(1e-9));
  // Other levels: t(0.995, 5) = 4.032, t(0.95, 20) = 1.725; a large df
  // approaches the normal quantile z(0.975) = 1.959964.
  CHECK(table(0.995, 5) == doctest::Approx(4.032).epsilon(1e-12));
  CHECK(table(0.95, 20) == doctest::Approx(1.725).epsilon(1e-12));
  CHECK(student_t_quantile(0.975, 1e7) == doctest::Approx(1.959964).epsilon(1e-6));
  // Symmetry and the median.
  CHECK(student_t_quantile(0.025, 4) == doctest::Approx(-2.7764451052).epsilon(1e-9));
  CHECK(student_t_quantile(0.5, 3) == 0.0);
  // The quantile inverts the distribution function, fractional df included.
  for (const double df : {1.0, 2.5, 7.88, 29.0, 250.0}) {
    for (const double p : {0.6, 0.9, 0.975, 0.999}) {
      CHECK(student_t_cdf(student_t_quantile(p, df), df) == doctest::Approx(p).epsilon(1e-10));
    }
  }
  CHECK_THROWS_AS(student_t_quantile(1.0, 3), std::invalid_argument);
  CHECK_THROWS_AS(student_t_quantile(0.9, 0), std::invalid_argument);
}

TEST_CASE("stats: incomplete beta at values with closed forms") {
  // I_x(1, 1) = x; I_x(a, 1) = x^a; I_x(1, b) = 1 - (1 - x)^b.
  CHECK(incomplete_beta(1, 1, 0.3) == doctest::Approx(0.3).epsilon(1e-12));
  CHECK(incomplete_beta(3, 1, 0.5) == doctest::Approx(0.125).epsilon(1e-12));
  CHECK(incomplete_beta(1, 4, 0.5) == doctest::Approx(1 - 0.0625).epsilon(1e-12));
  CHECK(incomplete_beta(2, 5, 0) == 0.0);
  CHECK(incomplete_beta(2, 5, 1) == 1.0);
}

TEST_CASE("stats: mean, sd and the 95% interval of {1, 2, 3, 4, 5}") {
  // mean = 15 / 5 = 3; squared deviations 4 + 1 + 0 + 1 + 4 = 10;
  // sd = sqrt(10 / 4) = sqrt(2.5) = 1.5811388;
  // half width = t(0.975, 4) * sd / sqrt(5) = 2.7764451 * 0.7071068 = 1.9632432.
  const std::vector<double> data{1, 2, 3, 4, 5};
  const Estimate e = estimate(data);
  CHECK(e.n == 5);
  CHECK(e.mean == doctest::Approx(3.0));
  CHECK(e.sd == doctest::Approx(1.5811388).epsilon(1e-7));
  CHECK(e.ci95_low == doctest::Approx(3 - 1.9632432).epsilon(1e-7));
  CHECK(e.ci95_high == doctest::Approx(3 + 1.9632432).epsilon(1e-7));
}

TEST_CASE("stats: one replication has sd 0 and the interval is the mean") {
  const std::vector<double> one{42.5};
  const Estimate e = estimate(one);
  CHECK(e.n == 1);
  CHECK(e.mean == 42.5);
  CHECK(e.sd == 0.0);
  CHECK(e.ci95_low == 42.5);
  CHECK(e.ci95_high == 42.5);
  // Identical values: no spread, the interval collapses as well.
  const std::vector<double> same{7, 7, 7};
  CHECK(estimate(same).sd == 0.0);
  CHECK(estimate(same).ci95_low == 7.0);
  CHECK(estimate(same).ci95_high == 7.0);
  CHECK_THROWS_AS(estimate(std::vector<double>{}), std::invalid_argument);
}

TEST_CASE("stats: pairing tightens the interval of a common-random-numbers comparison") {
  // Two allocators on the same five replications: b tracks a closely, the
  // replications themselves vary a lot.
  const std::vector<double> a{10, 12, 14, 16, 18};
  const std::vector<double> b{9, 11.5, 12.5, 15, 16};
  const Paired p = compare_paired(a, b);
  // Paired: differences {1, 0.5, 1.5, 1, 2}, mean 6 / 5 = 1.2; squared
  // deviations 0.04 + 0.49 + 0.09 + 0.04 + 0.64 = 1.3, sd = sqrt(1.3 / 4)
  // = 0.5700877; half width 2.7764451 * 0.5700877 / sqrt(5) = 0.7078574, so
  // 1.2 -/+ 0.7078574 = [0.4921426, 1.9078574].
  CHECK(p.difference.n == 5);
  CHECK(p.difference.mean == doctest::Approx(1.2));
  CHECK(p.difference.sd == doctest::Approx(0.5700877).epsilon(1e-7));
  CHECK(p.difference.ci95_low == doctest::Approx(0.4921426).epsilon(1e-7));
  CHECK(p.difference.ci95_high == doctest::Approx(1.9078574).epsilon(1e-7));
  // Welch: mean a = 14, var a = (16 + 4 + 0 + 4 + 16) / 4 = 10; mean b = 12.8,
  // var b = (14.44 + 1.69 + 0.09 + 4.84 + 10.24) / 4 = 7.825. Squared standard
  // errors 10 / 5 = 2 and 7.825 / 5 = 1.565, se = sqrt(3.565) = 1.8881208;
  // df = 3.565^2 / (2^2 / 4 + 1.565^2 / 4) = 12.709225 / 1.6123063 = 7.8826371;
  // t(0.975, 7.8826371) = 2.3119941 (by numeric integration of the density);
  // half width 2.3119941 * 1.8881208 = 4.3653240, so 1.2 -/+ 4.3653240
  // = [-3.1653240, 5.5653240].
  CHECK(p.welch.low == doctest::Approx(-3.1653240).epsilon(1e-7));
  CHECK(p.welch.high == doctest::Approx(5.5653240).epsilon(1e-7));
  // The paired interval is six times narrower and excludes 0; Welch's does not.
  CHECK((p.welch.high - p.welch.low) > 6 * (p.difference.ci95_high - p.difference.ci95_low));
  CHECK(p.difference.ci95_low > 0);
  CHECK(p.welch.low < 0);
}

TEST_CASE("stats: paired comparison edge cases") {
  // One replication: the difference itself, for both intervals.
  const Paired one = compare_paired(std::vector<double>{5}, std::vector<double>{3});
  CHECK(one.difference.mean == 2.0);
  CHECK(one.difference.sd == 0.0);
  CHECK(one.difference.ci95_low == 2.0);
  CHECK(one.welch.low == 2.0);
  CHECK(one.welch.high == 2.0);
  // Only one sample varies: Welch's df is that sample's n - 1. a = {1, 3}
  // (var 2, se^2 = 1), b = {0, 0}: df = 1^2 / (1^2 / 1) = 1, interval
  // 2 -/+ 12.7062047 * 1.
  const Interval w = welch_interval95(std::vector<double>{1, 3}, std::vector<double>{0, 0});
  CHECK(w.low == doctest::Approx(2 - 12.7062047).epsilon(1e-7));
  CHECK(w.high == doctest::Approx(2 + 12.7062047).epsilon(1e-7));
  CHECK_THROWS_AS(compare_paired(std::vector<double>{1, 2}, std::vector<double>{1}),
                  std::invalid_argument);
}
