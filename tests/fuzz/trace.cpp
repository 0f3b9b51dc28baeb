// libFuzzer target: the trace reader (read_trace) against the fixed
// scenario of trace_scenario.toml.
//
// ScenarioError is a refused input. A trace that is accepted must fit the
// scenario (every row in range, every cycle ordered, moves of all robots or
// none), and write_trace then read_trace must give it back unchanged.
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "harness.hpp"
#include "scenario.hpp"
#include "trace.hpp"
#include "trace_scenario.hpp"

namespace {

const mrta::Scenario& scenario() {
  static const mrta::Scenario parsed = mrta::parse_scenario(kTraceScenario, "trace_scenario.toml");
  return parsed;
}

void check_fits(const mrta::Trace& trace, const mrta::Scenario& s) {
  const auto robots = static_cast<std::size_t>(s.robots.size());
  MRTA_FUZZ_CHECK(trace.cycles == s.cycles && trace.n_robots == static_cast<int>(robots));
  MRTA_FUZZ_CHECK(trace.arrivals.size() == static_cast<std::size_t>(s.cycles));
  MRTA_FUZZ_CHECK(trace.moves.size() == trace.arrivals.size());
  MRTA_FUZZ_CHECK(trace.order.size() == trace.arrivals.size());
  for (std::size_t t = 0; t < trace.order.size(); ++t) {
    std::vector<int> order = trace.order[t];
    std::sort(order.begin(), order.end());
    MRTA_FUZZ_CHECK(order.size() == robots);
    for (std::size_t r = 0; r < robots; ++r) {
      MRTA_FUZZ_CHECK(order[r] == static_cast<int>(r));
    }
    MRTA_FUZZ_CHECK(trace.moves[t].empty() || trace.moves[t].size() == robots);
    for (const int area : trace.moves[t]) {
      MRTA_FUZZ_CHECK(area >= 0 && area < s.n_areas);
    }
    for (const mrta::Arrival& a : trace.arrivals[t]) {
      MRTA_FUZZ_CHECK(a.robot >= 0 && a.robot < static_cast<int>(robots));
      MRTA_FUZZ_CHECK(a.cpu > 0 && a.mem > 0 && a.priority >= 1 && a.priority <= 3);
      MRTA_FUZZ_CHECK(a.execution_time >= 1);
      MRTA_FUZZ_CHECK(std::any_of(s.robots.begin(), s.robots.end(), [&](const mrta::RobotSpec& r) {
        return a.cpu <= r.cpu_capacity && a.mem <= r.mem_capacity;
      }));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const mrta::Scenario& s = scenario();
  mrta::fuzz::run<mrta::ScenarioError>([&] {
    std::istringstream in{std::string(mrta::fuzz::text_of(data, size))};
    const mrta::Trace trace = mrta::read_trace(in, "fuzz.csv", s);
    check_fits(trace, s);
    std::ostringstream written;
    mrta::write_trace(trace, written);
    std::istringstream again(written.str());
    mrta::Trace reread;
    try {
      reread = mrta::read_trace(again, "written.csv", s);
    } catch (const mrta::ScenarioError& error) {
      mrta::fuzz::finding(error.what());  // an accepted trace, written back, is refused
    }
    std::ostringstream rewritten;
    mrta::write_trace(reread, rewritten);
    MRTA_FUZZ_CHECK(rewritten.str() == written.str());
  });
  return 0;
}
