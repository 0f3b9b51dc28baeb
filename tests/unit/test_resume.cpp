// `preemption.evicted` (docs/scenarios.md "[preemption]"): an evicted task
// restarts from scratch (model 5.4, "restart", the default) or keeps the work
// it has done ("resume"). The world's mechanics on the bench, then the two
// allocators that preempt (central, pauction), with hand-worked outcomes.
#include <doctest/doctest.h>

#include <cstdint>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "kernel.hpp"
#include "support.hpp"
#include "world.hpp"
#include "world_bench.hpp"

using namespace mrta;

namespace {

using Bench = test::WorldBench;

// Three robots of 100/100 in one area, laxity 5, and the knob.
std::string fleet(const char* evicted) {
  return std::string(
             "cycles = 50\nwarmup = 0\nrobots = 3\n[areas]\ncount = 1\nmove_period = 0\n"
             "[tasks]\nlaxity = 5\n[preemption]\nevicted = \"") +
         evicted + "\"\n";
}

// Robot 0 has a GPU; type G (index 0) runs on it with speed-up 2, type C
// (index 1) never uses one. Laxity 5.
std::string gpu_fleet(const char* evicted) {
  return std::string(R"(
cycles = 40
warmup = 0
[robots]
count = 2
gpu = [100, 0]
[areas]
count = 1
move_period = 0
[tasks]
laxity = 5
set = [
  {id = "G", cpu = 10, mem = 10, gpu = 60, gpu_mem = 20, gpu_speedup = 2},
  {id = "C", cpu = 10, mem = 10},
]
[preemption]
evicted = ")") +
         evicted + "\"\n";
}

Arrival typed(std::uint32_t type, int robot, double cpu, int priority, int time) {
  Arrival a = test::task(robot, cpu, cpu, priority, time);
  a.type = type;
  return a;
}

}  // namespace

TEST_CASE("preemption.evicted: restart is the default, resume is read, others are refused") {
  CHECK(test::scenario_from("").preemption.evicted == PreemptionSpec::Evicted::Restart);
  CHECK(test::scenario_from("[preemption]\nevicted = \"restart\"\n").preemption.evicted ==
        PreemptionSpec::Evicted::Restart);
  CHECK(test::scenario_from("[preemption]\nevicted = \"resume\"\n").preemption.evicted ==
        PreemptionSpec::Evicted::Resume);
  CHECK_THROWS_WITH_AS(
      (void)parse_scenario("cycles = 10\nwarmup = 0\n[preemption]\nevicted = \"continue\"\n",
                           "test.toml"),
      doctest::Contains(
          R"(test.toml:4:11: preemption.evicted: 'continue' is not "restart" or "resume")"),
      ScenarioError);
  CHECK_THROWS_WITH_AS((void)parse_scenario("[preemption]\nevicted = true\n", "test.toml"),
                       doctest::Contains("test.toml:2:11: preemption.evicted: expected a string"),
                       ScenarioError);
  CHECK_THROWS_WITH_AS((void)parse_scenario("[preemption]\nresume = true\n", "test.toml"),
                       doctest::Contains("test.toml:2:10: preemption.resume: unknown key"),
                       ScenarioError);
  CHECK_THROWS_WITH_AS((void)parse_scenario("preemption = \"resume\"\n", "test.toml"),
                       doctest::Contains("test.toml:1:14: preemption: expected a table"),
                       ScenarioError);
  ScenarioOptions options;
  options.overrides = {"preemption.evicted=keep"};
  CHECK_THROWS_WITH_AS((void)parse_scenario("cycles = 10\nwarmup = 0\n", "test.toml", options),
                       doctest::Contains("--set: preemption.evicted: 'keep' is not"),
                       ScenarioError);
  options.overrides = {"preemption.evicted=resume"};
  CHECK(parse_scenario("", "test.toml", options).preemption.evicted ==
        PreemptionSpec::Evicted::Resume);
}

