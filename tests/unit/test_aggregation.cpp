// The one aggregation over replications (mrta/results.hpp, implemented in
// core/src/results/aggregation.cpp): which runs make each estimate and
// paired difference, and the statistics themselves on hand-worked numbers.
#include <doctest/doctest.h>

#include <mrta/error.hpp>
#include <mrta/results.hpp>

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace {

const std::size_t kCompleted = mrta::metric_index("completed_window").value();
const std::size_t kDecision = mrta::metric_index("decision_mean_us").value();

// A run with the given window completions and, when timed, decision time.
mrta::RunValues run(double completed, std::optional<double> decision_us = std::nullopt) {
  mrta::RunValues values;
  values.values.assign(mrta::summary_metrics().size(), 0.0);
  values.values[kCompleted] = completed;
  values.timed = decision_us.has_value();
  if (decision_us) {
    values.values[kDecision] = *decision_us;
  }
  return values;
}

// t(0.975, 2) = 0.95 * sqrt(2 / 0.0975) (closed form for df 2).
const double kT2 = 4.302652729749464;

}  // namespace

TEST_CASE("aggregation: the metric list and metric_index agree") {
  const auto& metrics = mrta::summary_metrics();
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    CHECK(mrta::metric_index(metrics[k].name) == k);
  }
  CHECK_FALSE(mrta::metric_index("no_such_metric").has_value());
  CHECK(metrics[kDecision].timing);
  CHECK_FALSE(metrics[kCompleted].timing);
  CHECK(mrta::metric_values(mrta::Summary{}).size() == metrics.size());
}

TEST_CASE("aggregation: estimate of {1, 2, 3} worked by hand") {
  // mean 2; squared deviations 1 + 0 + 1 = 2, sd = sqrt(2 / 2) = 1;
  // half width t(0.975, 2) * 1 / sqrt(3) = 4.3026527 / 1.7320508 = 2.4841377.
  const std::vector<double> data{1, 2, 3};
  const mrta::Estimate e = mrta::estimate(data);
  CHECK(e.n == 3);
  CHECK(e.mean == doctest::Approx(2.0));
  CHECK(e.sd == doctest::Approx(1.0));
  CHECK(e.ci95_low == doctest::Approx(2 - kT2 / std::sqrt(3.0)).epsilon(1e-9));
  CHECK(e.ci95_high == doctest::Approx(2 + 2.484137711750331).epsilon(1e-9));
  // One value: no spread, the interval is the mean.
  const mrta::Estimate one = mrta::estimate(std::vector<double>{7.5});
  CHECK(one.n == 1);
  CHECK(one.sd == 0.0);
  CHECK(one.ci95_low == 7.5);
  CHECK(one.ci95_high == 7.5);
}

TEST_CASE("aggregation: paired_difference worked by hand") {
  // a = {3, 5, 7}, b = {4, 0, 2}: differences {-1, 5, 5}, mean 3, squared
  // deviations 16 + 4 + 4 = 24, sd = sqrt(12) = 3.4641016; half width
  // t(0.975, 2) * sqrt(12) / sqrt(3) = 2 * 4.3026527 = 8.6053055.
  // Welch: both variances 4, so se^2 = 4/3 + 4/3 = 8/3 and df =
  // (8/3)^2 / ((4/3)^2 / 2 + (4/3)^2 / 2) = 4; t(0.975, 4) = 2.7764451052,
  // half width 2.7764451052 * sqrt(8/3) = 4.5339159; mean(a) - mean(b) = 3.
  const std::vector<double> a{3, 5, 7};
  const std::vector<double> b{4, 0, 2};
  const mrta::PairedDifference p = mrta::paired_difference(a, b);
  CHECK(p.difference.n == 3);
  CHECK(p.difference.mean == doctest::Approx(3.0));
  CHECK(p.difference.sd == doctest::Approx(std::sqrt(12.0)).epsilon(1e-12));
  CHECK(p.difference.ci95_low == doctest::Approx(3 - 2 * kT2).epsilon(1e-9));
  CHECK(p.difference.ci95_high == doctest::Approx(3 + 8.605305459498927).epsilon(1e-9));
  CHECK(p.welch_ci95_low == doctest::Approx(3 - 4.533915871058642).epsilon(1e-9));
  CHECK(p.welch_ci95_high == doctest::Approx(3 + 4.533915871058642).epsilon(1e-9));
}

TEST_CASE("aggregation: bad samples are an mrta::Error of bad input") {
  const std::vector<double> none;
  const std::vector<double> two{1, 2};
  const std::vector<double> three{1, 2, 3};
  for (const auto& call : std::vector<std::function<void()>>{
           [&] { (void)mrta::estimate(none); },
           [&] { (void)mrta::paired_difference(none, none); },
           [&] { (void)mrta::paired_difference(two, three); },
       }) {
    try {
      call();
      FAIL("no exception");
    } catch (const mrta::Error& error) {
      CHECK(error.code() == mrta::ErrorCode::BadInput);
    }
  }
}

