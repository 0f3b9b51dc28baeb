// Runs in a child process (isolation.hpp): the same results as in the
// process itself, bit for bit; a plugin that crashes, aborts or exits fails
// its own run with a message naming the signal, allocator, cycle and robot.
#include <doctest/doctest.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "child_call.hpp"
#include "isolation.hpp"
#include "output.hpp"
#include "plugin.hpp"
#include "support.hpp"
#include "sweep.hpp"

using namespace mrta;

namespace {

std::string fixture(const std::string& name) {
  return (std::filesystem::path(MRTASIM_FIXTURE_DIR) / plugin_file_name(name)).string();
}

// A short scenario of three robots in one area, offers reaching all of them.
Scenario small_scenario(const std::string& allocators, const std::string& tables = "",
                        int cycles = 40) {
  return test::scenario_from("cycles = " + std::to_string(cycles) +
                             "\nwarmup = 0\nrobots = 3\nseed = 7\nallocators = " + allocators +
                             "\n[transfer]\nrange = \"all\"\n" + tables);
}

// The crash fixture (tests/fixtures/crash.c), failing as `how` says.
Scenario crash_scenario(const std::string& how, int robot) {
  return small_scenario(R"(["crash"])",
                        "[crash]\nplugin = \"" + fixture("crash") + "\"\nhow = \"" + how +
                            "\"\ncycle = 5\nrobot = " + std::to_string(robot) + "\n");
}

RunOptions options_with(std::vector<std::string>* log) {
  RunOptions options;
  options.timing = false;
  options.event_log = log;
  return options;
}

void check_same(const AllocatorResult& a, const AllocatorResult& b) {
  CHECK(a.name == b.name);
  REQUIRE(a.cycles.size() == b.cycles.size());
  CHECK(std::memcmp(a.cycles.data(), b.cycles.data(), a.cycles.size() * sizeof(CycleRecord)) == 0);
  // Field by field: Summary has padding, whose bytes mean nothing.
  CHECK(metric_values(a.summary) == metric_values(b.summary));
  CHECK(a.summary.timed == b.summary.timed);
  CHECK(a.summary.decision_calls == b.summary.decision_calls);
}

// The message of the SimulationError that a contained run of `scenario`'s
// only allocator throws.
std::string contained_failure(const Scenario& scenario) {
  const Trace trace = scenario_trace(scenario, scenario.seed);
  const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
  try {
    (void)simulate_contained(scenario, trace, prepared, scenario.seed, options_with(nullptr));
  } catch (const SimulationError& error) {
    return error.what();
  }
  FAIL("the run did not fail");
  return {};
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("a contained run gives the in-process result, bit for bit, event log included") {
  const Scenario scenario = small_scenario(R"(["local", "auction", "central"])", "", 200);
  const Trace trace = scenario_trace(scenario, scenario.seed);
  for (const AllocatorSpec& spec : scenario.allocators) {
    CAPTURE(spec.name);
    const PreparedAllocator prepared = prepare_allocator(spec);
    std::vector<std::string> log_in;
    std::vector<std::string> log_out{"a line from before"};
    const AllocatorResult in =
        simulate(scenario, trace, prepared, scenario.seed, options_with(&log_in));
    const AllocatorResult out =
        simulate_contained(scenario, trace, prepared, scenario.seed, options_with(&log_out));
    check_same(in, out);
    REQUIRE(!log_in.empty());
    // Appended after what the log held, as in the process itself.
    REQUIRE(log_out.size() == log_in.size() + 1);
    CHECK(std::equal(log_in.begin(), log_in.end(), log_out.begin() + 1));
  }
}

TEST_CASE("a result larger than a socket's buffer comes back whole") {
  // 4,000 cycle records are about 670 kB, three times the default buffer of
  // a Unix socket: the parent must read while the child writes, or both
  // would wait for ever.
  const Scenario scenario = small_scenario(R"(["local"])", "", 4'000);
  const Trace trace = scenario_trace(scenario, scenario.seed);
  const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
  const AllocatorResult in = simulate(scenario, trace, prepared, scenario.seed, options_with({}));
  const AllocatorResult out =
      simulate_contained(scenario, trace, prepared, scenario.seed, options_with({}));
  CHECK(out.cycles.size() == 4'000);
  check_same(in, out);
}

TEST_CASE("a plugin's reported error comes back as the same SimulationError") {
  const Scenario scenario =
      small_scenario(R"(["failing"])", "[failing]\nplugin = \"" + fixture("failing") + "\"\n");
  const Trace trace = scenario_trace(scenario, scenario.seed);
  const PreparedAllocator prepared = prepare_allocator(scenario.allocators.at(0));
  std::string in_process;
  try {
    (void)simulate(scenario, trace, prepared, scenario.seed, options_with({}));
  } catch (const SimulationError& error) {
    in_process = error.what();
  }
  REQUIRE(has(in_process, "deliberate error at cycle 3"));
  CHECK(contained_failure(scenario) == in_process);
}

TEST_CASE("a segmentation fault in robot_turn names the signal, allocator, cycle and robot") {
  const std::string message = contained_failure(crash_scenario("segv", 2));
  CAPTURE(message);
  CHECK(has(message,
            "allocator 'crash' at cycle 5: robot_turn of robot 2 crashed: SIGSEGV (segmentation "
            "fault)"));
  CHECK(has(message, "--in-process"));
}

TEST_CASE("a segmentation fault in answer names the answering robot and the offering one") {
  const std::string message = contained_failure(crash_scenario("answer_segv", 1));
  CAPTURE(message);
  // Robot 0 or 2 offers (whichever first has a task from cycle 5 on).
  const bool from_0 = has(message, ": answer of robot 1 to an offer of robot 0 crashed: SIGSEGV");
  const bool from_2 = has(message, ": answer of robot 1 to an offer of robot 2 crashed: SIGSEGV");
  CHECK(has(message, "allocator 'crash' at cycle "));
  CHECK((from_0 || from_2));
}

TEST_CASE("a crash in on_event, coordinator_turn or end_cycle names that call") {
  CHECK(has(contained_failure(crash_scenario("event_segv", 1)),
            ": on_event (an event of robot 1) crashed: SIGSEGV (segmentation fault)"));
  CHECK(has(contained_failure(crash_scenario("coordinator_segv", -1)),
            "allocator 'crash' at cycle 5: coordinator_turn of area 0 crashed: SIGSEGV"));
  CHECK(has(contained_failure(crash_scenario("end_cycle_segv", -1)),
            "allocator 'crash' at cycle 5: end_cycle crashed: SIGSEGV"));
}

TEST_CASE("abort() and exit() in a plugin fail its run, naming what it did") {
  CHECK(has(contained_failure(crash_scenario("abort", 0)),
            "allocator 'crash' at cycle 5: robot_turn of robot 0 crashed: SIGABRT (aborted)"));
  CHECK(has(contained_failure(crash_scenario("exit0", 1)),
            "allocator 'crash' at cycle 5: robot_turn of robot 1 called exit(0)"));
  CHECK(has(contained_failure(crash_scenario("exit3", 2)),
            "allocator 'crash' at cycle 5: robot_turn of robot 2 called exit(3)"));
}

TEST_CASE("a run killed from outside is RunKilled, which a sweep does not record") {
  const Scenario scenario = crash_scenario("kill", 0);
  const std::string message = contained_failure(scenario);
  CHECK(has(message, "robot_turn of robot 0 was interrupted: its process was killed by SIGKILL"));

  sweep::PointSetup setup;
  setup.scenario = scenario;
  setup.allocators.push_back(prepare_allocator(scenario.allocators.at(0)));
  sweep::Manifest manifest;
  manifest.replications = 1;
  manifest.points.push_back({"0000000000000000", {}, {}, scenario.seed, "0"});
  ContainedRunner runner;
  CHECK_THROWS_AS(sweep::execute(setup, manifest, 0, 0, options_with(nullptr), &runner), RunKilled);
}

TEST_CASE("a sweep records a crashed run as a failed outcome, the others as results") {
  const Scenario scenario = small_scenario(
      R"(["local", "crash"])", "[crash]\nplugin = \"" + fixture("crash") + "\"\nhow = \"abort\"\n");
  sweep::PointSetup setup;
  setup.scenario = scenario;
  for (const AllocatorSpec& spec : scenario.allocators) {
    setup.allocators.push_back(prepare_allocator(spec));
  }
  sweep::Manifest manifest;
  manifest.replications = 1;
  manifest.points.push_back({"0000000000000000", {}, {}, scenario.seed, "0"});
  ContainedRunner runner;
  const sweep::RunRecord contained =
      sweep::execute(setup, manifest, 0, 0, options_with(nullptr), &runner);
  REQUIRE(contained.outcomes.size() == 2);
  CHECK(contained.outcomes[0].ok);
  CHECK_FALSE(contained.outcomes[1].ok);
  CHECK(has(contained.outcomes[1].error, "crashed: SIGABRT (aborted)"));
  // local's outcome is the one of a run in the process itself.
  setup.allocators.pop_back();
  const sweep::RunRecord in_process =
      sweep::execute(setup, manifest, 0, 0, options_with(nullptr), nullptr);
  CHECK(in_process.outcomes[0].values == contained.outcomes[0].values);
}

TEST_CASE("a runner's child serves run after run, draws traces, and is replaced after a crash") {
  const Scenario good = small_scenario(R"(["local", "auction"])", "", 150);
  const Scenario bad = crash_scenario("segv", 1);
  const Scenario failing =
      small_scenario(R"(["failing"])", "[failing]\nplugin = \"" + fixture("failing") + "\"\n");
  std::vector<PreparedAllocator> allocators;
  for (const AllocatorSpec& spec : good.allocators) {
    allocators.push_back(prepare_allocator(spec));
  }
  const PreparedAllocator crash = prepare_allocator(bad.allocators.at(0));
  const PreparedAllocator fails = prepare_allocator(failing.allocators.at(0));
  const Trace bad_trace = scenario_trace(bad, bad.seed);
  const Trace failing_trace = scenario_trace(failing, failing.seed);
  ContainedRunner runner;
  for (const std::uint64_t seed : {11U, 12U}) {
    const Trace trace = generate_trace(good, seed);
    for (const PreparedAllocator& allocator : allocators) {
      CAPTURE(allocator.spec.name);
      const AllocatorResult expected = simulate(good, trace, allocator, seed, options_with({}));
      // The child draws the same trace from the seed.
      check_same(expected, runner.simulate(good, nullptr, seed, allocator, seed, options_with({})));
      // A reported error leaves the child serving; a crash replaces it.
      CHECK_THROWS_AS(
          runner.simulate(failing, &failing_trace, 0, fails, failing.seed, options_with({})),
          SimulationError);
      CHECK_THROWS_WITH_AS(runner.simulate(bad, &bad_trace, 0, crash, bad.seed, options_with({})),
                           doctest::Contains("robot_turn of robot 1 crashed: SIGSEGV"),
                           SimulationError);
      check_same(expected, runner.simulate(good, nullptr, seed, allocator, seed, options_with({})));
    }
  }
}

// Not in AddressSanitizer builds, whose allocator cannot fork from several
// threads (isolation.hpp, kContainedRunsNeedOneThread): the release build
// runs it.
TEST_CASE("contained runs from several threads at once, some crashing, all come back" *
          doctest::skip(kContainedRunsNeedOneThread)) {
  // A child must not keep another runner's socket open (that runner's
  // parent or child would wait for it), and each result must reach its own
  // caller.
  const Scenario good = small_scenario(R"(["local"])", "", 300);
  const Scenario bad = crash_scenario("abort", -1);
  const Trace good_trace = scenario_trace(good, good.seed);
  const Trace bad_trace = scenario_trace(bad, bad.seed);
  const PreparedAllocator local = prepare_allocator(good.allocators.at(0));
  const PreparedAllocator crash = prepare_allocator(bad.allocators.at(0));
  const AllocatorResult expected = simulate(good, good_trace, local, good.seed, options_with({}));
  constexpr int kThreads = 4;
  constexpr int kRuns = 6;
  std::vector<std::vector<AllocatorResult>> results(kThreads);
  std::vector<int> failures(kThreads, 0);
  {
    RunnerPool pool;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int i = 0; i < kRuns; ++i) {
          // Half of the threads fork for each run, the others keep a child.
          if ((t + i) % 3 == 0) {
            try {
              (void)simulate_contained(bad, bad_trace, crash, bad.seed, options_with({}));
            } catch (const SimulationError&) {
              ++failures[static_cast<std::size_t>(t)];
            }
          } else {
            results[static_cast<std::size_t>(t)].push_back(
                t % 2 == 0
                    ? simulate_contained(good, good_trace, local, good.seed, options_with({}))
                    : pool.local().simulate(good, &good_trace, 0, local, good.seed,
                                            options_with({})));
          }
        }
      });
    }
    for (std::thread& thread : threads) {
      thread.join();
    }
  }  // the pool ends its children: none may wait for another's socket
  for (int t = 0; t < kThreads; ++t) {
    int crashes = 0;
    for (int i = 0; i < kRuns; ++i) {
      crashes += (t + i) % 3 == 0 ? 1 : 0;
    }
    CHECK(failures[static_cast<std::size_t>(t)] == crashes);
    CHECK(results[static_cast<std::size_t>(t)].size() == static_cast<std::size_t>(kRuns - crashes));
    for (const AllocatorResult& result : results[static_cast<std::size_t>(t)]) {
      check_same(expected, result);
    }
  }
}

