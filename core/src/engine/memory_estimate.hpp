// How much memory a run will need, estimated from the scenario before
// anything is allocated, so that a size that would exhaust the machine
// (cycles = 1e9, replications = 1e12, ...) is bad input naming the key
// instead of std::bad_alloc or a machine swapping to death
// (docs/scenarios.md, "Memory").
#ifndef MRTA_MEMORY_ESTIMATE_HPP
#define MRTA_MEMORY_ESTIMATE_HPP

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <mrta/engine.hpp>

#include "scenario.hpp"

namespace mrta {

// How the command holds what the runs make.
struct MemoryPlan {
  enum class Command {
    Run,    // `mrtasim run`: every (replication, allocator) result with its
            // per-cycle records, and the result files' text, held until written
    Sweep,  // `mrtasim sweep`: each (point, replication) run reduced to its summaries
    Trace,  // `mrtasim trace`: one trace and its CSV text
  };
  Command command = Command::Run;
  std::uint64_t replications = 1;
  std::uint64_t allocators = 1;
  // Simulations that run at once (threads); each holds its own state and,
  // for a generated trace, its replication's trace.
  std::uint64_t concurrent = 1;
  // Size of the trace file when the scenario reads one (`trace`), which
  // bounds its arrivals; 0 for a generated trace.
  std::uint64_t trace_file_bytes = 0;
  // Sweep: points whose setups each hold a copy of the file trace.
  std::uint64_t points = 1;
};

// The estimated peak, in bytes (saturating at UINT64_MAX). An estimate: the
// host's own structures (traces, per-cycle records, task tables, decision
// times, the per-area lists, result slots, seeds and the output text) with
// vectors at up to twice their size while they grow; not the allocators'
// own memory (e.g. a learner's replay buffer).
std::uint64_t estimate_memory(const Scenario& scenario, const MemoryPlan& plan);

// The scenario key that drives the estimate most: the one whose default
// (cycles 800, replications 1, robots 7, tasks.max_per_cycle 12,
// areas.count 3) lowers it the most. One of "cycles", "replications",
// "robots", "tasks.max_per_cycle", "areas.count".
std::string memory_key(const Scenario& scenario, const MemoryPlan& plan);

// Half the physical memory (sysconf), the default of --max-memory; nullopt
// when it cannot be read.
std::optional<std::uint64_t> physical_memory_half();

// How a MemoryPlan's run holds its results, for `run`/`check`: the
// scenario's replications (or `replications`), allocators, threads and trace
// file size.
MemoryPlan run_plan(const Scenario& scenario, std::int64_t replications, std::size_t jobs);

// Throws ScenarioError when the plan's estimate is above `limit`, naming the
// key that drives it (at its place in the scenario, or `replications_where`
// for the replications when they were given elsewhere), what the run would
// need and the limit.
void check_memory(const Scenario& scenario, const MemoryPlan& plan, std::uint64_t limit,
                  const std::string& replications_where = "");

}  // namespace mrta

#endif  // MRTA_MEMORY_ESTIMATE_HPP
