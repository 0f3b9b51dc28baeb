// The `pauction` allocator (P-Auction, model 6.3) on hand-built situations.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>

#include "support.hpp"

using namespace mrta;

namespace {

const char* kTwoRobots = R"(
cycles = 10
warmup = 0
robots = 2
allocators = ["pauction"]
[areas]
count = 1
move_period = 0
[tasks]
laxity = 2
)";

std::ptrdiff_t position(const test::Outcome& outcome, const std::string& line) {
  const auto it = std::find(outcome.log.begin(), outcome.log.end(), line);
  REQUIRE_MESSAGE(it != outcome.log.end(), "missing log line: " << line);
  return it - outcome.log.begin();
}

}  // namespace

TEST_CASE("pauction: the auctioneer wins its own auction by local preemption") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // t = 0: robot 0 runs L (task 0, 60/60, priority 3); robot 1 runs task 1
  // (90/90, priority 1).
  trace.arrivals[0] = {test::task(0, 60, 60, 3), test::task(1, 90, 90, 1)};
  // t = 1: H (task 2, 50/50, priority 1) arrives on robot 0 and does not fit
  // (60 + 50 > 100). Robot 1's bid: free 10/10, no lower-priority load: no
  // bid. Robot 0's own bid: free 40/40, A \ A1 = 60/60, 40 + 60 > 50: the
  // preemptive branch, 40 + 40 - 0 = 80. Robot 0 wins and runs H at once,
  // evicting L. L rejoins robot 0's list and is auctioned in the same turn:
  // robot 1 cannot bid (10/10 free), robot 0's own bid has no branch for a
  // priority-3 task that does not fit (free 50/50 < 60/60): postponed.
  trace.arrivals[1] = {test::task(0, 50, 50, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "pauction");
  const auto evict = position(outcome, "t=1 preempt task=0 robot=0 prio=3");
  const auto start = position(outcome, "t=1 start task=2 robot=0 prio=1");
  const auto again = position(outcome, "t=1 postpone task=0 robot=0 prio=3");
  CHECK(evict < start);
  CHECK(start < again);
  const CycleRecord& c1 = outcome.result.cycles.at(1);
  CHECK(c1.own_wins == 1);
  CHECK(c1.preemptions == 1);
  // Two auctions, each a broadcast and robot 1's answer; no award message
  // (the own win is local, the second auction found no valid bid).
  CHECK(c1.messages == 4);
  CHECK(c1.transfers_succeeded == 0);
  CHECK(c1.transfers_failed == 1);
  CHECK(c1.cpu_overhead == doctest::Approx(0.0));
  // L restarted from scratch keeps its deadline (t = 2): at t = 2 it still
  // does not fit (H runs until t = 5) and fails.
  CHECK(outcome.logged("t=2 fail task=0 robot=0 prio=3"));
  CHECK(outcome.result.summary.own_wins == 1);
}

TEST_CASE("pauction: a remote preemptive winner evicts lowest priority, most recent first") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // t = 0: robot 1 runs, in queue order, Z (task 2, priority 2), X (task 0,
  // priority 3), Y (task 1, priority 3), 30/30 each: 90/90 used, Y the most
  // recently started. Robot 0 runs W (task 3, 80/80, priority 1).
  trace.arrivals[0] = {test::task(1, 30, 30, 3), test::task(1, 30, 30, 3), test::task(1, 30, 30, 2),
                       test::task(0, 80, 80, 1)};
  // t = 1: H (task 4, 50/50, priority 1) on robot 0, which decides after
  // robot 1. Own bid: free 20/20, no lower load there: none. Robot 1: free
  // 10/10, A \ A1 = 90/90, 10 + 90 > 50: preemptive bid 10 + 10 - 0 = 20.
  // Robot 1 wins; the award evicts Y (priority 3, most recent), then X
  // (30 + 50 <= 100 now); Z (priority 2) stays.
  trace.arrivals[1] = {test::task(0, 50, 50, 1)};
  trace.order[1] = {1, 0};
  const auto outcome = test::run_allocator(scenario, trace, "pauction");
  CHECK(outcome.logged("t=0 start task=2 robot=1 prio=2"));
  const auto evict_y = position(outcome, "t=1 preempt task=1 robot=1 prio=3");
  const auto evict_x = position(outcome, "t=1 preempt task=0 robot=1 prio=3");
  const auto award = position(outcome, "t=1 transfer task=4 from=0 robot=1 prio=1");
  CHECK(evict_y < evict_x);
  CHECK(evict_x < award);
  CHECK(outcome.count("t=1 preempt task=2") == 0);
  // Robot 1 had already decided: its evicted tasks are postponed at the end
  // of the decide phase.
  CHECK(outcome.logged("t=1 postpone task=0 robot=1 prio=3"));
  CHECK(outcome.logged("t=1 postpone task=1 robot=1 prio=3"));
  CHECK(outcome.logged("t=2 start task=4 robot=1 prio=1"));
  const CycleRecord& c1 = outcome.result.cycles.at(1);
  CHECK(c1.preemptions == 2);
  CHECK(c1.own_wins == 0);
  CHECK(c1.messages == 3);  // broadcast, robot 1's bid, award
  CHECK(c1.transfers_succeeded == 1);
  // Robot 1: Z (30) running + H (50) reserved; robot 0: W (80).
  CHECK(c1.cpu_payload == doctest::Approx((30.0 + 80.0) / 2));
  CHECK(c1.cpu_overhead == doctest::Approx(50.0 / 2));
}

