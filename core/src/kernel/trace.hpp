// The environment trace (model section 7): everything random about the
// world, drawn up front from the environment's own stream so that every
// allocator of a run faces exactly the same arrivals, moves and robot orders.
#ifndef MRTA_TRACE_HPP
#define MRTA_TRACE_HPP

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "random.hpp"
#include "scenario.hpp"
#include "workload.hpp"

namespace mrta {

// 32 bytes: a trace holds one per task of the run, so its size matters
// (docs/performance.md, "Memory follows the tasks alive").
struct Arrival {
  int robot = 0;
  std::uint32_t type = 0;  // index into Trace::types (informative)
  double cpu = 0;
  double mem = 0;
  int priority = 1;
  int execution_time = 1;
};

struct Trace {
  std::int64_t cycles = 0;
  int n_robots = 0;
  // The task type names the arrivals refer to, each once.
  std::vector<std::string> types;
  // The index of `name` in types, added when new.
  std::uint32_t type_index(const std::string& name);
  [[nodiscard]] const std::string& type_name(const Arrival& arrival) const {
    return types.at(arrival.type);
  }
  std::vector<std::vector<Arrival>> arrivals;  // per cycle, in arrival order
  std::vector<std::vector<int>> moves;         // per cycle: empty, or new area per robot
  std::vector<std::vector<int>> order;         // per cycle: robots' decision order
};

// A trace of the scenario's size with nothing in it: no arrival, no move,
// and no order row yet.
Trace empty_trace(const Scenario& scenario);

// One cycle of a trace: its arrivals, its moves (empty, or the new area of
// each robot) and the robots' decision order.
struct CycleTrace {
  std::vector<Arrival> arrivals;
  std::vector<int> moves;
  std::vector<int> order;
};

// Draws a trace one cycle at a time, in the order generate_trace does (it
// is built on this), so that a long run need not hold its whole trace:
// memory follows the cycle, not the run (docs/performance.md).
class TraceGenerator {
 public:
  TraceGenerator(const Scenario& scenario, std::uint64_t seed);
  // Draws the next cycle into `out` (whose buffers are reused).
  void next(CycleTrace& out);
  [[nodiscard]] std::int64_t cycle() const { return cycle_; }
  // The workload's tasks, null without `[workload]`.
  [[nodiscard]] const WorkloadTasks* workload() const { return workload_.get(); }

 private:
  const Scenario* scenario_;
  Random random_;
  WeightTable areas_;
  std::int64_t cycle_ = 0;
  // With `[workload]` the arrivals are the file's, and a task without a
  // robot column is given one from its own stream (docs/model.md, "Tasks
  // from a workload file").
  std::shared_ptr<const WorkloadTasks> workload_;
  Random workload_random_;
  std::size_t next_task_ = 0;
};

// Draws the trace from the stream derive_seed(seed, "environment").
// The draws per cycle, in this order: the area of each robot (move cycles
// only), then per arrival its task type, priority and robot, then the robot
// order permutation.
Trace generate_trace(const Scenario& scenario, std::uint64_t seed);

// Whether a generated trace of the scenario would take more than 32 MiB:
// then a run draws it a cycle at a time (simulate_generated) rather than
// hold it for every allocator of the replication (docs/performance.md).
bool draw_as_it_runs(const Scenario& scenario);

// CSV with a version line; see docs/scenarios.md ("Trace files").
void write_trace(const Trace& trace, std::ostream& out);
// Reads and validates a trace against the scenario. Throws ScenarioError
// naming the file and line.
Trace read_trace(const std::filesystem::path& file, const Scenario& scenario);
// The same from a stream; `file` only names it in messages (the fuzzer and
// the tests read traces from memory).
Trace read_trace(std::istream& in, const std::filesystem::path& file, const Scenario& scenario);

// The scenario's trace: read from `trace` if set, else generated.
Trace scenario_trace(const Scenario& scenario, std::uint64_t seed);

}  // namespace mrta

#endif  // MRTA_TRACE_HPP
