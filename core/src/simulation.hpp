// One allocator on one trace: the kernel, the world, the plugin instance and
// the host services of mrta/policy.h.
#ifndef MRTA_SIMULATION_HPP
#define MRTA_SIMULATION_HPP

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "metrics.hpp"
#include "plugin.hpp"
#include "scenario.hpp"
#include "trace.hpp"

namespace mrta {

struct RunPosition;  // run_position.hpp

// A run that could not finish: the plugin reported an error, or an invariant
// of the model broke. The message names the allocator and the cycle.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
#ifdef NDEBUG
  bool check_invariants = false;
#else
  bool check_invariants = true;
#endif
  bool timing = true;  // wall-clock decision times (the only non-deterministic output)
  // When set, one line per task event is appended, e.g.
  // "t=3 start task=5 robot=2 prio=1" (see docs/scenarios.md, "Event log").
  std::vector<std::string>* event_log = nullptr;
  // When set, kept up to date with the cycle and the plugin call in
  // progress (a run in a child process reports where it died from it).
  RunPosition* position = nullptr;
};

// An allocator whose plugin is found, loaded and whose parameters were
// checked against the plugin's declared ones.
struct PreparedAllocator {
  AllocatorSpec spec;
  std::shared_ptr<const PluginLibrary> library;
};

// Plugins already loaded, by the `plugin` text of the spec: a sweep
// prepares the same allocators for every point and loads each library once.
using PluginCache = std::map<std::string, std::shared_ptr<const PluginLibrary>>;

// Finds and loads the plugin (or takes it from `cache`, adding it there) and
// checks the parameters (names and types). Throws PluginError or
// ScenarioError (with the key's file:line:col).
PreparedAllocator prepare_allocator(const AllocatorSpec& spec, PluginCache* cache = nullptr);

struct AllocatorResult {
  std::string name;
  std::vector<CycleRecord> cycles;
  Summary summary;
};

// Runs the whole scenario for one allocator. `seed` is the run's seed: the
// allocator stream is derive_seed(seed, "allocator:" + name).
// Throws SimulationError.
AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options = {});

}  // namespace mrta

#endif  // MRTA_SIMULATION_HPP
