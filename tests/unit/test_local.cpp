// The `local` allocator (L-Bound, model 6.1) on hand-built situations.
#include <doctest/doctest.h>

#include "support.hpp"

using namespace mrta;

namespace {
const char* kTwoRobots = R"(
cycles = 12
warmup = 0
robots = 2
allocators = ["local"]
[areas]
count = 1
move_period = 0
[tasks]
laxity = 2
)";
}

TEST_CASE("local runs what fits in queue order and postpones the rest") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // Robot 0 gets three tasks at t = 0: a low-priority 60/60 first, then a
  // high-priority 50/50 and a medium 30/30. Queue order is priority first,
  // so the 50/50 (task 1) runs, then the 30/30 (task 2) fits (80/80), and the
  // 60/60 (task 0) does not: it is postponed.
  trace.arrivals[0] = {test::task(0, 60, 60, 3), test::task(0, 50, 50, 1),
                       test::task(0, 30, 30, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "local");
  CHECK(outcome.logged("t=0 start task=1 robot=0 prio=1"));
  CHECK(outcome.logged("t=0 start task=2 robot=0 prio=2"));
  CHECK(outcome.logged("t=0 postpone task=0 robot=0 prio=3"));
  // Tasks 1 and 2 finish at t = 4; task 0 may start until t = 0 + laxity = 2,
  // so it is postponed at t = 1 and fails at t = 2 (its deadline).
  CHECK(outcome.logged("t=1 postpone task=0 robot=0 prio=3"));
  CHECK(outcome.logged("t=2 fail task=0 robot=0 prio=3"));
  CHECK(outcome.logged("t=4 complete task=1 robot=0 prio=1"));
  CHECK(outcome.result.summary.window_failed[2] == 1);
  CHECK(outcome.result.summary.window_completed[0] == 1);
  CHECK(outcome.result.summary.messages == 0);
}

TEST_CASE("local starts a postponed task as soon as room frees, before its deadline") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(1, 80, 10, 1, 2)};
  trace.arrivals[1] = {test::task(1, 30, 10, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "local");
  // Task 0 runs t = 0..1 and completes at t = 2 (finish phase comes first),
  // so task 1, postponed once at t = 1, starts at t = 2 with j = 1.
  CHECK(outcome.logged("t=1 postpone task=1 robot=1 prio=2"));
  CHECK(outcome.logged("t=2 complete task=0 robot=1 prio=1"));
  CHECK(outcome.logged("t=2 start task=1 robot=1 prio=2"));
  CHECK(outcome.result.summary.failed == 0);
}