TEST_CASE("aggregation: which runs each estimate and paired difference is made of") {
  // Three replications of four allocators; w failed everywhere, y failed in
  // replication 1, and a run without a decision time was not timed.
  const mrta::RunValues x0 = run(1, 10), x1 = run(2, 12), x2 = run(3);
  const mrta::RunValues y0 = run(4, 20), y2 = run(6, 22);
  const mrta::RunValues z0 = run(7), z1 = run(8, 30), z2 = run(9, 31);
  const std::vector<std::string> names{"x", "y", "z", "w"};
  const std::vector<std::vector<const mrta::RunValues*>> runs = {
      {&x0, &y0, &z0, nullptr},
      {&x1, nullptr, &z1, nullptr},
      {&x2, &y2, &z2, nullptr},
  };
  const mrta::Aggregates agg = mrta::aggregate(names, runs);
  CHECK(agg.allocators == names);
  REQUIRE(agg.estimates.size() == 4);

  // x: every run counts for completions ({1, 2, 3}: the estimate above);
  // the untimed replication 2 is left out of the decision time only.
  const auto& x_completed = agg.estimates[0][kCompleted];
  REQUIRE(x_completed);
  CHECK(x_completed->n == 3);
  CHECK(x_completed->mean == doctest::Approx(2.0));
  CHECK(x_completed->sd == doctest::Approx(1.0));
  CHECK(x_completed->ci95_high == doctest::Approx(2 + kT2 / std::sqrt(3.0)).epsilon(1e-9));
  const auto& x_decision = agg.estimates[0][kDecision];
  REQUIRE(x_decision);
  CHECK(x_decision->n == 2);
  CHECK(x_decision->mean == doctest::Approx(11.0));
  // y: the failed replication 1 is skipped for every metric.
  REQUIRE(agg.estimates[1][kCompleted]);
  CHECK(agg.estimates[1][kCompleted]->n == 2);
  CHECK(agg.estimates[1][kCompleted]->mean == doctest::Approx(5.0));
  REQUIRE(agg.estimates[1][kDecision]);
  CHECK(agg.estimates[1][kDecision]->n == 2);
  CHECK(agg.estimates[1][kDecision]->mean == doctest::Approx(21.0));
  // z: untimed in replication 0.
  REQUIRE(agg.estimates[2][kDecision]);
  CHECK(agg.estimates[2][kDecision]->n == 2);
  CHECK(agg.estimates[2][kDecision]->mean == doctest::Approx(30.5));
  // w: no run finished, no estimate of anything.
  for (const auto& e : agg.estimates[3]) {
    CHECK_FALSE(e.has_value());
  }

  // Every unordered pair a < b, a-major in list order.
  REQUIRE(agg.pairs.size() == 6);
  const std::vector<std::pair<std::size_t, std::size_t>> order = {{0, 1}, {0, 2}, {0, 3},
                                                                  {1, 2}, {1, 3}, {2, 3}};
  for (std::size_t i = 0; i < order.size(); ++i) {
    CHECK(agg.pairs[i].a == order[i].first);
    CHECK(agg.pairs[i].b == order[i].second);
  }
  // x - y: replications 0 and 2 (y failed in 1): {1 - 4, 3 - 6}; the
  // decision time only in 0 (x untimed in 2): 10 - 20.
  const auto& xy = agg.pairs[0].differences;
  REQUIRE(xy[kCompleted]);
  CHECK(xy[kCompleted]->difference.n == 2);
  CHECK(xy[kCompleted]->difference.mean == doctest::Approx(-3.0));
  CHECK(xy[kCompleted]->difference.sd == 0.0);
  REQUIRE(xy[kDecision]);
  CHECK(xy[kDecision]->difference.n == 1);
  CHECK(xy[kDecision]->difference.mean == doctest::Approx(-10.0));
  // x - z: all three for completions ({-6, -6, -6}), the decision time
  // only in replication 1 (z untimed in 0, x in 2): 12 - 30.
  const auto& xz = agg.pairs[1].differences;
  REQUIRE(xz[kCompleted]);
  CHECK(xz[kCompleted]->difference.n == 3);
  CHECK(xz[kCompleted]->difference.mean == doctest::Approx(-6.0));
  REQUIRE(xz[kDecision]);
  CHECK(xz[kDecision]->difference.n == 1);
  CHECK(xz[kDecision]->difference.mean == doctest::Approx(-18.0));
  // y - z: replications 0 and 2; decision time only in 2: 22 - 31.
  const auto& yz = agg.pairs[3].differences;
  REQUIRE(yz[kCompleted]);
  CHECK(yz[kCompleted]->difference.n == 2);
  REQUIRE(yz[kDecision]);
  CHECK(yz[kDecision]->difference.n == 1);
  CHECK(yz[kDecision]->difference.mean == doctest::Approx(-9.0));
  // Any pair with w: it never finished, so no difference.
  for (const std::size_t i : {2, 4, 5}) {
    for (const auto& d : agg.pairs[i].differences) {
      CHECK_FALSE(d.has_value());
    }
  }
}

TEST_CASE("aggregation: no replications, or one allocator") {
  const mrta::Aggregates none = mrta::aggregate({"x", "y"}, {});
  REQUIRE(none.estimates.size() == 2);
  CHECK_FALSE(none.estimates[0][kCompleted].has_value());
  REQUIRE(none.pairs.size() == 1);
  CHECK_FALSE(none.pairs[0].differences[kCompleted].has_value());
  const mrta::RunValues only = run(5);
  const mrta::Aggregates single = mrta::aggregate({"x"}, {{&only}});
  CHECK(single.pairs.empty());
  REQUIRE(single.estimates[0][kCompleted]);
  CHECK(single.estimates[0][kCompleted]->mean == 5.0);
  // A replication with the wrong number of runs is refused.
  CHECK_THROWS_AS((void)mrta::aggregate({"x", "y"}, {{&only}}), mrta::Error);
}
