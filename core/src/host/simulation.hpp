// One allocator on one trace: the kernel, the world, the plugin instance and
// the host services of mrta/policy.h. The entry header of the host's run
// code: simulate() is the cycle driver (cycle_driver.cpp) over the ABI
// adapter (host_services.cpp); the preparation of an allocator is
// allocator_setup.cpp.
#ifndef MRTA_SIMULATION_HPP
#define MRTA_SIMULATION_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <mrta/engine.hpp>
#include <mrta/results.hpp>

#include "metrics.hpp"
#include "plugin.hpp"
#include "scenario.hpp"
#include "trace.hpp"

#include "errors.hpp"

namespace mrta {

struct RunPosition;  // run_position.hpp

struct RunOptions {
#ifdef NDEBUG
  bool check_invariants = false;
#else
  bool check_invariants = true;
#endif
  bool timing = true;  // wall-clock decision times (the only non-deterministic output)
  // Every cycle's record in the result (AllocatorResult::cycles), for the
  // per-cycle outputs; without, only the summary (208 bytes a cycle less:
  // a sweep's run files hold the summary only).
  bool keep_cycles = true;
  // When set, one line per task event is appended, e.g.
  // "t=3 start task=5 robot=2 prio=1" (see docs/scenarios.md, "Event log").
  std::vector<std::string>* event_log = nullptr;
  // When set, kept up to date with the cycle and the plugin call in
  // progress (a run in a child process reports where it died from it).
  RunPosition* position = nullptr;
  // When set, checked before every cycle: a cancelled run throws
  // RunCancelled (mrta::CancellationToken::cancel()).
  const CancellationToken::State* cancel = nullptr;
};

// An allocator whose plugin is found, loaded and whose parameters were
// checked against the plugin's declared ones.
struct PreparedAllocator {
  AllocatorSpec spec;
  std::shared_ptr<const PluginLibrary> library;
};

// Loads the plugin through `cache` (or from the default search path, when
// null) and
// checks the parameters: names, types, the ranges and choices the plugin
// declares, and that numbers are finite (unless the plugin accepts
// non-finite ones). Throws PluginError or ScenarioError (with the key's
// file:line:col).
PreparedAllocator prepare_allocator(const AllocatorSpec& spec, PluginCache* cache = nullptr);

// Checks the allocator's `load` and `save` keys for a run of `replications`
// replications, before anything runs: the plugin can load / save state, the
// `load` file is a file, the `save` file's directory exists and the file is
// no directory, and with replications > 1 `load` and `save` are different
// files (replication 0 would write the file the others read). A sweep drops
// `save` before calling this. Throws ScenarioError with the key's location.
void check_allocator_state(const PreparedAllocator& allocator, std::int64_t replications);

// The scenario-derived run info keys already probed (see probe_allocator).
using ProbeCache = std::set<std::string>;

// Creates one instance of the allocator with the run info of the
// scenario's first replication, through the same host table as a run, loads
// its `load` state if it has one, and destroys it: the plugin's own checks
// (of its parameters, of the state file) fail here, before anything runs or
// is written. With `cache`, an allocator already probed with the same
// plugin, parameters, state file and run info (the seed aside) is not
// created again. The plugin's calls run in a child process (call_in_child)
// unless `in_process`, so a plugin that crashes or calls exit() while being
// created is refused too. Throws ScenarioError naming the allocator (and
// its table's file:line:col, or the `load` key's).
void probe_allocator(const Scenario& scenario, const PreparedAllocator& allocator,
                     ProbeCache* cache = nullptr, bool in_process = false);

// probe_allocator for each of `allocators`, with what it throws for the
// first refused in their order; those in child processes share one child
// (call_each_in_child, at most one allocator of each library there; the
// others a child each), and an allocator that dies or refuses there after
// others ran is probed again in a child of its own, whose verdict counts.
void probe_allocators(const Scenario& scenario, std::span<const PreparedAllocator> allocators,
                      ProbeCache* cache = nullptr, bool in_process = false);

// The name of a status code of mrta/policy.h ("MRTA_E_NO_FIT"), or its
// number for one the header does not define.
std::string status_name(mrta_status status);

// Runs the whole scenario for one allocator. `seed` is the run's seed: the
// allocator stream is derive_seed(seed, "allocator:" + name).
// Throws SimulationError.
AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options = {});

// The same for generate_trace(scenario, trace_seed), drawn a cycle at a time
// as the run goes: the same results, with memory that follows one cycle of
// the trace rather than the whole run (no trace file: scenario.trace_file
// must be unset).
AllocatorResult simulate_generated(const Scenario& scenario, std::uint64_t trace_seed,
                                   const PreparedAllocator& allocator, std::uint64_t seed,
                                   const RunOptions& options = {});

}  // namespace mrta

#endif  // MRTA_SIMULATION_HPP
