// libFuzzer target: the workload reader (read_workload, docs/scenarios.md,
// "Workload files") against a fixed scenario with every column mapped, a
// priority map and units that make fractions.
//
// ScenarioError is a refused input. A file that is accepted gives tasks that
// fit the scenario: each in a cycle of the run, in cycle order, with needs
// > 0 that some robot holds, a priority 1..3, an execution time 1..2^20, a
// robot of the fleet and a known type; and every data row is a task or is
// counted beyond the run.
#include <algorithm>
#include <sstream>
#include <string>

#include "harness.hpp"
#include "scenario.hpp"
#include "workload.hpp"

namespace {

const mrta::Scenario& scenario() {
  static const mrta::Scenario parsed = mrta::parse_scenario(R"(
cycles = 50
warmup = 0
[robots]
count = 3
cpu = [100, 60, 150]
mem = [100, 120, 40]
[workload]
file = "fuzz.csv"
arrival_offset = 10
arrival_unit = 0.5
duration_unit = 0.3
duration_rounding = "round"
cpu_scale = 100
mem_scale = 50
[workload.columns]
arrival = "t"
cpu = "c"
mem = "m"
duration = "d"
priority = "p"
robot = "r"
type = "k"
[workload.priorities]
1 = [9, 11]
2 = [2, 8.5]
3 = 0
)",
                                                            "workload_fuzz.toml");
  return parsed;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const mrta::Scenario& s = scenario();
  mrta::fuzz::run<mrta::ScenarioError>([&] {
    std::istringstream in{std::string(mrta::fuzz::text_of(data, size))};
    const auto tasks = mrta::read_workload(in, "fuzz.csv", s);
    MRTA_FUZZ_CHECK(tasks->rows == tasks->tasks.size() + tasks->beyond);
    std::int64_t previous = 0;
    for (const mrta::WorkloadTask& task : tasks->tasks) {
      MRTA_FUZZ_CHECK(task.cycle >= previous && task.cycle < s.cycles);
      previous = task.cycle;
      MRTA_FUZZ_CHECK(task.cpu > 0 && task.mem > 0);
      MRTA_FUZZ_CHECK(std::any_of(s.robots.begin(), s.robots.end(), [&](const mrta::RobotSpec& r) {
        return task.cpu <= r.cpu_capacity && task.mem <= r.mem_capacity;
      }));
      MRTA_FUZZ_CHECK(task.priority >= 1 && task.priority <= 3);
      MRTA_FUZZ_CHECK(task.execution_time >= 1 && task.execution_time <= (1 << 20));
      MRTA_FUZZ_CHECK(task.robot >= 0 && task.robot < static_cast<int>(s.robots.size()));
      MRTA_FUZZ_CHECK(task.type < tasks->types.size());
    }
  });
  return 0;
}
