// The `auction` allocator (model 6.2) on hand-built situations.
#include <doctest/doctest.h>

#include <set>
#include <string>

#include "support.hpp"

using namespace mrta;

namespace {

// Three robots, two areas, no random moves: tests place the robots with
// trace.moves[0]. Transfers only within an area.
std::string three_robots(int seed = 1) {
  return "seed = " + std::to_string(seed) + R"(
cycles = 10
warmup = 0
robots = 3
allocators = ["auction"]
[areas]
count = 2
move_period = 0
[transfer]
range = "area"
[tasks]
laxity = 2
)";
}

Param string_param(const std::string& key, const std::string& value) {
  Param p;
  p.key = key;
  p.type = Param::Type::String;
  p.as_string = value;
  p.where = "test";
  return p;
}

}  // namespace

TEST_CASE("auction sells what does not fit to the best bidder in range, with overhead") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {0, 0, 1};  // robots 0 and 1 share area 0; robot 2 is alone in area 1
  trace.order[0] = {1, 0, 2};
  // Task 0 (30/30) runs on robot 1, which decides first. Robot 0 runs task 1
  // (80/80, priority 2, first in queue order) and cannot fit task 2 (50/50):
  // it auctions it. Only robot 1 is in range (robot 2, empty, is not): free
  // 70/70 > 50/50, bid 140, so robot 1 wins. Robot 2 is never asked.
  trace.arrivals[0] = {test::task(1, 30, 30, 1), test::task(0, 80, 80, 2),
                       test::task(0, 50, 50, 3)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  CHECK(outcome.logged("t=0 start task=0 robot=1 prio=1"));
  CHECK(outcome.logged("t=0 start task=1 robot=0 prio=2"));
  CHECK(outcome.logged("t=0 transfer task=2 from=0 robot=1 prio=3"));
  // It lands at the next cycle and runs its full execution time there.
  CHECK(outcome.logged("t=1 start task=2 robot=1 prio=3"));
  CHECK(outcome.logged("t=5 complete task=2 robot=1 prio=3"));
  CHECK(outcome.count("robot=2") == 0);

  const CycleRecord& c0 = outcome.result.cycles.at(0);
  // One broadcast, one answer (robot 1 only), one award.
  CHECK(c0.messages == 3);
  CHECK(c0.transfers_succeeded == 1);
  CHECK(c0.transfers_failed == 0);
  CHECK(c0.own_wins == 0);
  // Load of cycle 0, % of a robot averaged over 3: payload (80 + 30) / 3,
  // overhead = the reservation of task 2 on robot 1, 50 / 3.
  CHECK(c0.cpu_payload == doctest::Approx(110.0 / 3));
  CHECK(c0.cpu_overhead == doctest::Approx(50.0 / 3));
  CHECK(c0.mem_overhead == doctest::Approx(50.0 / 3));
  // Cycle 1: the reservation has turned into payload.
  const CycleRecord& c1 = outcome.result.cycles.at(1);
  CHECK(c1.cpu_overhead == doctest::Approx(0.0));
  CHECK(c1.cpu_payload == doctest::Approx(160.0 / 3));
  CHECK(c1.messages == 0);
  CHECK(outcome.result.summary.completed == 3);
  CHECK(outcome.result.summary.preemptions == 0);
}

TEST_CASE("auction: the highest bid wins") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.order[0] = {1, 2, 0};
  // All in area 0. Robot 1 runs 40/40 (free 60/60, bid 120), robot 2 runs
  // 20/20 (free 80/80, bid 160); robot 0 runs 90/90 and auctions 50/50.
  trace.arrivals[0] = {test::task(1, 40, 40, 2), test::task(2, 20, 20, 2), test::task(0, 90, 90, 1),
                       test::task(0, 50, 50, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  CHECK(outcome.logged("t=0 transfer task=3 from=0 robot=2 prio=2"));
  // One broadcast, two answers, one award.
  CHECK(outcome.result.cycles.at(0).messages == 4);
  CHECK(outcome.result.summary.transfers_succeeded == 1);
}

TEST_CASE("auction: ties are broken at random from the allocator's stream") {
  // Robots 1 and 2 are both empty (bid 200 each); robot 0 auctions a task
  // it cannot fit. Over several seeds both must win sometimes, and a given
  // seed always gives the same winner.
  std::set<std::string> winners;
  for (int seed = 1; seed <= 24; ++seed) {
    const Scenario scenario = test::scenario_from(three_robots(seed));
    Trace trace = test::empty_trace(scenario);
    trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 50, 50, 2)};
    const auto first = test::run_allocator(scenario, trace, "auction");
    const auto again = test::run_allocator(scenario, trace, "auction");
    CHECK(first.log == again.log);
    if (first.logged("t=0 transfer task=1 from=0 robot=1 prio=2")) {
      winners.insert("1");
    } else if (first.logged("t=0 transfer task=1 from=0 robot=2 prio=2")) {
      winners.insert("2");
    } else {
      FAIL("task 1 was not transferred to robot 1 or 2");
    }
  }
  CHECK(winners == std::set<std::string>{"1", "2"});
}

