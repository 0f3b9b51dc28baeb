// Movement (docs/model.md, "Movement"): the cost of the random-waypoint
// step, the neighbour grid and the neighbour queries as the fleet grows at a
// constant density (the mobility scenario's: 20 robots per 200 m x 200 m,
// range 45 m, about 3.5 robots in range), and of whole runs with it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "mobility.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"

namespace {

mrta::MobilitySpec spec_for(std::int64_t robots) {
  mrta::MobilitySpec m;
  m.enabled = true;
  m.width = m.height = 200.0 * std::sqrt(static_cast<double>(robots) / 20.0);
  m.speed_min = 1;
  m.speed_max = 5;
  m.pause = 5;
  m.range = 45;
  return m;
}

// One cycle of what a run does with mobility on, without the tasks: every
// robot moves, the grid is built again, and every robot asks who is in
// range (as an auction's offers do). Items are robots.
void BM_Mobility(benchmark::State& state) {
  const std::int64_t robots = state.range(0);
  mrta::Mobility mobility(spec_for(robots), static_cast<int>(robots), 1);
  std::vector<int> out;
  std::int64_t t = 0;
  std::size_t found = 0;
  for (auto _ : state) {
    mobility.advance_to(++t);
    mobility.rebuild();
    for (int r = 0; r < robots; ++r) {
      mobility.robots_in_range(r, out);
      found += out.size();
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["neighbours"] = benchmark::Counter(
      static_cast<double>(found) / static_cast<double>(state.iterations() * robots));
  state.SetItemsProcessed(state.iterations() * robots);
}
BENCHMARK(BM_Mobility)->Arg(20)->Arg(1'000)->Arg(10'000)->Unit(benchmark::kMicrosecond);

// The same queries by a scan of the fleet, for comparison (quadratic).
void BM_MobilityBrute(benchmark::State& state) {
  const std::int64_t robots = state.range(0);
  mrta::Mobility mobility(spec_for(robots), static_cast<int>(robots), 1);
  std::vector<int> out;
  std::int64_t t = 0;
  for (auto _ : state) {
    mobility.advance_to(++t);
    for (int r = 0; r < robots; ++r) {
      mobility.robots_in_range_brute(r, out);
      benchmark::DoNotOptimize(out.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * robots);
}
BENCHMARK(BM_MobilityBrute)->Arg(20)->Arg(1'000)->Arg(10'000)->Unit(benchmark::kMicrosecond);

// Whole runs of scenarios/mobility.toml scaled to `robots` (the same
// density, one task per robot per cycle), 100 cycles. Items are
// robot-cycles, as in BM_Fleet.
void BM_MobilityRun(benchmark::State& state, const char* allocator) {
  const std::int64_t robots = state.range(0);
  const std::string n = std::to_string(robots);
  const mrta::MobilitySpec m = spec_for(robots);
  mrta::ScenarioOptions options;
  options.overrides = {"robots=" + n,
                       "tasks.min_per_cycle=" + n,
                       "tasks.max_per_cycle=" + n,
                       "mobility.width=" + std::to_string(m.width),
                       "mobility.height=" + std::to_string(m.height),
                       "cycles=100",
                       "warmup=0"};
  const mrta::Scenario scenario =
      mrta::load_scenario(std::string(MRTASIM_SOURCE_DIR) + "/scenarios/mobility.toml", options);
  const mrta::Trace trace = mrta::scenario_trace(scenario, scenario.seed);
  mrta::AllocatorSpec spec;
  spec.name = allocator;
  spec.plugin = allocator;
  const mrta::PreparedAllocator prepared = mrta::prepare_allocator(spec);
  mrta::RunOptions run_options;
  run_options.timing = false;
  for (auto _ : state) {
    auto result = mrta::simulate(scenario, trace, prepared, scenario.seed, run_options);
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(state.iterations() * robots * scenario.cycles);
}
BENCHMARK_CAPTURE(BM_MobilityRun, local, "local")
    ->Arg(20)
    ->Arg(1'000)
    ->Arg(10'000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MobilityRun, auction, "auction")
    ->Arg(20)
    ->Arg(1'000)
    ->Arg(10'000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
