// The `central` allocator (U-Bound, model 6.4 and 10 "Centralized") on
// hand-built situations.
#include <doctest/doctest.h>

#include <set>
#include <sstream>
#include <string>

#include "support.hpp"

using namespace mrta;

namespace {

std::string robots_scenario(int robots, int areas, int seed = 1) {
  return "seed = " + std::to_string(seed) + "\nrobots = " + std::to_string(robots) + R"(
cycles = 10
warmup = 0
allocators = ["central"]
[areas]
count = )" +
         std::to_string(areas) +
         R"(
move_period = 0
[tasks]
laxity = 5
)";
}

// The robot a task started on at cycle t, or -1.
int started_on(const test::Outcome& outcome, int t, int task) {
  const std::string prefix = "t=" + std::to_string(t) + " start task=" + std::to_string(task) + " ";
  for (const std::string& line : outcome.log) {
    if (line.rfind(prefix, 0) == 0) {
      std::istringstream in(line.substr(line.find("robot=") + 6));
      int robot = -1;
      in >> robot;
      return robot;
    }
  }
  return -1;
}

}  // namespace

TEST_CASE("central places each pool task on the fitting robot with the most free room") {
  for (int seed = 1; seed <= 6; ++seed) {
    CAPTURE(seed);
    const Scenario scenario = test::scenario_from(robots_scenario(3, 1, seed));
    Trace trace = test::empty_trace(scenario);
    // Everything arrives on robot 0; the coordinator's pool is the area's.
    // Pool order: A (60/60, p1), B (50/50, p1), C (40/40, p1), D (30/30, p2),
    // E (45/45, p3).
    // A: three empty robots tie (random). B: the two empty ones tie. C: the
    // last empty one. So A, B, C land on three different robots, whatever
    // the ties gave. D: free A-robot 80, B-robot 100, C-robot 120: C's.
    // E: A-robot 40/40 and C-robot 30/30 do not fit, B-robot 50/50 does.
    trace.arrivals[0] = {test::task(0, 60, 60, 1), test::task(0, 50, 50, 1),
                         test::task(0, 40, 40, 1), test::task(0, 30, 30, 2),
                         test::task(0, 45, 45, 3)};
    const auto outcome = test::run_allocator(scenario, trace, "central");
    const int a = started_on(outcome, 0, 0);
    const int b = started_on(outcome, 0, 1);
    const int c = started_on(outcome, 0, 2);
    CHECK(std::set<int>{a, b, c} == std::set<int>{0, 1, 2});
    CHECK(started_on(outcome, 0, 3) == c);
    CHECK(started_on(outcome, 0, 4) == b);
    // Assignment is free: no message, no transfer, no overhead.
    CHECK(outcome.result.summary.messages == 0);
    CHECK(outcome.result.summary.transfers_succeeded == 0);
    CHECK(outcome.result.cycles.at(0).cpu_overhead == doctest::Approx(0.0));
    CHECK(outcome.result.cycles.at(0).cpu_payload == doctest::Approx(225.0 / 3));
  }
}

TEST_CASE("central: ties between equally free robots are drawn from the allocator's stream") {
  std::set<int> chosen;
  for (int seed = 1; seed <= 24; ++seed) {
    const Scenario scenario = test::scenario_from(robots_scenario(2, 1, seed));
    Trace trace = test::empty_trace(scenario);
    trace.arrivals[0] = {test::task(0, 30, 30, 2)};
    const auto outcome = test::run_allocator(scenario, trace, "central");
    chosen.insert(started_on(outcome, 0, 0));
  }
  CHECK(chosen == std::set<int>{0, 1});
}

