// The header-only C++ layer (mrta/policy.hpp) over the C table.
#include <doctest/doctest.h>

#include <string>

#include "support.hpp"

using namespace mrta;

TEST_CASE("policy.hpp: an offer answered by more robots than the stack buffer holds") {
  // 70 robots in one area, transfers reach all of them: robot 0's auction of
  // task 1 gets 69 answers, more than Turn::offer's 64-answer stack buffer.
  // Robot 69 has twice the capacity, so its bid (200 + 200 free) is the one
  // highest bid; it must win, which it can only if all 69 answers are read.
  std::string cpu = "[";
  for (int r = 0; r < 70; ++r) {
    cpu += r == 0 ? "" : ", ";
    cpu += r == 69 ? "200" : "100";
  }
  cpu += "]";
  const Scenario scenario = test::scenario_from(
      "cycles = 3\nwarmup = 0\nallocators = [\"auction\"]\n"
      "robots = {count = 70, cpu = " +
      cpu + ", mem = " + cpu +
      "}\n"
      "[areas]\ncount = 1\nmove_period = 0\n[transfer]\nrange = \"all\"\n");
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 50, 50, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  CHECK(outcome.logged("t=0 transfer task=1 from=0 robot=69 prio=2"));
  // One broadcast, 69 answers and one award.
  CHECK(outcome.result.cycles[0].messages == 71);
  CHECK(outcome.result.summary.invalid_actions == 0);
}