TEST_CASE("preemption.evicted: evicted after k of E cycles, it ends at start + E - k on resume") {
  // V (60/60, p3, E = 4) starts on robot 0 at t = 0; B (50/50, p1, E = 3)
  // evicts it at t = 1, after k = 1 cycle. V starts again on robot 1 at
  // t = 2: with "resume" it runs E - k = 3 cycles and completes at t = 5;
  // with "restart" it runs all 4 and completes at t = 6.
  for (const bool resume : {false, true}) {
    CAPTURE(resume);
    Bench b(fleet(resume ? "resume" : "restart"));
    const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 4));
    b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
    const TaskId boss = b.arrive(1, test::task(0, 50, 50, 1, 3));
    b.at(1, kDecide, [&] {
      REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
      CHECK(b.world->task(victim).state == TaskState::Queued);
      CHECK(b.world->task(victim).done == (resume ? 1 : 0));
      // Everything else as in 5.4: its queue, its deadline.
      CHECK(b.world->task(victim).deadline == 5);
      CHECK(b.world->robot(0).queue == std::vector<TaskId>{victim});
      REQUIRE(b.world->postpone(victim) == MRTA_OK);
    });
    b.at(2, kDecide, [&] { REQUIRE(b.world->run(victim, 1, false) == MRTA_OK); });
    b.at(4, kSample, [&] { CHECK(b.world->has_task(victim)); });
    b.at(5, kSample, [&] { CHECK(b.world->finished(victim) == resume); });
    b.at(6, kSample, [&] { CHECK(b.world->finished(victim)); });
    CHECK(b.world->counts().completed == 2);
  }
}

TEST_CASE("preemption.evicted: resume sums the work over evictions") {
  // V (60/60, p3, E = 6) runs on robot 0 from t = 0; B1 (50/50, p1, E = 1)
  // evicts it at t = 2 (k = 2). V starts again at t = 3 (B1 finished at 3)
  // and B2 (E = 1) evicts it at t = 4 (k = 1): 3 cycles done. It starts
  // again at t = 5, its deadline 0 + 5, and runs 6 - 3 = 3 cycles: done at
  // t = 8.
  Bench b(fleet("resume"));
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 6));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const TaskId boss1 = b.arrive(2, test::task(0, 50, 50, 1, 1));
  b.at(2, kDecide, [&] {
    REQUIRE(b.world->run(boss1, 0, true) == MRTA_OK);
    CHECK(b.world->task(victim).done == 2);
    REQUIRE(b.world->postpone(victim) == MRTA_OK);
  });
  b.at(3, kDecide, [&] {
    CHECK(b.world->finished(boss1));
    REQUIRE(b.world->run(victim, 0, false) == MRTA_OK);
  });
  const TaskId boss2 = b.arrive(4, test::task(0, 50, 50, 1, 1));
  b.at(4, kDecide, [&] {
    REQUIRE(b.world->run(boss2, 0, true) == MRTA_OK);
    CHECK(b.world->task(victim).done == 3);
    REQUIRE(b.world->postpone(victim) == MRTA_OK);
  });
  b.at(5, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  b.at(7, kSample, [&] { CHECK(b.world->has_task(victim)); });
  b.at(8, kSample, [&] { CHECK(b.world->finished(victim)); });
}

TEST_CASE("preemption.evicted: a task evicted in the cycle it started keeps nothing") {
  Bench b(fleet("resume"));
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 4));
  const TaskId boss = b.arrive(0, test::task(0, 50, 50, 1, 2));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(victim, 0, false) == MRTA_OK);
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    CHECK(b.world->task(victim).done == 0);
    REQUIRE(b.world->run(victim, 1, false) == MRTA_OK);
  });
  b.at(3, kSample, [&] { CHECK(b.world->has_task(victim)); });
  b.at(4, kSample, [&] { CHECK(b.world->finished(victim)); });  // 0 + 4
}

