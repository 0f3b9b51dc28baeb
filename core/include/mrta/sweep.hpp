// Sweeps (docs/sweeps.md): a campaign of points (the product of --vary
// values, filtered by --where), each (point, replication) one run of every
// allocator on one trace, kept as one self-checking file in DIR/runs/, so a
// campaign resumes where it stopped and its tables (runs.csv,
// aggregate.csv, paired.csv) are rebuilt from those files alone: a
// threaded, resumed, sharded or MPI campaign gives the same bytes.
#ifndef MRTA_PUBLIC_SWEEP_HPP
#define MRTA_PUBLIC_SWEEP_HPP

#include <mrta/engine.hpp>
#include <mrta/export.hpp>
#include <mrta/plugins.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mrta {

// What a campaign is made of: the grammar of `mrtasim sweep`.
struct SweepDefinition {
  std::filesystem::path scenario_file;
  // Applied to every point before its assignments, in the --set grammar
  // ("key.path=value"), e.g. from --set, --seed, --allocators.
  std::vector<std::string> overrides;
  // "KEY=VALUES", e.g. "robots=7,14,20"; none: one point, the scenario as
  // it is (with the overrides).
  std::vector<std::string> vary;
  std::vector<std::string> zip;   // "K1,K2": keys that go together
  std::string where;              // a condition on the keys, "" for none
  // Replications per point; default the scenario's.
  std::optional<std::int64_t> replications;
  std::string replications_source;  // e.g. "--replications", for messages
  std::size_t jobs = 0;             // runs at once; 0: the hardware threads
  bool contain_failures = true;     // as ExperimentOptions
  std::uint64_t max_memory = 0;     // as ExperimentOptions
};

// A slice of the campaign: runs i with i % count == index.
struct Shard {
  std::size_t index = 0;  // 0-based
  std::size_t count = 1;
  std::string source;  // e.g. "--shard 2/8", for messages
};

// Where each run is computed: on this machine's thread pool by default, or
// dealt out by a RunDealer (e.g. the ranks of an MPI job).
class RunDealer {
 public:
  virtual ~RunDealer() = default;
  // Computes each run of `runs` somewhere (Campaign::execute) and calls
  // `store(run, text)` on this thread as results come back. Throws when the
  // dealing cannot go on (results already stored are kept).
  virtual void deal(const std::vector<std::size_t>& runs,
                    const std::function<void(std::size_t, const std::string&)>& store) = 0;
  // A name for messages, e.g. "7 MPI ranks".
  [[nodiscard]] virtual std::string describe() const = 0;
};

// What a sweep tells its user while it works. Every member has a default
// that ignores it.
struct SweepListener {
  virtual ~SweepListener() = default;
  virtual void warning(const std::string& /*text*/) {}  // e.g. a damaged run file
  virtual void plan(const std::string& /*text*/) {}     // what is about to run
  // Just before the runs start: `runs` of them (the progress callback of
  // SweepSettings.run then counts them).
  virtual void starting(std::size_t /*runs*/) {}
  // Right after the last run (before the tables are rebuilt).
  virtual void finished() {}
};

struct SweepSettings {
  std::filesystem::path out;  // the result directory
  bool force = false;         // redo runs made by another version or from other inputs
  std::optional<Shard> shard;
  // Invariants, progress, cancel; timing is off by default for a sweep: its
  // wall-clock metrics depend on the machine's load, and without them every
  // run file is byte-identical whatever runs it.
  RunSettings run;

  SweepSettings() { run.timing = false; }
  RunDealer* dealer = nullptr;
  SweepListener* listener = nullptr;
  // Written as DIR/scenario.toml when not empty: the scenario as given,
  // so the directory says what produced it.
  std::string scenario_copy;
};

// The runs of a directory, and its tables.
struct SweepStatus {
  std::size_t in_slice = 0;  // runs of the campaign (or of the shard)
  std::size_t done = 0;      // of them, already finished before
  std::size_t todo = 0;      // of them, to run (missing, damaged, stale)
  std::size_t broken = 0;
  std::size_t stale = 0;  // made from other inputs (refused without force)
};

