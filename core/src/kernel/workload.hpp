// Tasks from a CSV of real tasks (docs/scenarios.md, "Workload files";
// docs/model.md, "Tasks from a workload file"): the rows of `[workload]`'s
// file, converted to cycles and capacity units and checked against the
// fleet before anything runs, then held once, compactly, for every
// replication and allocator (the trace generator reads them cycle by cycle).
#ifndef MRTA_WORKLOAD_HPP
#define MRTA_WORKLOAD_HPP

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "scenario.hpp"

namespace mrta {

// 40 bytes per task of the run: a file of millions of rows stays a few
// hundred MB, held once.
struct WorkloadTask {
  std::int64_t cycle = 0;
  double cpu = 0;  // capacity % (after cpu_scale)
  double mem = 0;
  std::int32_t execution_time = 1;
  std::int32_t robot = -1;  // -1: drawn from the "workload" stream
  std::uint32_t type = 0;   // index into WorkloadTasks::types
  std::uint8_t priority = 1;
};

struct WorkloadTasks {
  std::string key;                // workload_key() of the spec it was read with
  std::vector<RobotSpec> robots;  // the fleet its rows were checked against
  std::int64_t cycles = 0;        // rows from this cycle on are not held
  std::vector<std::string> types;
  std::vector<WorkloadTask> tasks;  // by cycle, in file order within a cycle
  std::uint64_t rows = 0;           // data rows of the file
  std::uint64_t beyond = 0;         // of them, at or after `cycles` (ignored)
};

// The spec's fields that decide what is read, as text (its `where` and
// `tasks` left out).
std::string workload_key(const WorkloadSpec& spec);

// The unit conversions, for one value. The quotient is snapped to an
// integer within 1e-9 (relative) of it first, so that 0.3 / 0.1 is 3.
// arrival_cycle: floor((value - arrival_offset) / arrival_unit).
// execution_cycles: duration / duration_unit, rounded by duration_rounding
// ("round": halves up), then at least 1. Both are doubles: the caller
// checks the range.
double arrival_cycle(double value, const WorkloadSpec& spec);
double execution_cycles(double duration, const WorkloadSpec& spec);

// Reads and checks scenario.workload's file against the scenario (its
// robots, its cycles). Throws ScenarioError "file:line: column NAME
// (workload.columns.KEY): what is wrong".
std::shared_ptr<const WorkloadTasks> read_workload(const Scenario& scenario);
// The same from a stream; `file` only names it in messages.
std::shared_ptr<const WorkloadTasks> read_workload(std::istream& in,
                                                   const std::filesystem::path& file,
                                                   const Scenario& scenario);

// Whether `tasks` were read with the scenario's workload spec and fleet,
// for at least its cycles.
bool workload_matches(const WorkloadTasks& tasks, const Scenario& scenario);

// The tasks of the scenario's workload: scenario.workload.tasks when they
// were read with this spec and fleet for at least its cycles, else read now.
// Null without a workload.
std::shared_ptr<const WorkloadTasks> workload_for(const Scenario& scenario);

// Reads the workload once into scenario.workload.tasks (no-op without one),
// so that every run of the scenario shares it; before anything runs, so a
// bad row is bad input.
void attach_workload(Scenario& scenario);

}  // namespace mrta

#endif  // MRTA_WORKLOAD_HPP
