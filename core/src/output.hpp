// Result files: summary.json and cycles.csv, written atomically; with
// replications also runs.csv, aggregate.csv, paired.csv and cycles_all.csv.
#ifndef MRTA_OUTPUT_HPP
#define MRTA_OUTPUT_HPP

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "scenario.hpp"
#include "simulation.hpp"

namespace mrta {

// Writes `content` to a temporary file beside `path`, flushes it, then
// renames it over `path`: a reader sees the old file or the new one, never
// half of one. Throws std::runtime_error naming the path.
void write_atomically(const std::filesystem::path& path, const std::string& content);

struct RunReport {
  const Scenario* scenario = nullptr;
  std::uint64_t seed = 0;
  std::vector<AllocatorResult> results;       // in the order they were listed
  std::map<std::string, std::string> errors;  // allocator -> message, for runs that failed
};

// Every allocator of the scenario on every replication. Replication r has
// its own seed (seeds[r]) and trace; results[r][a] is allocator a's run on
// it, nullopt when that run failed.
struct Replications {
  const Scenario* scenario = nullptr;
  std::vector<std::string> allocators;  // in the order they were listed
  std::vector<std::uint64_t> seeds;
  std::vector<std::vector<std::optional<AllocatorResult>>> results;
};

// The seed of replication r: the scenario's seed for r = 0 (so a single
// replication is the plain run), else derive_seed(seed, "replication:<r>").
std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication);

// The per-replication metrics of a Summary, in the column order of runs.csv
// (docs/scenarios.md). The decision-time metrics exist only for timed runs.
struct MetricInfo {
  const char* name;
  bool integer;  // a count (printed without decimals)
  bool timing;   // wall clock: absent when the run was not timed
};
const std::vector<MetricInfo>& summary_metrics();
std::vector<double> metric_values(const Summary& summary);

// `replications`, when given with more than one replication, adds the
// "replications", "aggregate" and "paired" blocks.
std::string summary_json(const RunReport& report, const Replications* replications = nullptr);
std::string cycles_csv(const RunReport& report);
// A human-readable table of the window results.
std::string results_table(const RunReport& report);

// One row per (replication, allocator) run that finished.
std::string runs_csv(const Replications& replications);
// Mean, sd and 95% interval per (allocator, metric).
std::string aggregate_csv(const Replications& replications);
// Paired differences a - b per unordered pair (list order) and metric, with
// Welch's unpaired interval of the same samples.
std::string paired_csv(const Replications& replications);
// cycles.csv of every replication, with a leading replication column.
std::string cycles_all_csv(const Replications& replications);
// Mean -/+ 95% half width per allocator for the main window metrics.
std::string replications_table(const Replications& replications);

}  // namespace mrta

#endif  // MRTA_OUTPUT_HPP
