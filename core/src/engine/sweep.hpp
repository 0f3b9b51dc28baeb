// The engine of `mrtasim sweep` (docs/sweeps.md): a campaign of points, each
// (point, replication) one run of every allocator on one trace, stored as
// one self-checking file in DIR/runs/; the manifest DIR/sweep.toml; and the
// tables runs.csv and aggregate.csv rebuilt from those files alone, so a
// threaded, resumed, sharded or MPI campaign gives the same bytes.
#ifndef MRTA_SWEEP_HPP
#define MRTA_SWEEP_HPP

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "isolation.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "sweep_spec.hpp"
#include "trace.hpp"

namespace mrta::sweep {

// What the result directory records of a campaign (DIR/sweep.toml).
struct Manifest {
  std::string version;      // mrtasim version that ran it
  std::string fingerprint;  // of the inputs every point shares (campaign_fingerprint)
  std::string scenario;     // scenario name
  std::string scenario_file;
  std::vector<std::string> allocators;
  std::size_t replications = 1;
  std::vector<std::string> keys;  // the varied keys, in --vary order
  std::string where;              // the --where text, "" for none
  // The extensions some point turns on (mrta::Extension bits): the tables
  // show their metrics. Written only when not 0.
  std::uint32_t extensions = 0;
  struct PointEntry {
    std::string id;                    // point_id of its assignments
    std::vector<std::string> display;  // one per key
    std::vector<std::string> toml;     // one per key
    std::uint64_t seed = 0;            // the point's scenario seed (replication 0)
    std::string fingerprint;           // point_fingerprint: what its runs are made from
  };
  std::vector<PointEntry> points;

  [[nodiscard]] std::size_t runs() const { return points.size() * replications; }
};

// The most runs a campaign may have (points x replications).
inline constexpr std::size_t kMaxRuns = 100'000'000;

std::string manifest_toml(const Manifest& manifest);
// Throws ScenarioError naming the file (and line) when it is not a manifest.
Manifest read_manifest(const std::filesystem::path& file);

// A 16-hex-digit FNV-1a digest of the point's "key=toml" lines, sorted by
// key: the name of its run files, stable whatever else the campaign holds
// and whatever the order of the --vary options.
std::string point_id(const Point& point);

// A 16-hex-digit digest of what every point shares: the project version,
// the scenario file's bytes and the --set/--seed/--allocators overrides.
// (The files a point reads go into its point_fingerprint.)
std::string campaign_fingerprint(const std::filesystem::path& scenario_file,
                                 const std::vector<std::string>& overrides);

// A point ready to run: its scenario and checked allocators.
struct PointSetup {
  Scenario scenario;
  std::vector<PreparedAllocator> allocators;
  std::optional<Trace> file_trace;  // when the scenario reads its trace from a file
};

// Digests of files by path, so a campaign reads each plugin library once.
using FileDigests = std::map<std::filesystem::path, std::string>;

// What one point's runs are made from: the campaign fingerprint and the
// bytes of the files the point reads — its trace file, its allocators'
// `load` files and plugin libraries. A run file records it; a run made from
// other files is stale.
std::string point_fingerprint(const std::string& campaign, const PointSetup& setup,
                              FileDigests& digests);

// One allocator's part of a run: the metrics of runs.csv (summary_metrics
// order) or the message of a run that failed.
struct Outcome {
  std::string allocator;
  bool ok = false;
  bool timed = false;
  std::vector<double> values;
  std::string error;
};

// The result of one (point, replication): DIR/runs/<point id>-r<replication>.run.
struct RunRecord {
  std::string version;
  std::string fingerprint;  // the point's fingerprint
  std::string point;
  std::size_t replication = 0;
  std::uint64_t seed = 0;
  std::vector<Outcome> outcomes;  // in allocator order
};

// Line-based text ending in a checksum line of everything before it; values
// as shortest round-trip decimals, so parsing gives the same doubles back.
std::string serialize(const RunRecord& record);
// nullopt (with the reason in `why`) for anything but a complete, intact
// record: a truncated or altered file is never read as valid.
std::optional<RunRecord> parse_run(std::string_view text, std::string* why = nullptr);

std::filesystem::path run_file(const std::filesystem::path& dir, const std::string& point,
                               std::size_t replication);

// Runs every allocator of the point on replication r's trace, in the child
// process of `runner` (which draws the trace itself), or in this process
// when it is null. Failed runs (SimulationError: an error, a crash) become
// failed outcomes; anything else propagates, RunKilled included (a run
// killed from outside is not a result).
RunRecord execute(const PointSetup& setup, const Manifest& manifest, std::size_t point,
                  std::size_t replication, const RunOptions& options, ContainedRunner* runner);

// The state of one run's file in the directory.
enum class RunState { Missing, Done, Stale, Broken };
struct RunStatus {
  RunState state = RunState::Missing;
  std::string detail;  // why it is stale or broken
};
RunStatus run_status(const std::filesystem::path& dir, const Manifest& manifest, std::size_t point,
                     std::size_t replication);

// runs.csv, aggregate.csv and paired.csv of the campaign from DIR/runs/, in campaign
// order; runs whose file is not Done are left out and counted.
struct Tables {
  std::string runs_csv;
  std::string aggregate_csv;
  // Per point, pair of allocators (list order) and metric: the paired
  // difference a - b over the replications both finished (common random
  // numbers), with Welch's unpaired interval beside it.
  std::string paired_csv;
  std::size_t done = 0;
  std::size_t missing = 0;            // not Done (missing, stale or broken)
  std::vector<std::string> failures;  // "point P (k=v, ...) replication R: allocator: message"
};
Tables build_tables(const std::filesystem::path& dir, const Manifest& manifest);

// "robots=7, tasks.max_per_cycle=8"
std::string describe_point(const Manifest& manifest, std::size_t point);

}  // namespace mrta::sweep

#endif  // MRTA_SWEEP_HPP
