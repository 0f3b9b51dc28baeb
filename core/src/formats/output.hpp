// Result files: summary.json and cycles.csv, written atomically; with
// replications also runs.csv, aggregate.csv, paired.csv and cycles_all.csv.
#ifndef MRTA_OUTPUT_HPP
#define MRTA_OUTPUT_HPP

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <mrta/results.hpp>

#include "csv.hpp"
#include "scenario.hpp"
#include "simulation.hpp"

#include "errors.hpp"

namespace mrta {

// Writes `content` to a temporary file beside `path`, flushes it, then
// renames it over `path`: a reader sees the old file or the new one, never
// half of one. The data and the rename are flushed to disk (fsync) first, so
// a power loss cannot leave the name over an incomplete file. Throws
// IoError naming the path.
void write_atomically(const std::filesystem::path& path, const std::string& content);
// Whether `path` is one of write_atomically's temporary files (".NAME.tmp.*"),
// left behind when a process was killed while writing.
bool is_temporary_file(const std::filesystem::path& path);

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

// The metric columns of a runs.csv row, each preceded by a comma: counts
// without decimals, the rest with 6; the timing ones empty when not `timed`.
std::string metric_fields(const std::vector<double>& values, bool timed);
// "n,mean,sd,ci95_low,ci95_high" of a sample (Student t), "0,,,," when empty:
// the statistics columns of aggregate.csv.
std::string estimate_fields(const std::vector<double>& sample);
// "n,mean_diff,sd_diff,ci95_low,ci95_high,welch_ci95_low,welch_ci95_high" of
// the paired differences a[i] - b[i] (same replications), "0,,,,,," when
// empty: the statistics columns of paired.csv.
std::string paired_fields(const std::vector<double>& a, const std::vector<double>& b);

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
