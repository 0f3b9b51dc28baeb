// One allocator's simulation in a child process, so that a plugin that
// crashes, aborts or calls exit() fails its own run only (docs/scenarios.md,
// "A plugin that crashes").
#ifndef MRTA_ISOLATION_HPP
#define MRTA_ISOLATION_HPP

#include <cstdint>

#include "simulation.hpp"

namespace mrta {

enum class Isolation {
  ChildProcess,  // the default of `mrtasim run` and `mrtasim sweep`
  InProcess,     // --in-process: for a debugger; a crash ends mrtasim
};

// The child was killed from outside (SIGKILL, SIGTERM, SIGINT, SIGHUP: the
// out-of-memory killer, a user, a batch system), so the run says nothing
// about the allocator: `run` reports it as the allocator's failure, a sweep
// stops without recording it, to run it again when resumed.
class RunKilled : public SimulationError {
 public:
  using SimulationError::SimulationError;
};

// simulate() in a forked child that sends the result back over a pipe; the
// plugin libraries are already loaded, so the child needs nothing but
// memory. The result is the same as simulate()'s, bit for bit. When the
// child dies (a signal, exit() or _exit() from a plugin, a broken result),
// throws SimulationError naming the signal or exit status, the allocator,
// the cycle and the plugin call (the robot whose turn it was, the answering
// robot, the coordinator's area). Other errors of the child's simulation
// come back as their type (SimulationError, std::bad_alloc) or as
// std::runtime_error with their message. Safe to call from several threads.
AllocatorResult simulate_contained(const Scenario& scenario, const Trace& trace,
                                   const PreparedAllocator& allocator, std::uint64_t seed,
                                   const RunOptions& options = {});

// simulate_contained() or simulate(), as `isolation` says.
AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options, Isolation isolation);

}  // namespace mrta

#endif  // MRTA_ISOLATION_HPP
