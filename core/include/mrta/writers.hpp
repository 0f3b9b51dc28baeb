// The result files of an experiment and the console table, as text, and
// the one way they reach the disk (atomically). Formats: docs/scenarios.md,
// "Result files"; summary.json carries a "format_version" (kSummaryFormatVersion).
#ifndef MRTA_WRITERS_HPP
#define MRTA_WRITERS_HPP

#include <mrta/engine.hpp>
#include <mrta/export.hpp>
#include <mrta/scenario.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace mrta {

// Raised when the layout of summary.json changes (a key renamed, moved or
// removed; new keys do not raise it).
inline constexpr int kSummaryFormatVersion = 1;

// Every function below that takes an ExperimentResult refuses a cancelled
// one (mrta::Error, ErrorCode::Cancelled): its statistics would cover only
// the runs that happened to finish. Its values stay readable in the result.

struct OutputFile {
  std::string name;  // e.g. "summary.json"
  std::string content;
};

// summary.json (replication 0 per allocator, the first failure of each, and
// with several replications the aggregate and paired blocks).
MRTA_API std::string summary_json(const Scenario& scenario, const ExperimentResult& result);
// cycles.csv: replication 0's per-cycle records.
MRTA_API std::string cycles_csv(const Scenario& scenario, const ExperimentResult& result);
// cycles.csv of every replication, with a leading replication column.
MRTA_API std::string cycles_all_csv(const Scenario& scenario, const ExperimentResult& result);
// One row per finished (replication, allocator) run.
MRTA_API std::string runs_csv(const Scenario& scenario, const ExperimentResult& result);
// Mean, sd and 95% interval per (allocator, metric).
MRTA_API std::string aggregate_csv(const Scenario& scenario, const ExperimentResult& result);
// Paired differences a - b per pair of allocators (list order) and metric,
// with Welch's unpaired interval.
MRTA_API std::string paired_csv(const Scenario& scenario, const ExperimentResult& result);

// The files `mrtasim run` writes, in this order: summary.json, cycles.csv,
// runs.csv, aggregate.csv, paired.csv, and cycles_all.csv when there is
// more than one replication.
MRTA_API std::vector<OutputFile> result_files(const Scenario& scenario,
                                              const ExperimentResult& result);

// The console table: the window results of each allocator for one
// replication, mean -/+ 95% half width for several.
MRTA_API std::string results_table(const Scenario& scenario, const ExperimentResult& result);

// Writes `content` to a temporary file beside `path`, flushes it to disk,
// then renames it over `path`: a reader sees the old file or the new one,
// never half of one. Throws mrta::Error (ErrorCode::Io) naming the path.
MRTA_API void write_file_atomically(const std::filesystem::path& path, const std::string& content);
// The files into `dir` (which must exist) as one durable commit: each is
// written to a temporary file and all are flushed to disk before any is
// renamed into place, then the directory is flushed once. A reader or a
// crash sees each file old or new, never half of one; once this returns,
// every file is on disk. Throws mrta::Error (ErrorCode::Io) naming the path.
MRTA_API void write_files(const std::filesystem::path& dir, const std::vector<OutputFile>& files);

}  // namespace mrta

#endif  // MRTA_WRITERS_HPP