TEST_CASE("call_each_in_child runs the calls in one child and says how far they got") {
  const auto returns = [] {};
  const auto throws = [] { throw std::runtime_error("no such thing"); };
  const auto crashes = [] { std::raise(SIGABRT); };
  // _exit: the status of exit(3) without the test program's destructors in the child.
  const auto exits = [] { ::_exit(3); };
  const auto outcome = [](std::vector<std::function<void()>> bodies) {
    std::vector<ChildCall> calls;
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      calls.push_back({bodies[i], "p" + std::to_string(i), "create"});
    }
    return call_each_in_child(calls);
  };
  SUBCASE("all return") {
    const ChildCallsOutcome all = outcome({returns, returns, returns});
    CHECK(all.all_returned(3));
    CHECK(all.returned == 3);
  }
  SUBCASE("the first that throws stops the child, its message comes back") {
    const ChildCallsOutcome thrown = outcome({returns, throws, returns});
    CHECK(thrown.returned == 1);
    CHECK(thrown.thrown == "no such thing");
    CHECK_FALSE(thrown.died);
  }
  SUBCASE("a death of the first call is its own") {
    const ChildCallsOutcome crashed = outcome({crashes, returns});
    CHECK(crashed.died);
    CHECK(crashed.returned == 0);
    CHECK(crashed.death == "p0: create crashed: SIGABRT (aborted) (to debug it: --in-process)");
    const ChildCallsOutcome exited = outcome({exits});
    CHECK(exited.died);
    CHECK(exited.death == "p0: the plugin called exit(3) during create");
  }
  SUBCASE("a death after other calls is not blamed on anyone yet") {
    const ChildCallsOutcome crashed = outcome({returns, returns, crashes, returns});
    CHECK(crashed.died);
    CHECK(crashed.returned == 2);
    CHECK(crashed.death.empty());
  }
}

TEST_CASE("probes in one child blame a crash on its own allocator, after a check of its own") {
  const std::string crash =
      "[crash]\nplugin = \"" + fixture("crash") + "\"\nhow = \"create_segv\"\n";
  const auto refusal = [](const Scenario& scenario) -> std::string {
    std::vector<PreparedAllocator> prepared;
    for (const AllocatorSpec& spec : scenario.allocators) {
      prepared.push_back(prepare_allocator(spec));
    }
    try {
      probe_allocators(scenario, prepared);
    } catch (const ScenarioError& error) {
      return error.what();
    }
    return "accepted";
  };
  const std::string expected =
      "crash: create crashed: SIGSEGV (segmentation fault) (to debug it: --in-process)";
  CHECK(refusal(small_scenario(R"(["crash", "local"])", crash)).ends_with(expected));
  CHECK(refusal(small_scenario(R"(["local", "auction", "crash"])", crash)).ends_with(expected));
  CHECK(refusal(small_scenario(R"(["local", "auction"])")) == "accepted");
}