TEST_CASE("central preempts where eviction frees the least, the victim rejoins the pool") {
  const Scenario scenario = test::scenario_from(robots_scenario(2, 1));
  Trace trace = test::empty_trace(scenario);
  // t = 0, pool: Q1 (task 0, 30/30, p1), P2 (task 1, 40/40, p2), Q3 (task 2,
  // 60/60, p3), P3 (task 3, 50/50, p3). Q1 goes to a random robot r; P2 to
  // the other, r' (200 free vs 140); Q3 to r (140 vs 120); P3 to r' (r has
  // 10/10). Now r: Q1 + Q3, r': P2 + P3, 90/90 each.
  trace.arrivals[0] = {test::task(0, 30, 30, 1), test::task(0, 40, 40, 2), test::task(0, 60, 60, 3),
                       test::task(0, 50, 50, 3)};
  // t = 1: N (task 4, 45/45, p1) fits nowhere. Evicting on r frees Q3 =
  // 120; on r' it frees P3 = 100 (lowest priority first): r' is chosen.
  // P3 rejoins the pool: it fits nowhere and only priority-3 load is left
  // above it, so it is surplus, queued round robin on robot 0 (the area's
  // first robot; the pointer starts at 0).
  trace.arrivals[1] = {test::task(1, 45, 45, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "central");
  const int r = started_on(outcome, 0, 0);
  REQUIRE(r >= 0);
  const int other = 1 - r;
  CHECK(started_on(outcome, 0, 1) == other);
  CHECK(started_on(outcome, 0, 2) == r);
  CHECK(started_on(outcome, 0, 3) == other);
  CHECK(outcome.logged("t=1 preempt task=3 robot=" + std::to_string(other) + " prio=3"));
  CHECK(started_on(outcome, 1, 4) == other);
  CHECK(outcome.logged("t=1 postpone task=3 robot=0 prio=3"));
  // t = 2: P3 is reclaimed into the pool, is surplus again and goes to the
  // next robot (1); t = 3 back to robot 0. At t = 4 the tasks of t = 0
  // finish and P3 starts on r (empty) before its deadline (t = 5).
  CHECK(outcome.logged("t=2 postpone task=3 robot=1 prio=3"));
  CHECK(outcome.logged("t=3 postpone task=3 robot=0 prio=3"));
  CHECK(started_on(outcome, 4, 3) == r);
  CHECK(outcome.result.summary.preemptions == 1);
  CHECK(outcome.result.summary.messages == 0);
  CHECK(outcome.result.summary.failed == 0);
}

TEST_CASE("central spreads the surplus round robin and a moving robot carries its share") {
  const Scenario scenario = test::scenario_from(robots_scenario(3, 2));
  Trace trace = test::empty_trace(scenario);
  // Robots 0 and 1 in area 0, robot 2 alone in area 1.
  trace.moves[0] = {0, 0, 1};
  // t = 0, area 0 pool: F1, F2 (90/90, p1) fill robots 0 and 1 (in some
  // order). S1, S2, S3 (50/50, p1) fit nowhere and cannot preempt equal
  // priority: queued round robin on robot 0, robot 1, robot 0.
  trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 90, 90, 1), test::task(1, 50, 50, 1),
                       test::task(1, 50, 50, 1), test::task(1, 50, 50, 1)};
  // t = 1: robot 0 moves to area 1 with its share, S1 and S3. Area 1's
  // coordinator sees robot 2 (empty) and robot 0 (full).
  trace.moves[1] = {1, 0, 1};
  const auto outcome = test::run_allocator(scenario, trace, "central");
  CHECK(outcome.logged("t=0 postpone task=2 robot=0 prio=1"));
  CHECK(outcome.logged("t=0 postpone task=3 robot=1 prio=1"));
  CHECK(outcome.logged("t=0 postpone task=4 robot=0 prio=1"));
  // Robot 2, in area 1 at t = 0, was not in area 0's pool: idle.
  CHECK(outcome.result.cycles.at(0).cpu_payload == doctest::Approx(180.0 / 3));
  // t = 1: S1 and S3 travelled with robot 0 into area 1; robot 2 (empty)
  // takes S1 (50/50), then S3 fits exactly in its remaining 50/50.
  CHECK(started_on(outcome, 1, 2) == 2);
  CHECK(started_on(outcome, 1, 4) == 2);
  // S2 stayed with robot 1 in area 0 (full): queued again, on robot 1, the
  // area's only robot now.
  CHECK(outcome.logged("t=1 postpone task=3 robot=1 prio=1"));
  CHECK(outcome.result.summary.messages == 0);
  CHECK(outcome.result.summary.preemptions == 0);
}

TEST_CASE("central: the round-robin pointer of an area is kept across cycles") {
  const Scenario scenario = test::scenario_from(robots_scenario(2, 1));
  Trace trace = test::empty_trace(scenario);
  // Both robots full of priority 1 at t = 0 (100/100 each). Then one
  // unplaceable task per cycle: t = 0 -> robot 0, and each later cycle the
  // earlier surplus is reclaimed before the new one (older deadline first),
  // so the pointer keeps turning: the sequence of queued robots alternates.
  trace.arrivals[0] = {test::task(0, 100, 100, 1), test::task(0, 100, 100, 1),
                       test::task(0, 10, 10, 1)};
  trace.arrivals[1] = {test::task(0, 10, 10, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "central");
  // Pointer 0: task 2 -> robot 0 at t = 0. t = 1: task 2 (deadline 5) ->
  // robot 1 (pointer 1), task 3 (deadline 6) -> robot 0 (pointer 2).
  // t = 2: task 2 -> robot 1, task 3 -> robot 0 (pointers 3, 4).
  CHECK(outcome.logged("t=0 postpone task=2 robot=0 prio=1"));
  CHECK(outcome.logged("t=1 postpone task=2 robot=1 prio=1"));
  CHECK(outcome.logged("t=1 postpone task=3 robot=0 prio=1"));
  CHECK(outcome.logged("t=2 postpone task=2 robot=1 prio=1"));
  CHECK(outcome.logged("t=2 postpone task=3 robot=0 prio=1"));
  // At t = 4 the big tasks finish and both small ones start.
  CHECK(started_on(outcome, 4, 2) >= 0);
  CHECK(started_on(outcome, 4, 3) >= 0);
}

TEST_CASE("central: an area without robots has an empty pool, robots decide nothing") {
  const Scenario scenario = test::scenario_from(robots_scenario(2, 3));
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {2, 2};  // areas 0 and 1 are empty
  trace.arrivals[0] = {test::task(0, 20, 20, 3), test::task(1, 20, 20, 3)};
  const auto outcome = test::run_allocator(scenario, trace, "central");
  CHECK(outcome.count("t=0 start") == 2);
  CHECK(outcome.result.summary.invalid_actions == 0);
}
