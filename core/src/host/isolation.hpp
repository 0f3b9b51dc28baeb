// Simulations in a child process, so that a plugin that crashes, aborts or
// calls exit() fails its own run only (docs/scenarios.md, "A plugin that
// crashes").
#ifndef MRTA_ISOLATION_HPP
#define MRTA_ISOLATION_HPP

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "simulation.hpp"

namespace mrta {

// The child was killed from outside (SIGKILL, SIGTERM, SIGINT, SIGHUP: the
// out-of-memory killer, a user, a batch system), so the run says nothing
// about the allocator: `run` reports it as the allocator's failure, a sweep
// stops without recording it, to run it again when resumed.
class RunKilled : public SimulationError {
 public:
  using SimulationError::SimulationError;
};

// Runs simulations one after another in a child process of its own, forked
// at the first one (and again after a child died). The child is a copy of
// this process as it was then, so a run costs one message each way, not a
// fork: every scenario, allocator and trace given to simulate() must exist,
// unchanged, from the first call to the runner's destruction. The results
// are simulate()'s, bit for bit. One thread at a time may use a runner.
// GCC 12's AddressSanitizer has no fork handlers for its allocator: a fork
// while another thread allocates leaves the allocator's lock held in the
// child, which then hangs at its first allocation. Builds with it run
// contained simulations on one thread (the results do not depend on the
// number of threads).
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kContainedRunsNeedOneThread = true;
#else
inline constexpr bool kContainedRunsNeedOneThread = false;
#endif

class ContainedRunner {
 public:
  ContainedRunner();
  ~ContainedRunner();
  ContainedRunner(const ContainedRunner&) = delete;
  ContainedRunner& operator=(const ContainedRunner&) = delete;

  // simulate(scenario, *trace, allocator, seed, options) in the child; with
  // `trace` null, on generate_trace(scenario, trace_seed), which the child
  // draws itself (and keeps for the next run of the same scenario and seed).
  // When the child dies (a signal, exit() or _exit() from a plugin, a broken
  // result), throws SimulationError naming the signal or exit status, the
  // allocator, the cycle and the plugin call (the robot whose turn it was,
  // the answering robot, the coordinator's area); RunKilled when it was
  // killed from outside. Other errors of the simulation come back as their
  // type (SimulationError, std::bad_alloc) or as std::runtime_error with
  // their message, and the child goes on serving.
  AllocatorResult simulate(const Scenario& scenario, const Trace* trace, std::uint64_t trace_seed,
                           const PreparedAllocator& allocator, std::uint64_t seed,
                           const RunOptions& options);

 private:
  struct Child;
  void start();
  void stop(bool at_once);
  std::unique_ptr<Child> child_;
};

// A runner for each thread that asks, made on first use; for threads that
// share a campaign. Destroying the pool ends the children.
class RunnerPool {
 public:
  ContainedRunner& local();

 private:
  std::mutex mutex_;
  std::map<std::thread::id, std::unique_ptr<ContainedRunner>> runners_;
};

// One simulation in a child process of its own (a runner used once: a fork
// per call).
AllocatorResult simulate_contained(const Scenario& scenario, const Trace& trace,
                                   const PreparedAllocator& allocator, std::uint64_t seed,
                                   const RunOptions& options = {});

}  // namespace mrta

#endif  // MRTA_ISOLATION_HPP
