// Google Benchmark suite: `mrtasim_bench --benchmark_filter=...`.
#include <benchmark/benchmark.h>

#include <string>

#include "isolation.hpp"
#include "kernel.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "sweep.hpp"
#include "trace.hpp"

namespace {

const std::string kBaseline = std::string(MRTASIM_SOURCE_DIR) + "/scenarios/baseline.toml";

// One whole baseline run (800 cycles, 7 robots) of one allocator, without
// wall-clock timing of the decisions. The trace is drawn once.
void baseline_run(benchmark::State& state, const char* allocator, mrta::Isolation isolation) {
  const mrta::Scenario scenario = mrta::load_scenario(kBaseline);
  const mrta::Trace trace = mrta::scenario_trace(scenario, scenario.seed);
  mrta::AllocatorSpec spec;
  spec.name = allocator;
  spec.plugin = allocator;
  const mrta::PreparedAllocator prepared = mrta::prepare_allocator(spec);
  mrta::RunOptions options;
  options.timing = false;
  options.check_invariants = false;
  for (auto _ : state) {
    auto result = mrta::simulate(scenario, trace, prepared, scenario.seed, options, isolation);
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(state.iterations() * scenario.cycles);
}
void BM_BaselineRun(benchmark::State& state, const char* allocator) {
  baseline_run(state, allocator, mrta::Isolation::InProcess);
}
BENCHMARK_CAPTURE(BM_BaselineRun, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, dqn, "dqn")->Unit(benchmark::kMillisecond);
// The same in a child process, as `mrtasim run` does it by default: the
// difference is the cost of the isolation (a fork, a pipe, a wait).
void BM_BaselineRunContained(benchmark::State& state, const char* allocator) {
  baseline_run(state, allocator, mrta::Isolation::ChildProcess);
}
BENCHMARK_CAPTURE(BM_BaselineRunContained, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRunContained, dqn, "dqn")->Unit(benchmark::kMillisecond);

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
  for (auto _ : state) {
    // A new replication each time: each run draws its own trace.
    const std::string text = mrta::sweep::serialize(
        mrta::sweep::execute(setup, manifest, 0, replication++, run_options));
    benchmark::DoNotOptimize(text.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_SweepRun, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SweepRun, auction, "auction")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SweepRun, pauction, "pauction")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SweepRun, central, "central")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SweepRun, dqn, "dqn")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SweepRun, all, "all")->Unit(benchmark::kMillisecond);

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

BENCHMARK_MAIN();
