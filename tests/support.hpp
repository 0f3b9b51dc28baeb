// Helpers shared by the unit tests: scenarios from text, hand-built traces,
// and running an allocator plugin on them with the event log on.
#ifndef MRTA_TESTS_SUPPORT_HPP
#define MRTA_TESTS_SUPPORT_HPP

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"

namespace mrta::test {

inline Scenario scenario_from(const std::string& toml) {
  return parse_scenario(toml, "test.toml");
}

// A trace with no arrivals, no moves and robots deciding in id order; tests
// then add the arrivals and moves they need.
inline Trace empty_trace(const Scenario& scenario) {
  Trace trace = mrta::empty_trace(scenario);
  trace.types = {"X"};
  trace.order.assign(trace.order.size(), std::vector<int>(scenario.robots.size()));
  for (auto& order : trace.order) {
    std::iota(order.begin(), order.end(), 0);
  }
  return trace;
}

inline Arrival task(int robot, double cpu, double mem, int priority, int execution_time = 4) {
  Arrival a;
  a.robot = robot;
  a.type = 0;  // the test traces' one type name (empty_trace below)
  a.cpu = cpu;
  a.mem = mem;
  a.priority = priority;
  a.execution_time = execution_time;
  return a;
}

struct Outcome {
  AllocatorResult result;
  std::vector<std::string> log;

  [[nodiscard]] bool logged(const std::string& line) const {
    return std::find(log.begin(), log.end(), line) != log.end();
  }
  [[nodiscard]] std::size_t count(const std::string& fragment) const {
    return static_cast<std::size_t>(
        std::count_if(log.begin(), log.end(),
                      [&](const std::string& l) { return l.find(fragment) != std::string::npos; }));
  }
};

// Runs `allocator` (a plugin name found next to the test binary, or a path)
// with invariants checked after every cycle.
inline Outcome run_allocator(const Scenario& scenario, const Trace& trace,
                             const std::string& allocator, std::vector<Param> params = {}) {
  AllocatorSpec spec;
  spec.name = allocator;
  spec.plugin = allocator;
  spec.params = std::move(params);
  const PreparedAllocator prepared = prepare_allocator(spec);
  Outcome outcome;
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  options.event_log = &outcome.log;
  outcome.result = simulate(scenario, trace, prepared, scenario.seed, options);
  return outcome;
}

}  // namespace mrta::test

#endif  // MRTA_TESTS_SUPPORT_HPP