TEST_CASE("preemption.evicted: the remaining work travels with a transfer") {
  // V (60/60, p3, E = 4) runs on robot 0 from t = 0, is evicted at t = 2
  // (k = 2) and awarded to robot 1 at once: it lands and starts at t = 3
  // and runs 4 - 2 = 2 cycles, done at t = 5 (with restart: t = 7).
  for (const bool resume : {false, true}) {
    CAPTURE(resume);
    Bench b(fleet(resume ? "resume" : "restart"));
    const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 4));
    b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
    const TaskId boss = b.arrive(2, test::task(0, 50, 50, 1, 4));
    b.at(2, kDecide, [&] {
      REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
      REQUIRE(b.world->reserve(victim, 1, false) == MRTA_OK);
      CHECK(b.world->task(victim).done == (resume ? 2 : 0));
    });
    b.at(3, kSample, [&] {
      CHECK(b.world->task(victim).state == TaskState::Running);
      CHECK(b.world->task(victim).started == 3);
    });
    b.at(5, kSample, [&] { CHECK(b.world->finished(victim) == resume); });
    b.at(7, kSample, [&] { CHECK(b.world->finished(victim)); });
  }
}

TEST_CASE("preemption.evicted: a robot failure's return still restarts from scratch") {
  // V (E = 4) is evicted on robot 0 at t = 1 (1 cycle kept), starts again on
  // robot 1 at t = 2; robot 1 fails at t = 3 and V returns to its origin's
  // queue (robot 0) with nothing kept: the faults' rule, not the knob's.
  Bench b(fleet("resume"));
  b.world->set_failure_policy({/*return_running=*/true, /*hold_queue=*/true});
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 4));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const TaskId boss = b.arrive(1, test::task(0, 50, 50, 1, 9));
  b.at(1, kDecide, [&] {
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    REQUIRE(b.world->run(victim, 1, false) == MRTA_OK);
    CHECK(b.world->task(victim).done == 1);
  });
  b.at(3, kMove, [&] {
    b.world->fail_robot(1);
    CHECK(b.world->task(victim).state == TaskState::Queued);
    CHECK(b.world->task(victim).robot == 0);
    CHECK(b.world->task(victim).done == 0);
  });
  // Robot 2 is free: a start at t = 3 runs the whole 4 cycles.
  b.at(3, kDecide, [&] { REQUIRE(b.world->run(victim, 2, false) == MRTA_OK); });
  b.at(6, kSample, [&] { CHECK(b.world->has_task(victim)); });
  b.at(7, kSample, [&] { CHECK(b.world->finished(victim)); });
}

TEST_CASE("preemption.evicted: work on a GPU counts gpu_speedup cycles a cycle") {
  // G (p3, E = 8, speed-up 2) runs on robot 0's GPU from t = 0 (4 cycles
  // there). B (C type, p1, 95/95) evicts it at t = 1: 1 GPU cycle = 2 cycles
  // of work kept. On robot 1's CPU at t = 1 it runs 8 - 2 = 6 cycles: done at
  // t = 7 (with restart: t = 9).
  for (const bool resume : {false, true}) {
    CAPTURE(resume);
    Bench b(gpu_fleet(resume ? "resume" : "restart"));
    REQUIRE(b.world->gpu_on());
    const TaskId victim = b.arrive(0, typed(0, 0, 10, 3, 8));
    b.at(0, kDecide, [&] {
      REQUIRE(b.world->run(victim, 0, false) == MRTA_OK);
      CHECK(b.world->task(victim).on_gpu == 1);
    });
    const TaskId boss = b.arrive(1, typed(1, 0, 95, 1, 9));
    b.at(1, kDecide, [&] {
      REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
      CHECK(b.world->task(victim).done == (resume ? 2 : 0));
      REQUIRE(b.world->run(victim, 1, false) == MRTA_OK);
      CHECK(b.world->task(victim).on_gpu == 0);
    });
    b.at(7, kSample, [&] { CHECK(b.world->finished(victim) == resume); });
    b.at(9, kSample, [&] { CHECK(b.world->finished(victim)); });
  }
  // Resumed on the GPU: 2 of 8 cycles kept, ceil(6 / 2) = 3 GPU cycles.
  Bench b(gpu_fleet("resume"));
  const TaskId victim = b.arrive(0, typed(0, 0, 10, 3, 8));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const TaskId boss = b.arrive(1, typed(1, 0, 95, 1, 1));
  b.at(1, kDecide, [&] {
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    REQUIRE(b.world->postpone(victim) == MRTA_OK);
  });
  b.at(2, kDecide, [&] {
    REQUIRE(b.world->run(victim, 0, false) == MRTA_OK);  // B finished at t = 2
    CHECK(b.world->task(victim).on_gpu == 1);
  });
  b.at(4, kSample, [&] { CHECK(b.world->has_task(victim)); });
  b.at(5, kSample, [&] { CHECK(b.world->finished(victim)); });
}

