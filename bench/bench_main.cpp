// Google Benchmark suite: `mrtasim_bench --benchmark_filter=...`.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "child_cpu.hpp"
#include "isolation.hpp"
#include "kernel.hpp"
#include "resident.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "sweep.hpp"
#include "trace.hpp"

namespace {

const std::string kBaseline = std::string(MRTASIM_SOURCE_DIR) + "/scenarios/baseline.toml";

// What a run of the baseline (with `overrides`) by one allocator needs: its
// trace, drawn once, and options without wall-clock timing or invariants.
struct BaselineSetup {
  mrta::Scenario scenario;
  mrta::Trace trace;
  mrta::PreparedAllocator prepared;
  mrta::RunOptions options;
};
BaselineSetup baseline_setup(const char* allocator, std::vector<std::string> overrides = {}) {
  mrta::ScenarioOptions scenario_options;
  scenario_options.overrides = std::move(overrides);
  BaselineSetup setup;
  setup.scenario = mrta::load_scenario(kBaseline, scenario_options);
  setup.trace = mrta::scenario_trace(setup.scenario, setup.scenario.seed);
  mrta::AllocatorSpec spec;
  spec.name = allocator;
  spec.plugin = allocator;
  setup.prepared = mrta::prepare_allocator(spec);
  setup.options.timing = false;
  setup.options.check_invariants = false;
  return setup;
}

// What a baseline run does, counted in one untimed run with the event log
// and the warm-up at 0 (so that the window's message count is the run's):
// a task decision is a start (not a landing), a postponement or a failure
// (each failure is a postponement at the deadline); an answer is a message
// that is neither an offer (one per transfer attempt) nor an award.
struct Operations {
  double decisions = 0, answers = 0, events = 0;
};
Operations count_operations(const char* allocator) {
  BaselineSetup setup = baseline_setup(allocator, {"warmup=0"});
  std::vector<std::string> log;
  setup.options.event_log = &log;
  const auto result = mrta::simulate(setup.scenario, setup.trace, setup.prepared,
                                     setup.scenario.seed, setup.options);
  Operations ops;
  double transfers = 0;
  for (const std::string& line : log) {
    const bool start = line.find(" start ") != std::string::npos;
    const bool postpone = line.find(" postpone ") != std::string::npos;
    const bool fail = line.find(" fail ") != std::string::npos;
    transfers += line.find(" transfer ") != std::string::npos ? 1 : 0;
    ops.decisions += start || postpone || fail ? 1 : 0;
  }
  ops.decisions -= transfers;  // each transfer's landing is a start
  const auto& s = result.summary;
  const double offers =
      static_cast<double>(s.transfers_succeeded + s.transfers_failed + s.own_wins);
  ops.answers =
      static_cast<double>(s.messages) - offers - static_cast<double>(s.transfers_succeeded);
  ops.events = static_cast<double>(log.size());
  return ops;
}

// One whole baseline run (800 cycles, 7 robots) of one allocator, without
// wall-clock timing of the decisions. The trace is drawn once.
enum class Where { InProcess, Contained, Forked };
void baseline_run(benchmark::State& state, const char* allocator, Where where) {
  const BaselineSetup setup = baseline_setup(allocator);
  const mrta::Scenario& scenario = setup.scenario;
  const mrta::Trace& trace = setup.trace;
  const mrta::PreparedAllocator& prepared = setup.prepared;
  const mrta::RunOptions& options = setup.options;
  const double children_before = children_cpu_ms();
  std::optional<mrta::ContainedRunner> runner;
  runner.emplace();
  for (auto _ : state) {
    auto result = where == Where::InProcess
                      ? mrta::simulate(scenario, trace, prepared, scenario.seed, options)
                  : where == Where::Contained
                      ? runner->simulate(scenario, &trace, 0, prepared, scenario.seed, options)
                      : mrta::simulate_contained(scenario, trace, prepared, scenario.seed, options);
    benchmark::DoNotOptimize(result);
  }
  runner.reset();  // reaps the child: its CPU time counts from now
  state.SetItemsProcessed(state.iterations() * scenario.cycles);
  if (where == Where::InProcess) {
    // Per operation: the run's CPU time over its decisions (and answers).
    const Operations ops = count_operations(allocator);
    const auto per = [&](double count) {
      return benchmark::Counter(count * static_cast<double>(state.iterations()),
                                benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    };
    state.counters["decisions"] = ops.decisions;
    state.counters["s_per_decision"] = per(ops.decisions);
    if (ops.answers > 0) {
      state.counters["answers"] = ops.answers;
      state.counters["s_per_answer"] = per(ops.answers);
    }
  }
  if (where != Where::InProcess) {
    // The CPU column is this process's; the simulation ran in the child.
    state.counters["child_cpu_ms"] = benchmark::Counter((children_cpu_ms() - children_before) /
                                                        static_cast<double>(state.iterations()));
  }
}
void BM_BaselineRun(benchmark::State& state, const char* allocator) {
  baseline_run(state, allocator, Where::InProcess);
}
BENCHMARK_CAPTURE(BM_BaselineRun, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, auction, "auction")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, pauction, "pauction")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, central, "central")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, dqn, "dqn")->Unit(benchmark::kMillisecond);
// The same with wall-clock decision timing (--timing, on by default in
// `mrtasim run`): its cost over BM_BaselineRun must stay within 5 %.
void BM_BaselineRunTimed(benchmark::State& state, const char* allocator) {
  BaselineSetup s = baseline_setup(allocator);
  s.options.timing = true;
  for (auto _ : state) {
    auto result = mrta::simulate(s.scenario, s.trace, s.prepared, s.scenario.seed, s.options);
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(state.iterations() * s.scenario.cycles);
}
BENCHMARK_CAPTURE(BM_BaselineRunTimed, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRunTimed, auction, "auction")->Unit(benchmark::kMillisecond);

// The baseline run with `cycles` cycles (the warm-up kept at 300): its
// cost must grow linearly in the cycles (docs/performance.md, "Linear in
// the horizon"). Items are cycles, so items/s stays flat when it does.
// The resident memory the runs added at their peak (bench/resident.hpp),
// as the counter `run_peak_mib`, when the system can measure it.
void report_added_resident(benchmark::State& state, const bench::AddedResident& added) {
  if (const auto mib = added.peak_mib()) {
    state.counters["run_peak_mib"] = *mib;
  }
}

void BM_Horizon(benchmark::State& state, const char* allocator) {
  const BaselineSetup s = baseline_setup(allocator, {"cycles=" + std::to_string(state.range(0))});
  const bench::AddedResident added;
  for (auto _ : state) {
    auto result = mrta::simulate(s.scenario, s.trace, s.prepared, s.scenario.seed, s.options);
    benchmark::DoNotOptimize(result);
  }
  report_added_resident(state, added);
  state.SetItemsProcessed(state.iterations() * s.scenario.cycles);
}
BENCHMARK_CAPTURE(BM_Horizon, local, "local")
    ->Arg(800)
    ->Arg(8'000)
    ->Arg(80'000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Horizon, auction, "auction")
    ->Arg(800)
    ->Arg(8'000)
    ->Arg(80'000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Horizon, central, "central")
    ->Arg(800)
    ->Arg(8'000)
    ->Arg(80'000)
    ->Unit(benchmark::kMillisecond);

// The baseline with `robots` robots at its flat load of one task per robot
// per cycle, and as many robots per area as the baseline (7 robots in 3
// areas: areas.count = robots * 3 / 7, with the default mobility, the
// published one for 3 areas and uniform above). Its cost must grow
// linearly in the robots (docs/performance.md, "Linear in the fleet").
// kFleetCycles cycles at every size, not 800: the largest fleets would
// otherwise hold tens of millions of tasks. Every robot starts in area 0
// until the first move, which for a large fleet is one crowded area, so
// the trace moves the robots to the areas of their first move at t = 0
// already: robots per area stay constant from the first cycle. Items are
// robot-cycles, so items/s stays flat when the cost is linear.
constexpr std::int64_t kFleetCycles = 100;
void BM_Fleet(benchmark::State& state, const char* allocator) {
  const std::int64_t robots = state.range(0);
  const std::string n = std::to_string(robots);
  BaselineSetup s = baseline_setup(
      allocator, {"robots=" + n, "tasks.min_per_cycle=" + n, "tasks.max_per_cycle=" + n,
                  "areas={count=" + std::to_string(robots * 3 / 7) + "}",
                  "cycles=" + std::to_string(kFleetCycles), "warmup=0"});
  s.trace.moves[0] = s.trace.moves[static_cast<std::size_t>(s.scenario.move_period)];
  const bench::AddedResident added;
  for (auto _ : state) {
    auto result = mrta::simulate(s.scenario, s.trace, s.prepared, s.scenario.seed, s.options);
    benchmark::DoNotOptimize(result);
  }
  report_added_resident(state, added);
  state.SetItemsProcessed(state.iterations() * robots * s.scenario.cycles);
}
void fleet_sizes(benchmark::internal::Benchmark* b) {
  for (const std::int64_t robots : {7, 70, 700, 7'000, 70'000}) {
    b->Arg(robots);
  }
}
BENCHMARK_CAPTURE(BM_Fleet, local, "local")->Apply(fleet_sizes)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fleet, auction, "auction")->Apply(fleet_sizes)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fleet, central, "central")->Apply(fleet_sizes)->Unit(benchmark::kMillisecond);

// The same in a runner's child process, as `mrtasim run` and `sweep` do it
// by default: the difference is the cost of the isolation (the result sent
// back through a socket). Wall time: the CPU time is the child's.
void BM_BaselineRunContained(benchmark::State& state, const char* allocator) {
  baseline_run(state, allocator, Where::Contained);
}
BENCHMARK_CAPTURE(BM_BaselineRunContained, local, "local")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BaselineRunContained, dqn, "dqn")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
// A fork per run (simulate_contained): why a runner keeps its child.
void BM_BaselineRunForked(benchmark::State& state, const char* allocator) {
  baseline_run(state, allocator, Where::Forked);
}
BENCHMARK_CAPTURE(BM_BaselineRunForked, local, "local")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One run of a sweep of the baseline as a worker does it (docs/sweeps.md):
// draw the replication's trace, run the allocator(s), serialize the run
// file (not written: the disk is not what is measured). Its rate is the
// campaign throughput in runs per second per core; "all" is a run of the
// baseline's five allocators, the unit of a sweep of the baseline.
void BM_SweepRun(benchmark::State& state, const char* allocator) {
  const std::string all = "all";
  mrta::ScenarioOptions options;
  if (allocator != all) {
    options.overrides.push_back(std::string("allocators=[\"") + allocator + "\"]");
  }
  mrta::sweep::PointSetup setup;
  setup.scenario = mrta::load_scenario(kBaseline, options);
  for (const mrta::AllocatorSpec& spec : setup.scenario.allocators) {
    setup.allocators.push_back(mrta::prepare_allocator(spec));
  }
  mrta::sweep::Manifest manifest;
  manifest.replications = 1'000'000;
  manifest.points.push_back({"0000000000000000", {}, {}, setup.scenario.seed, "0"});
  mrta::RunOptions run_options;
  run_options.timing = false;
  run_options.check_invariants = false;
  std::size_t replication = 0;
  // As a sweep's thread does it: the runs in the thread's child process.
  mrta::ContainedRunner runner;
  for (auto _ : state) {
    // A new replication each time: each run draws its own trace.
    const std::string text = mrta::sweep::serialize(
        mrta::sweep::execute(setup, manifest, 0, replication++, run_options, &runner));
    benchmark::DoNotOptimize(text.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_SweepRun, local, "local")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SweepRun, auction, "auction")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SweepRun, pauction, "pauction")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SweepRun, central, "central")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SweepRun, dqn, "dqn")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SweepRun, all, "all")->Unit(benchmark::kMillisecond)->UseRealTime();

// Drawing the environment trace of the baseline.
void BM_BaselineTrace(benchmark::State& state) {
  const mrta::Scenario scenario = mrta::load_scenario(kBaseline);
  for (auto _ : state) {
    auto trace = mrta::generate_trace(scenario, scenario.seed);
    benchmark::DoNotOptimize(trace);
  }
}
BENCHMARK(BM_BaselineTrace)->Unit(benchmark::kMicrosecond);

// The kernel alone: schedule and run events.
void BM_KernelEvents(benchmark::State& state) {
  for (auto _ : state) {
    mrta::EventQueue queue;
    std::int64_t sum = 0;
    for (int i = 0; i < 10000; ++i) {
      queue.schedule(i % 100, i % 6, [&sum, i] { sum += i; });
    }
    queue.run_until(1000);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * 10000);
}
BENCHMARK(BM_KernelEvents);

}  // namespace

// The benchmarks link the library statically, so its default plugin folder
// (relative to the library file, here this binary) is not the build's: the
// in-tree plugins are put first on MRTASIM_PLUGIN_PATH.
int main(int argc, char** argv) {
  std::string path = MRTASIM_PLUGIN_BUILD_DIR;
  if (const char* extra = std::getenv("MRTASIM_PLUGIN_PATH")) {
    path += std::string(":") + extra;
  }
  setenv("MRTASIM_PLUGIN_PATH", path.c_str(), 1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
