// The experiment engine: every allocator of a scenario x its replications on
// one thread pool, with common random numbers (replication r gives every
// allocator the same trace), each run's failure contained to that run, a
// progress callback and a cancellation token. `mrtasim run`, `mrtasim
// sweep` (mrta/sweep.hpp), the MPI workers and the bindings all run their
// simulations through it.
#ifndef MRTA_ENGINE_HPP
#define MRTA_ENGINE_HPP

#include <mrta/export.hpp>
#include <mrta/plugins.hpp>
#include <mrta/results.hpp>
#include <mrta/scenario.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mrta {

// Stops work from another thread, a signal handler or a callback. Copies
// share one state. Both calls are async-signal-safe (one atomic store), and
// the state is seen by the engine's child processes too.
class MRTA_API CancellationToken {
 public:
  CancellationToken();

  // Start no new run; the runs in progress finish and are kept.
  void stop_starting() const noexcept;
  // Also abandon the runs in progress at their next cycle (they are no
  // result: neither kept nor counted as failed).
  void cancel() const noexcept;

  [[nodiscard]] bool stopping() const noexcept;   // stop_starting() or cancel() was called
  [[nodiscard]] bool cancelled() const noexcept;  // cancel() was called

  struct State;
  [[nodiscard]] const State& state() const noexcept { return *state_; }

 private:
  std::shared_ptr<State> state_;
};

// One run finished (or failed). Calls arrive one at a time (under a lock
// of the engine, from its worker threads: keep them short), in order:
// `done` goes 1, 2, ..., up to `total` (less when stopped or cancelled:
// runs abandoned or never started are not reported). `what` lives for the
// call only. An exception from the callback stops the work and leaves
// Experiment::run (the results are lost).
struct ProgressUpdate {
  std::size_t done = 0;
  std::size_t total = 0;
  std::string_view what;  // e.g. "auction replication 3"
};
using ProgressCallback = std::function<void(const ProgressUpdate&)>;

// How the runs are made (none of this changes a result, except `timing`,
// which only adds the wall-clock metrics).
struct RunSettings {
  // Wall-clock decision times: the only output that is not deterministic.
  bool timing = true;
  // Check the model's invariants after every cycle (always on in debug builds).
  bool check_invariants = false;
  ProgressCallback progress;
  CancellationToken cancel;
};

// How an experiment is prepared.
struct ExperimentOptions {
  // Replications of the comparison; default the scenario's `replications`.
  std::optional<std::int64_t> replications;
  // Simulations at once; 0: the hardware threads. Results do not depend on it.
  std::size_t jobs = 0;
  // Each thread's simulations run in a child process, so that a plugin that
  // crashes, aborts or calls exit() fails its own run only. Off: in this
  // process (for a debugger; a crash then ends the program).
  bool contain_failures = true;
  // The memory the runs may take, in bytes; 0: half the physical memory.
  // An experiment estimated to need more is refused before it runs.
  std::uint64_t max_memory = 0;
  // Where `replications` was given, named when it drives the memory
  // estimate (e.g. "--replications"); "" for the scenario's own key.
  std::string replications_source;
};

// An allocator's run that could not finish: `message` names the allocator,
// the cycle and the plugin call.
struct RunFailure {
  std::size_t replication = 0;
  std::size_t allocator = 0;
  std::string message;
};

// What Experiment::run gives: every (replication, allocator) run.
struct ExperimentResult {
  std::string scenario;                 // its name
  std::vector<std::string> allocators;  // in the scenario's order
  std::vector<std::uint64_t> seeds;     // per replication (seeds[0]: the scenario's)
  // runs[r][a]: allocator a on replication r's trace; nullopt when it failed
  // (see failures) or was cancelled.
  std::vector<std::vector<std::optional<AllocatorResult>>> runs;
  std::vector<RunFailure> failures;  // in (replication, allocator) order
  // The work was cancelled or stopped: some runs are missing without failing.
  bool cancelled = false;

  [[nodiscard]] std::size_t replications() const { return seeds.size(); }
  // The failure's message, prefixed with its replication and seed when
  // there are several: "replication 2 (seed 123...): ...".
  [[nodiscard]] MRTA_API std::string describe(const RunFailure& failure) const;
  // runs[r][a] as the aggregation reads them (null for a missing run).
  [[nodiscard]] MRTA_API Aggregates aggregates() const;
};

// A determinism check of one allocator (Experiment::check_determinism).
struct DeterminismVerdict {
  std::string allocator;
  bool ok = false;
  std::string detail;  // where the runs differ, or why one failed; "" when ok
};

// A scenario ready to run: its plugins found, loaded, their parameters
// checked, each allocator created once, its trace file read, its memory
// estimated. Everything the input can get wrong is refused by the
// constructor (mrta::Error, ErrorCode::BadInput) before anything runs.
class MRTA_API Experiment {
 public:
  Experiment(const Scenario& scenario, const PluginRegistry& plugins,
             const ExperimentOptions& options = {});
  ~Experiment();
  Experiment(Experiment&&) noexcept;
  Experiment& operator=(Experiment&&) noexcept;

  [[nodiscard]] const Scenario& scenario() const;
  [[nodiscard]] std::size_t replications() const;
  [[nodiscard]] std::vector<std::string> allocators() const;
  // Whether the trace is read from a file: then the replications differ only
  // in the allocators' random streams.
  [[nodiscard]] bool reads_trace_file() const;

  // Runs every allocator on every replication. A failed run is recorded in
  // the result; the other runs go on. Throws mrta::Error for what is no
  // run's failure (exhausted memory, a child process killed from outside).
  [[nodiscard]] ExperimentResult run(const RunSettings& settings = {}) const;

  // Runs each allocator four times on a copy of the scenario shortened to
  // `max_cycles` cycles: twice in a row and twice at once on two threads,
  // in this process, and compares the event logs. A plugin that keeps
  // mutable global state fails it.
  [[nodiscard]] std::vector<DeterminismVerdict> check_determinism(std::int64_t max_cycles) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Checks every allocator table of the scenario (listed or not) against its
// plugin, without creating an instance: what a command that runs no
// allocator still refuses. Throws mrta::Error (BadInput).
MRTA_API void check_allocator_tables(const Scenario& scenario, const PluginRegistry& plugins);

// The scenario's environment trace (every task arrival and robot move) as
// CSV (docs/scenarios.md, "Trace files"): the file's, or drawn from the
// scenario's seed. `max_memory` as in ExperimentOptions.
MRTA_API std::string environment_trace_csv(const Scenario& scenario, std::uint64_t max_memory = 0);

// Half the physical memory: the default limit of ExperimentOptions
// (UINT64_MAX when it cannot be read).
MRTA_API std::uint64_t default_memory_limit();

// A memory size as --max-memory takes it: "8G", "512M", "1.5GiB", "64k",
// "1000000" (bytes); binary units K, M, G, T, optionally followed by "i",
// "iB" or "B". Nullopt when malformed, zero or too large.
MRTA_API std::optional<std::uint64_t> parse_memory_size(std::string_view text);

}  // namespace mrta

#endif  // MRTA_ENGINE_HPP