TEST_CASE("pauction: a free remote robot outbids the auctioneer's preemptive own bid") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // t = 0: robot 0 runs L (60/60, priority 3). t = 1: H (50/50, priority 1)
  // on robot 0. Own bid 80 (preemptive); robot 1, empty, bids 200: it wins
  // by transfer, and nothing is evicted.
  trace.arrivals[0] = {test::task(0, 60, 60, 3)};
  trace.arrivals[1] = {test::task(0, 50, 50, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "pauction");
  CHECK(outcome.logged("t=1 transfer task=1 from=0 robot=1 prio=1"));
  CHECK(outcome.result.summary.preemptions == 0);
  CHECK(outcome.result.summary.own_wins == 0);
  CHECK(outcome.result.cycles.at(1).messages == 3);
}

TEST_CASE("pauction: priority 2 displaces only priority 3, valid_bids above_sentinel drops it") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // t = 0: robot 0 runs A (task 0, 40/40, priority 1), B (task 1, 30/30,
  // priority 2) and C (task 2, 25/25, priority 3): 95/95. Robot 1 runs
  // D (task 3, 100/100, priority 1).
  trace.arrivals[0] = {test::task(0, 40, 40, 1), test::task(0, 30, 30, 2), test::task(0, 25, 25, 3),
                       test::task(1, 100, 100, 1)};
  // t = 1: M (task 4, 20/20, priority 2) on robot 0. Own bid: free 5/5,
  // A3 = 25/25, 5 + 25 > 20: bid 5 + 5 - (A1 + A2 = 80 + 60) = -130, valid
  // by default (any_branch) and below the sentinel. Robot 1: free 0/0, A3
  // empty: no bid.
  trace.arrivals[1] = {test::task(0, 20, 20, 2)};
  trace.order[1] = {1, 0};
  SUBCASE("any_branch: the own bid wins and evicts C") {
    const auto outcome = test::run_allocator(scenario, trace, "pauction");
    CHECK(outcome.logged("t=1 preempt task=2 robot=0 prio=3"));
    CHECK(outcome.logged("t=1 start task=4 robot=0 prio=2"));
    CHECK(outcome.result.cycles.at(1).own_wins == 1);
    CHECK(outcome.result.cycles.at(1).preemptions == 1);
  }
  SUBCASE("above_sentinel: -130 is not a valid bid, M is postponed") {
    Param p;
    p.key = "valid_bids";
    p.type = Param::Type::String;
    p.as_string = "above_sentinel";
    const auto outcome = test::run_allocator(scenario, trace, "pauction", {p});
    CHECK(outcome.logged("t=1 postpone task=4 robot=0 prio=2"));
    CHECK(outcome.result.cycles.at(1).own_wins == 0);
    CHECK(outcome.result.cycles.at(1).preemptions == 0);
    CHECK(outcome.result.cycles.at(1).transfers_failed == 1);
  }
}

TEST_CASE("pauction first runs every queued task that fits, without any message") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(0, 40, 40, 3), test::task(0, 50, 50, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "pauction");
  CHECK(outcome.logged("t=0 start task=0 robot=0 prio=3"));
  CHECK(outcome.logged("t=0 start task=1 robot=0 prio=1"));
  CHECK(outcome.result.summary.messages == 0);
  CHECK(outcome.result.summary.preemptions == 0);
}

TEST_CASE("pauction never offers a transferred task again, even after its eviction") {
  const Scenario scenario = test::scenario_from(kTwoRobots);
  Trace trace = test::empty_trace(scenario);
  // t = 0: robot 0 runs A (task 0, 90/90, p1) and auctions T (task 1, 50/50,
  // p3): robot 1 (empty) bids 200, T is transferred and starts there at t = 1.
  trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 50, 50, 3)};
  // t = 2: H (task 2, 60/60, p1) on robot 1. Robot 0 cannot bid (10/10 free,
  // only p1 running); robot 1's own bid is preemptive (50 + 50 > 60): 100.
  // Robot 1 runs H, evicting T. T rejoins robot 1's list but was transferred
  // once: no broadcast. Its own-only auction finds no bid (40/40 free), so it
  // is postponed, which at its deadline (t = 2) fails it.
  trace.arrivals[2] = {test::task(1, 60, 60, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "pauction");
  CHECK(outcome.logged("t=0 transfer task=1 from=0 robot=1 prio=3"));
  CHECK(outcome.logged("t=1 start task=1 robot=1 prio=3"));
  CHECK(outcome.logged("t=2 preempt task=1 robot=1 prio=3"));
  CHECK(outcome.logged("t=2 start task=2 robot=1 prio=1"));
  CHECK(outcome.logged("t=2 fail task=1 robot=1 prio=3"));
  CHECK(outcome.count("transfer task=1") == 1);
  const CycleRecord& c2 = outcome.result.cycles.at(2);
  CHECK(c2.messages == 2);  // H's broadcast and robot 0's answer only
  CHECK(c2.own_wins == 1);
  CHECK(c2.transfers_failed == 0);
  CHECK(outcome.result.summary.invalid_actions == 0);
}

