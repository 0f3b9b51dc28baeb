// Google Benchmark suite: `mrtasim_bench --benchmark_filter=...`.
#include <benchmark/benchmark.h>

#include <string>

#include "kernel.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"

namespace {

const std::string kBaseline = std::string(MRTASIM_SOURCE_DIR) + "/scenarios/baseline.toml";

// One whole baseline run (800 cycles, 7 robots) of one allocator, without
// wall-clock timing of the decisions. The trace is drawn once.
void BM_BaselineRun(benchmark::State& state, const char* allocator) {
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
    auto result = mrta::simulate(scenario, trace, prepared, scenario.seed, options);
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(state.iterations() * scenario.cycles);
}
BENCHMARK_CAPTURE(BM_BaselineRun, local, "local")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BaselineRun, dqn, "dqn")->Unit(benchmark::kMillisecond);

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
