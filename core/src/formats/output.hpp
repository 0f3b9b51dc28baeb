// Result files: summary.json and cycles.csv, written atomically; with
// replications also runs.csv, aggregate.csv, paired.csv and cycles_all.csv;
// and the console tables. The entry header of the formats layer: the CSV
// files are csv_files.cpp, summary.json summary_json.cpp, the tables
// console_tables.cpp; every statistic comes from mrta::aggregate.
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

#include "atomic_file.hpp"
#include "csv.hpp"
#include "scenario.hpp"
#include "simulation.hpp"

#include "errors.hpp"

namespace mrta {

struct RunReport {
  const Scenario* scenario = nullptr;
  std::uint64_t seed = 0;
  // In the order they were listed; the runs themselves stay where they are
  // (an experiment's result), so writing a file copies no per-cycle record.
  std::vector<const AllocatorResult*> results;
  std::map<std::string, std::string> errors;  // allocator -> message, for runs that failed
};

// Every allocator of the scenario on every replication. Replication r has
// its own seed (seeds[r]) and trace; results[r][a] is allocator a's run on
// it, null when that run failed (the runs are the caller's: nothing is
// copied).
struct Replications {
  const Scenario* scenario = nullptr;
  std::vector<std::string> allocators;  // in the order they were listed
  std::vector<std::uint64_t> seeds;
  std::vector<std::vector<const AllocatorResult*>> results;
};

// The seed of replication r: the scenario's seed for r = 0 (so a single
// replication is the plain run), else derive_seed(seed, "replication:<r>").
std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication);

// mrta::aggregate over the runs of `replications` (a failed run is absent).
Aggregates aggregate(const Replications& replications);

// The metric columns of a runs.csv row, each preceded by a comma: counts
// without decimals, the rest with 6; the timing ones empty when not `timed`.
std::string metric_fields(const std::vector<double>& values, bool timed,
                          const std::vector<std::size_t>& shown);
// ",name,name,...": the header of those fields.
std::string metric_header(const std::vector<std::size_t>& shown);
// "n,mean,sd,ci95_low,ci95_high" of an estimate, "0,,,," when there is none
// (no run had the metric): the statistics columns of aggregate.csv.
std::string estimate_fields(const std::optional<Estimate>& estimate);
// "n,mean_diff,sd_diff,ci95_low,ci95_high,welch_ci95_low,welch_ci95_high" of
// a paired difference, "0,,,,,," when there is none: the statistics columns
// of paired.csv.
std::string paired_fields(const std::optional<PairedDifference>& paired);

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