struct SweepOutcome {
  SweepStatus before;
  std::size_t ran = 0;     // runs finished and stored now
  std::size_t failed = 0;  // allocator runs among them that failed
  bool completed = true;   // false: stopped or cancelled before the end
  double seconds = 0;      // wall time of the runs
  // Why the campaign could not go on (a full disk, a failed rank), "" when
  // it did; what finished is kept, and the tables are not rebuilt.
  std::string stopped_by;
  // Whether the tables were written (not for a shard).
  bool tables = false;
  struct Tables {
    std::size_t done = 0;
    std::size_t missing = 0;
    std::vector<std::string> failures;  // "point P (k=v, ...) replication R: allocator: message"
  } table_status;
};

// A prepared campaign: every point's scenario loaded, its allocators
// checked and created once, its trace file read, its memory estimated.
// Whatever the input gets wrong is refused here (mrta::Error, BadInput,
// naming the point) before anything runs or is written.
class MRTA_API Campaign {
 public:
  Campaign(const SweepDefinition& definition, const PluginRegistry& plugins);
  ~Campaign();
  Campaign(Campaign&&) noexcept;
  Campaign& operator=(Campaign&&) noexcept;

  [[nodiscard]] std::size_t points() const;
  [[nodiscard]] std::size_t replications() const;
  [[nodiscard]] std::size_t runs() const;  // points x replications
  [[nodiscard]] const std::vector<std::string>& allocators() const;
  [[nodiscard]] const std::string& scenario_name() const;
  // The manifest (DIR/sweep.toml) of this campaign, byte for byte.
  [[nodiscard]] std::string manifest() const;
  // "robots=7, tasks.max_per_cycle=8"
  [[nodiscard]] std::string describe_point(std::size_t point) const;
  // The varied keys, and a point's values as written (strings unquoted), one
  // per key: the key columns of the tables.
  [[nodiscard]] const std::vector<std::string>& keys() const;
  [[nodiscard]] const std::vector<std::string>& point_values(std::size_t point) const;
  // The points as a table, one row per point with its values.
  [[nodiscard]] std::string points_listing() const;
  // Some allocator had `save`, which a sweep ignores.
  [[nodiscard]] bool dropped_save() const;
  // The default result directory: results/<scenario name>-sweep.
  [[nodiscard]] std::filesystem::path default_directory() const;

  // Run `run` (point = run / replications, replication = run % replications):
  // every allocator on its trace, on this thread, in a child process unless
  // the definition says otherwise. The run file's text; a failed allocator
  // run is recorded in it. Throws mrta::Error when the run is no result (a
  // child killed from outside, cancelled). For MPI workers.
  [[nodiscard]] std::string execute(std::size_t run, const RunSettings& settings) const;

  // The state of `dir` for this campaign (nothing is written). Refuses, as
  // run() would, a directory of another campaign or mrtasim version, unless
  // `force`.
  [[nodiscard]] SweepStatus status(const std::filesystem::path& dir,
                                   const std::optional<Shard>& shard, bool force = false) const;
  // Runs what `dir` lacks (of the shard): takes the directory's locks,
  // refuses another campaign's directory or stale runs without `force`,
  // writes the manifest, stores each run as it finishes, then (without a
  // shard) rebuilds the tables. Throws mrta::Error (BadInput) for a refused
  // directory, before any run. When the campaign cannot go on (a full
  // disk, a failed rank), it returns with `stopped_by` set: what finished
  // is kept.
  SweepOutcome run(const SweepSettings& settings) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Rebuilds DIR's tables from its run files alone (after shards): DIR/sweep.toml
// names the campaign. Throws mrta::Error (BadInput) when DIR holds no sweep.
MRTA_API SweepOutcome::Tables collect_sweep(const std::filesystem::path& dir);

// The runs of an interrupted or sharded campaign that are not finished,
// for --dry-run listings: (point, replication) of every run of the shard.
MRTA_API std::vector<std::size_t> shard_runs(std::size_t runs, const std::optional<Shard>& shard);

}  // namespace mrta

#endif  // MRTA_PUBLIC_SWEEP_HPP
