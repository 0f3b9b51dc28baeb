// The histogram of decision times (decision_times.hpp): exact below 128 ns,
// within 0.4 % above, and the same nearest-rank p99 as a sort of the times.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "decision_times.hpp"
#include "tick_clock.hpp"

using mrta::DecisionTimes;

namespace {

double exact_p99_us(std::vector<std::uint64_t> ns) {
  std::sort(ns.begin(), ns.end());
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(ns.size())));
  return static_cast<double>(ns[rank - 1]) / 1e3;
}

}  // namespace

TEST_CASE("decision times: buckets cover every value, in order, each within 0.4 %") {
  std::size_t last = 0;
  for (std::uint64_t v = 0; v < 70'000; ++v) {
    const std::size_t i = DecisionTimes::index_of(v);
    REQUIRE(i >= last);  // monotone
    last = i;
    const double mid = DecisionTimes::midpoint_ns(i);
    if (v < 128) {
      REQUIRE(mid == static_cast<double>(v));
    } else {
      REQUIRE(std::abs(mid - static_cast<double>(v)) <= 0.004 * static_cast<double>(v));
    }
  }
  for (const std::uint64_t v :
       {std::uint64_t{1} << 40, (std::uint64_t{1} << 63) + 12345, ~std::uint64_t{0}}) {
    const std::size_t i = DecisionTimes::index_of(v);
    REQUIRE(i < DecisionTimes::kBuckets);
    CHECK(std::abs(DecisionTimes::midpoint_ns(i) - static_cast<double>(v)) <=
          0.004 * static_cast<double>(v));
  }
}

TEST_CASE("decision times: mean exact, p99 within 0.4 % of the sorted times'") {
  std::mt19937_64 random(7);
  std::lognormal_distribution<double> time(6.0, 1.2);  // about 400 ns, a long tail
  for (const std::size_t n : {1U, 2U, 99U, 100U, 101U, 5'000U, 100'000U}) {
    CAPTURE(n);
    DecisionTimes times;
    std::vector<std::uint64_t> ns;
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = static_cast<std::uint64_t>(time(random));
      ns.push_back(v);
      total += v;
      times.add(v);
    }
    CHECK(times.count() == n);
    CHECK(
        times.mean_us() ==
        doctest::Approx(static_cast<double>(total) / static_cast<double>(n) / 1e3).epsilon(1e-12));
    const double exact = exact_p99_us(ns);
    CHECK(std::abs(times.quantile_us(0.99) - exact) <= 0.004 * exact + 1e-12);
  }
  const DecisionTimes none;
  CHECK(none.quantile_us(0.99) == 0.0);
  CHECK(none.mean_us() == 0.0);
}

TEST_CASE("decision times: ticks become microseconds by the length of a tick") {
  DecisionTimes times;
  for (std::uint64_t ticks : {100, 100, 100, 120}) {  // below 128: exact buckets
    times.add(ticks);
  }
  times.set_ns_per_tick(0.5);
  CHECK(times.mean_us() == doctest::Approx(0.0525));  // 420 ticks / 4 x 0.5 ns
  CHECK(times.quantile_us(0.5) == doctest::Approx(0.05));
  CHECK(times.quantile_us(0.99) == doctest::Approx(0.06));
}

TEST_CASE("tick clock: an interval in ticks, calibrated over the run, is the steady clock's") {
  // Both clocks time the same stretch of wall time, so a preemption in it
  // lengthens both alike.
  const auto spin = [](std::uint64_t length_ns) {
    const std::uint64_t start = mrta::TickClock::steady_ns();
    while (mrta::TickClock::steady_ns() - start < length_ns) {
    }
  };
  CAPTURE(mrta::TickClock::has_invariant_tsc());
  for (const mrta::TickClock& clock : {mrta::TickClock{}, mrta::TickClock::steady()}) {
    CAPTURE(clock.uses_tsc());
    const mrta::TickCalibration calibration(clock);
    const std::uint64_t ticks_before = clock.now();
    const std::uint64_t ns_before = mrta::TickClock::steady_ns();
    spin(3'000'000);
    const std::uint64_t ticks = clock.now() - ticks_before;
    const std::uint64_t ns = mrta::TickClock::steady_ns() - ns_before;
    const std::optional<double> reference = calibration.ns_per_tick();
    REQUIRE(reference.has_value());
    CHECK(static_cast<double>(ticks) * *reference ==
          doctest::Approx(static_cast<double>(ns)).epsilon(0.01));
    // Runs too short to calibrate on are waited out to kMinWindowNs: their
    // tick is the long run's, within 2 %.
    for (const std::uint64_t length : {50'000, 2'000, 0}) {
      CAPTURE(length);
      const mrta::TickCalibration short_run(clock);
      spin(length);
      const std::optional<double> ns_per_tick = short_run.ns_per_tick();
      REQUIRE(ns_per_tick.has_value());
      CHECK(*ns_per_tick == doctest::Approx(*reference).epsilon(0.02));
    }
  }
  CHECK(mrta::TickCalibration(mrta::TickClock::steady()).ns_per_tick() == 1.0);
}