// ----------------------------------------------------- the allocators --

TEST_CASE("preemption.evicted: central's evicted task resumes when it is placed again") {
  // The situation of "central preempts where eviction frees the least"
  // (test_central.cpp): P3 (task 3, 50/50, p3, E = 4) starts at t = 0 and is
  // evicted at t = 1 after 1 cycle; it is surplus until t = 4, when it starts
  // on an empty robot. Restart: done at t = 8; resume: 4 + 3 = 7.
  for (const bool resume : {false, true}) {
    CAPTURE(resume);
    const Scenario scenario = test::scenario_from(
        std::string("cycles = 10\nwarmup = 0\nrobots = 2\nallocators = [\"central\"]\n[areas]\n"
                    "count = 1\nmove_period = 0\n[tasks]\nlaxity = 5\n[preemption]\nevicted = ") +
        (resume ? "\"resume\"" : "\"restart\"") + "\n");
    Trace trace = test::empty_trace(scenario);
    trace.arrivals[0] = {test::task(0, 30, 30, 1), test::task(0, 40, 40, 2),
                         test::task(0, 60, 60, 3), test::task(0, 50, 50, 3)};
    trace.arrivals[1] = {test::task(1, 45, 45, 1)};
    const auto outcome = test::run_allocator(scenario, trace, "central");
    CHECK(outcome.count("t=1 preempt task=3 ") == 1);
    CHECK(outcome.count("t=4 start task=3 ") == 1);
    CHECK(outcome.count("t=7 complete task=3 ") == (resume ? 1 : 0));
    CHECK(outcome.count("t=8 complete task=3 ") == (resume ? 0 : 1));
    CHECK(outcome.result.summary.preemptions == 1);
  }
}

TEST_CASE("preemption.evicted: pauction's evicted task resumes on the robot it is sold to") {
  // t = 0: robot 0 runs L (task 0, 60/60, p3, E = 4), robot 1 runs task 1
  // (90/90, p1, E = 2). t = 1: H (task 2, 50/50, p1) on robot 0 wins its own
  // auction by preemption and evicts L after 1 cycle; L's auction finds no
  // bid (robot 1 has 10/10 free), postponed. t = 2: robot 1 is empty (task
  // 1 finished), L does not fit robot 0 (H runs until t = 4): robot 1 bids
  // 200 and buys it. It lands at t = 3 and runs 4 - 1 = 3 cycles (resume,
  // done at t = 6) or 4 (restart, t = 7).
  for (const bool resume : {false, true}) {
    CAPTURE(resume);
    const Scenario scenario = test::scenario_from(
        std::string("cycles = 10\nwarmup = 0\nrobots = 2\nallocators = [\"pauction\"]\n[areas]\n"
                    "count = 1\nmove_period = 0\n[tasks]\nlaxity = 5\n[preemption]\nevicted = ") +
        (resume ? "\"resume\"" : "\"restart\"") + "\n");
    Trace trace = test::empty_trace(scenario);
    trace.arrivals[0] = {test::task(0, 60, 60, 3), test::task(1, 90, 90, 1, 2)};
    trace.arrivals[1] = {test::task(0, 50, 50, 1, 3)};
    const auto outcome = test::run_allocator(scenario, trace, "pauction");
    CHECK(outcome.logged("t=1 preempt task=0 robot=0 prio=3"));
    CHECK(outcome.logged("t=1 postpone task=0 robot=0 prio=3"));
    CHECK(outcome.logged("t=2 transfer task=0 from=0 robot=1 prio=3"));
    CHECK(outcome.logged("t=3 start task=0 robot=1 prio=3"));
    CHECK(outcome.logged(resume ? "t=6 complete task=0 robot=1 prio=3"
                                : "t=7 complete task=0 robot=1 prio=3"));
    CHECK(outcome.result.summary.preemptions == 1);
  }
}

