// libFuzzer target: the scenario parser with --set overrides.
//
// Input: a scenario document, optionally followed by a line `#--set` (a
// TOML comment, so every scenario file is an input as it is) and then one
// `--set` assignment per line:
//
//   robots = 4
//   allocators = ["local"]
//   #--set
//   tasks.max_per_cycle=20
//   transfer.range=all
//
// ScenarioError is a refused input. A scenario that is accepted must be
// one the simulator can run: its parts are checked, and the first cycles
// of its trace are generated.
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "harness.hpp"
#include "scenario.hpp"
#include "trace.hpp"

namespace {

constexpr std::string_view kSetMark = "#--set\n";

// The allocators "on the search path": the in-tree plugins.
bool is_allocator(std::string_view name) {
  return name == "local" || name == "auction" || name == "pauction" || name == "central" ||
         name == "dqn";
}

void check_runnable(const mrta::Scenario& scenario) {
  MRTA_FUZZ_CHECK(scenario.cycles >= 1);
  MRTA_FUZZ_CHECK(scenario.warmup >= 0 && scenario.warmup < scenario.cycles);
  MRTA_FUZZ_CHECK(scenario.replications >= 1);
  MRTA_FUZZ_CHECK(!scenario.robots.empty());
  for (const mrta::RobotSpec& robot : scenario.robots) {
    MRTA_FUZZ_CHECK(robot.cpu_capacity > 0 && std::isfinite(robot.cpu_capacity));
    MRTA_FUZZ_CHECK(robot.mem_capacity > 0 && std::isfinite(robot.mem_capacity));
  }
  MRTA_FUZZ_CHECK(scenario.n_areas >= 1);
  MRTA_FUZZ_CHECK(scenario.start_area >= 0 && scenario.start_area < scenario.n_areas);
  MRTA_FUZZ_CHECK(scenario.area_probabilities.size() == static_cast<std::size_t>(scenario.n_areas));
  for (const auto& [a, b] : scenario.area_edges) {
    MRTA_FUZZ_CHECK(a >= 0 && a < scenario.n_areas && b >= 0 && b < scenario.n_areas);
  }
  MRTA_FUZZ_CHECK(scenario.move_period >= 0);
  MRTA_FUZZ_CHECK(!scenario.task_types.empty());
  for (const mrta::TaskType& type : scenario.task_types) {
    const bool fits = std::any_of(
        scenario.robots.begin(), scenario.robots.end(), [&](const mrta::RobotSpec& robot) {
          return type.cpu <= robot.cpu_capacity && type.mem <= robot.mem_capacity;
        });
    MRTA_FUZZ_CHECK(type.cpu > 0 && type.mem > 0 && fits);
  }
  MRTA_FUZZ_CHECK(scenario.min_per_cycle >= 0 && scenario.min_per_cycle <= scenario.max_per_cycle);
  MRTA_FUZZ_CHECK(scenario.execution_time >= 1 && scenario.laxity >= 0);
  MRTA_FUZZ_CHECK(!scenario.allocators.empty());
  for (std::size_t i = 0; i < scenario.allocators.size(); ++i) {
    MRTA_FUZZ_CHECK(!scenario.allocators[i].name.empty());
    for (std::size_t j = 0; j < i; ++j) {
      MRTA_FUZZ_CHECK(scenario.allocators[i].name != scenario.allocators[j].name);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input = mrta::fuzz::text_of(data, size);
  std::string_view document = input;
  mrta::ScenarioOptions options;
  options.is_allocator = is_allocator;
  const auto mark = input.starts_with(kSetMark) ? 0 : input.find("\n" + std::string(kSetMark));
  if (mark != std::string_view::npos) {
    const std::size_t start = mark == 0 ? kSetMark.size() : mark + 1 + kSetMark.size();
    document = input.substr(0, mark == 0 ? 0 : mark + 1);
    std::string_view rest = input.substr(start);
    while (!rest.empty()) {
      const auto newline = rest.find('\n');
      options.overrides.emplace_back(rest.substr(0, newline));
      rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
    }
  }
  mrta::fuzz::run<mrta::ScenarioError>([&] {
    mrta::Scenario scenario = mrta::parse_scenario(document, "fuzz.toml", options);
    check_runnable(scenario);
    // Arrival counts over a whole sawtooth period stay within the bounds.
    for (std::int64_t t = 0; t < 64; ++t) {
      const int n = mrta::arrivals_at(scenario, t);
      MRTA_FUZZ_CHECK(n >= scenario.min_per_cycle && n <= scenario.max_per_cycle);
    }
    // The generator runs on what the parser accepted (a few cycles: the
    // fuzzer is after the parser, not the memory bound of long runs).
    if (scenario.robots.size() <= 4096 && scenario.max_per_cycle <= 4096) {
      scenario.cycles = std::min<std::int64_t>(scenario.cycles, 4);
      const mrta::Trace trace = mrta::generate_trace(scenario, scenario.seed);
      MRTA_FUZZ_CHECK(trace.order.size() == static_cast<std::size_t>(scenario.cycles));
    }
  });
  return 0;
}