TEST_CASE("auction: nobody in range is a failed transfer, the task is postponed to its deadline") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {0, 1, 1};  // robot 0 alone in area 0
  // Task 0 (60/60) runs until t = 4; task 1 (50/50) never fits on robot 0.
  // Each cycle t = 0, 1, 2 it is auctioned to nobody: one broadcast, no
  // answer, one failed transfer. Laxity 2: postponed at t = 0 and 1, and at
  // t = 2 (its deadline; transfer.at_deadline is on, so it is still offered)
  // the postponement fails it.
  trace.arrivals[0] = {test::task(0, 60, 60, 1), test::task(0, 50, 50, 3)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  for (std::size_t t = 0; t < 3; ++t) {
    CAPTURE(t);
    CHECK(outcome.result.cycles.at(t).messages == 1);
    CHECK(outcome.result.cycles.at(t).transfers_failed == 1);
  }
  CHECK(outcome.logged("t=0 postpone task=1 robot=0 prio=3"));
  CHECK(outcome.logged("t=1 postpone task=1 robot=0 prio=3"));
  CHECK(outcome.logged("t=2 fail task=1 robot=0 prio=3"));
  CHECK(outcome.result.summary.transfers_failed == 3);
  CHECK(outcome.result.summary.transfers_succeeded == 0);
  CHECK(outcome.result.summary.messages == 3);
  CHECK(outcome.result.summary.invalid_actions == 0);
}

TEST_CASE("auction: a robot with exactly enough room does not bid (strict comparison)") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {0, 0, 1};
  trace.order[0] = {1, 0, 2};
  // Robot 1 runs 50/50: free 50/50, exactly the 50/50 robot 0 offers. The
  // task would fit there, but the bid needs Rc > cpu: a no-bid answer.
  trace.arrivals[0] = {test::task(1, 50, 50, 1), test::task(0, 60, 60, 1),
                       test::task(0, 50, 50, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  CHECK(outcome.logged("t=0 postpone task=2 robot=0 prio=2"));
  CHECK(outcome.count("transfer") == 0);
  // Broadcast + the no-bid answer; no award.
  CHECK(outcome.result.cycles.at(0).messages == 2);
  CHECK(outcome.result.cycles.at(0).transfers_failed == 1);
}

TEST_CASE("auction: tasks are auctioned in queue order and each buyer's room shrinks") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.moves[0] = {0, 0, 1};
  // Robot 0 runs task 0 (95/95) and auctions, in queue order, task 2
  // (priority 1, 40/40) then task 1 (priority 3, 40/40) to robot 1 (empty).
  // Task 2: bid 200, transferred (robot 1 reserves 40/40). Task 1: robot 1's
  // free is 60/60 > 40/40, bid 120, transferred as well.
  trace.arrivals[0] = {test::task(0, 95, 95, 1), test::task(0, 40, 40, 3),
                       test::task(0, 40, 40, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  REQUIRE(outcome.log.size() >= 4);
  const auto first = std::find(outcome.log.begin(), outcome.log.end(),
                               "t=0 transfer task=2 from=0 robot=1 prio=1");
  const auto second = std::find(outcome.log.begin(), outcome.log.end(),
                                "t=0 transfer task=1 from=0 robot=1 prio=3");
  REQUIRE(first != outcome.log.end());
  REQUIRE(second != outcome.log.end());
  CHECK(first < second);
  // Two auctions of 1 + 1 + 1 messages each; the overhead is both tasks.
  CHECK(outcome.result.cycles.at(0).messages == 6);
  CHECK(outcome.result.cycles.at(0).cpu_overhead == doctest::Approx(80.0 / 3));
}

TEST_CASE("auction: the valid_bids parameter is checked") {
  const Scenario scenario = test::scenario_from(three_robots());
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 50, 50, 2)};
  // Without preemptive branches every bid is Rc + Rm > 0: both rules agree.
  const auto any =
      test::run_allocator(scenario, trace, "auction", {string_param("valid_bids", "any_branch")});
  const auto above = test::run_allocator(scenario, trace, "auction",
                                         {string_param("valid_bids", "above_sentinel")});
  CHECK(any.log == above.log);
  CHECK(any.result.summary.transfers_succeeded == 1);
  // Refused by the host against the declared choices, before the run.
  CHECK_THROWS_WITH_AS(
      test::run_allocator(scenario, trace, "auction", {string_param("valid_bids", "highest")}),
      doctest::Contains(
          R"(auction.valid_bids: "highest" is not a choice (must be "any_branch" or "above_sentinel"))"),
      ScenarioError);
}