// ------------------------------------------------------------ property --

namespace {

// The cycles a task ran in each of its runs, from the event log: a run ends
// at its completion or at an eviction; a robot failure's return drops the
// runs before it (from scratch, whatever the knob).
struct Runs {
  std::map<std::uint64_t, std::int64_t> started;  // the run going on
  std::map<std::uint64_t, std::int64_t> kept;     // evicted runs' cycles
  std::map<std::uint64_t, std::int64_t> last;     // the completed run's
  std::uint64_t preempted = 0;
};

Runs runs_of(const std::vector<std::string>& log) {
  Runs runs;
  for (const std::string& line : log) {
    std::istringstream in(line);
    std::string t, what, task;
    in >> t >> what >> task;
    const std::int64_t now = std::stoll(t.substr(2));
    const std::uint64_t id = std::stoull(task.substr(task.find('=') + 1));
    if (what == "start") {
      runs.started[id] = now;
    } else if (what == "preempt") {
      runs.kept[id] += now - runs.started.at(id);
      ++runs.preempted;
    } else if (what == "complete") {
      runs.last[id] = now - runs.started.at(id);
    } else if (what == "return") {
      runs.kept.erase(id);
    }
  }
  return runs;
}

}  // namespace

TEST_CASE(
    "preemption.evicted: property, a completed task ran E cycles in all (resume) or its last run "
    "(restart)") {
  // Random small scenarios, one execution time E for every task (no GPU):
  // with "restart" a completed task's last run is E cycles; with "resume"
  // its runs since its last return add up to E. Both allocators that
  // preempt, robot failures that return their tasks in some cases, and the
  // invariants checked after every cycle (run_allocator).
  std::mt19937_64 rng(15);
  const auto pick = [&rng](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };
  std::uint64_t evictions = 0;
  for (int index = 0; index < 40; ++index) {
    const int e = pick(1, 6);
    const bool faults = pick(0, 2) == 0;
    std::ostringstream toml;
    toml << "seed = " << (index + 1) << "\ncycles = 60\nwarmup = 0\nrobots = " << pick(2, 5)
         << "\n[areas]\ncount = " << pick(1, 2) << "\nmove_period = " << pick(0, 6)
         << "\n[tasks]\nset = \"" << (pick(0, 1) == 1 ? "balanced" : "cpu_heavy") << "\"\n"
         << "min_per_cycle = " << pick(1, 3) << "\nmax_per_cycle = " << pick(4, 12)
         << "\nexecution_time = " << e << "\nlaxity = " << pick(0, 5) << "\n";
    if (faults) {
      toml << "[faults]\nmtbf = 15\nmttr = 3\nrunning = \"return\"\n";
    }
    for (const bool resume : {false, true}) {
      const Scenario scenario = test::scenario_from(toml.str() + "[preemption]\nevicted = \"" +
                                                    (resume ? "resume" : "restart") + "\"\n");
      const Trace trace = generate_trace(scenario, scenario.seed);
      for (const char* allocator : {"pauction", "central"}) {
        CAPTURE(toml.str());
        CAPTURE(resume);
        CAPTURE(allocator);
        const auto outcome = test::run_allocator(scenario, trace, allocator);
        const Runs runs = runs_of(outcome.log);
        CHECK(runs.preempted == outcome.result.summary.preemptions);
        evictions += runs.preempted;
        for (const auto& [id, last] : runs.last) {
          CAPTURE(id);
          const auto kept = runs.kept.find(id);
          const std::int64_t before = kept == runs.kept.end() ? 0 : kept->second;
          CHECK(last + (resume ? before : 0) == e);
        }
      }
    }
  }
  CHECK(evictions > 100);  // the property was put to the test
}