// ------------------------------------------------- run_fitting_first --

namespace {

// Robot 0 has half the room of robot 1.
const char* kSmallAndLarge = R"(
cycles = 10
warmup = 0
allocators = ["pauction"]
[robots]
count = 2
cpu = [50, 100]
mem = [50, 100]
[areas]
count = 1
move_period = 0
[tasks]
laxity = 2
)";

Param fitting_first(bool value) {
  Param p;
  p.key = "run_fitting_first";
  p.type = Param::Type::Bool;
  p.as_bool = value;
  return p;
}

}  // namespace

TEST_CASE("pauction: run_fitting_first = false sends a fitting task to a higher remote bidder") {
  const Scenario scenario = test::scenario_from(kSmallAndLarge);
  Trace trace = test::empty_trace(scenario);
  // t = 0: T (task 0, 30/30, p3) on robot 0, where it fits (50/50 free).
  trace.arrivals[0] = {test::task(0, 30, 30, 3)};
  SUBCASE("true (the default): step 1 runs it on robot 0, no auction") {
    for (const auto& outcome :
         {test::run_allocator(scenario, trace, "pauction"),
          test::run_allocator(scenario, trace, "pauction", {fitting_first(true)})}) {
      CHECK(outcome.logged("t=0 start task=0 robot=0 prio=3"));
      CHECK(outcome.result.summary.messages == 0);
      CHECK(outcome.result.summary.transfers_succeeded == 0);
    }
  }
  SUBCASE("false: auctioned; robot 1 bids 100 + 100 = 200 against the own 50 + 50 = 100") {
    const auto outcome = test::run_allocator(scenario, trace, "pauction", {fitting_first(false)});
    CHECK(outcome.logged("t=0 transfer task=0 from=0 robot=1 prio=3"));
    CHECK(outcome.logged("t=1 start task=0 robot=1 prio=3"));
    CHECK(outcome.count("start task=0 robot=0") == 0);
    const CycleRecord& c0 = outcome.result.cycles.at(0);
    CHECK(c0.messages == 3);  // broadcast, robot 1's bid, award
    CHECK(c0.transfers_succeeded == 1);
    CHECK(c0.own_wins == 0);
    CHECK(c0.cpu_overhead == doctest::Approx(30.0 / 2));  // reserved on robot 1
  }
}

TEST_CASE("pauction: run_fitting_first = false, the auctioneer's own higher bid runs it locally") {
  const Scenario scenario = test::scenario_from(kSmallAndLarge);
  Trace trace = test::empty_trace(scenario);
  // t = 0: T (task 0, 30/30, p3) on robot 1: own bid 200, robot 0's 100.
  // The own win runs it on robot 1 at once: an own win, no award message.
  trace.arrivals[0] = {test::task(1, 30, 30, 3)};
  const auto outcome = test::run_allocator(scenario, trace, "pauction", {fitting_first(false)});
  CHECK(outcome.logged("t=0 start task=0 robot=1 prio=3"));
  const CycleRecord& c0 = outcome.result.cycles.at(0);
  CHECK(c0.own_wins == 1);
  CHECK(c0.messages == 2);  // broadcast and robot 0's bid
  CHECK(c0.transfers_succeeded == 0);
  CHECK(c0.transfers_failed == 0);
}

TEST_CASE("pauction: run_fitting_first = false keeps the own-only auction of a task not offered") {
  // With laxity 0 and transfer.at_deadline off, T (30/30 on robot 0) may not
  // be offered at t = 0: its own-only auction runs it on robot 0 (own bid
  // 100 valid), with no message, although robot 1 would have bid 200.
  const Scenario scenario =
      test::scenario_from(std::string(kSmallAndLarge) + "[transfer]\nat_deadline = false\n");
  Scenario tight = scenario;
  tight.laxity = 0;
  Trace trace = test::empty_trace(tight);
  trace.arrivals[0] = {test::task(0, 30, 30, 3)};
  const auto outcome = test::run_allocator(tight, trace, "pauction", {fitting_first(false)});
  CHECK(outcome.logged("t=0 start task=0 robot=0 prio=3"));
  CHECK(outcome.result.summary.messages == 0);
  CHECK(outcome.result.summary.own_wins == 0);
  CHECK(outcome.result.summary.transfers_failed == 0);
}

TEST_CASE("pauction: run_fitting_first is a boolean, checked before the run") {
  const Scenario scenario = test::scenario_from(kSmallAndLarge);
  const Trace trace = test::empty_trace(scenario);
  Param p;
  p.key = "run_fitting_first";
  p.type = Param::Type::String;
  p.as_string = "no";
  CHECK_THROWS_WITH_AS(test::run_allocator(scenario, trace, "pauction", {p}),
                       doctest::Contains("pauction.run_fitting_first: expected a boolean"),
                       ScenarioError);
}
