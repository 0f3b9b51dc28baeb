// What stands behind a mrta::Experiment: the scenario, its prepared
// allocators, its trace file and the seeds of its replications.
#ifndef MRTA_EXPERIMENT_IMPL_HPP
#define MRTA_EXPERIMENT_IMPL_HPP

#include <mrta/engine.hpp>

#include <cstdint>
#include <optional>
#include <vector>

#include "scenario.hpp"
#include "simulation.hpp"
#include "trace.hpp"

namespace mrta {

struct Experiment::Impl {
  Scenario scenario;
  ExperimentOptions options;
  std::vector<PreparedAllocator> allocators;
  // The same without `save`: only replication 0 saves plugin state (every
  // replication would write the same file).
  std::vector<PreparedAllocator> unsaved;
  std::optional<Trace> file_trace;
  std::vector<std::uint64_t> seeds;
};

// The host's run options for the engine's settings.
RunOptions run_options(const RunSettings& settings);

}  // namespace mrta

#endif  // MRTA_EXPERIMENT_IMPL_HPP
