// mrta/writers.hpp over the formats layer: an ExperimentResult as the
// formats' report (replication 0 per allocator) and replications.
#include <mrta/writers.hpp>

#include <fmt/format.h>

#include "atomic_file.hpp"
#include "errors.hpp"
#include "output.hpp"

namespace mrta {

namespace {

struct Views {
  RunReport report;
  Replications replications;
};

Views views(const Scenario& scenario, const ExperimentResult& result) {
  if (result.cancelled) {
    // Means over the replications that happened to finish, with nothing in
    // the files to say so, would be plausible wrong numbers.
    throw Error(ErrorCode::Cancelled,
                fmt::format("the experiment on {} was stopped before all its runs finished: no "
                            "result file or table is made from a partial result",
                            result.scenario));
  }
  Views v;
  v.report.scenario = &scenario;
  v.report.seed = scenario.seed;
  v.replications.scenario = &scenario;
  v.replications.seeds = result.seeds;
  v.replications.allocators = result.allocators;
  for (const RunFailure& failure : result.failures) {
    // The first failure of each allocator.
    v.report.errors.emplace(result.allocators.at(failure.allocator), result.describe(failure));
  }
  for (std::size_t r = 0; r < result.runs.size(); ++r) {
    auto& row = v.replications.results.emplace_back();
    for (const auto& run : result.runs[r]) {
      row.push_back(run ? &*run : nullptr);
      if (r == 0 && run) {
        v.report.results.push_back(&*run);
      }
    }
  }
  return v;
}

}  // namespace

std::string ExperimentResult::describe(const RunFailure& failure) const {
  return replications() > 1 ? fmt::format("replication {} (seed {}): {}", failure.replication,
                                          seeds.at(failure.replication), failure.message)
                            : failure.message;
}

Aggregates ExperimentResult::aggregates() const {
  return guarded([&]() -> Aggregates {
    std::vector<std::vector<RunValues>> values(runs.size());
    std::vector<std::vector<const RunValues*>> table(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
      values[r].resize(runs[r].size());
      for (std::size_t a = 0; a < runs[r].size(); ++a) {
        if (runs[r][a]) {
          values[r][a] = {runs[r][a]->summary.timed, metric_values(runs[r][a]->summary)};
          table[r].push_back(&values[r][a]);
        } else {
          table[r].push_back(nullptr);
        }
      }
    }
    return aggregate(allocators, table);
  });
}

std::string summary_json(const Scenario& scenario, const ExperimentResult& result) {
  const Views v = views(scenario, result);
  return summary_json(v.report, &v.replications);
}

std::string cycles_csv(const Scenario& scenario, const ExperimentResult& result) {
  return cycles_csv(views(scenario, result).report);
}

std::string cycles_all_csv(const Scenario& scenario, const ExperimentResult& result) {
  return cycles_all_csv(views(scenario, result).replications);
}

std::string runs_csv(const Scenario& scenario, const ExperimentResult& result) {
  return runs_csv(views(scenario, result).replications);
}

std::string aggregate_csv(const Scenario& scenario, const ExperimentResult& result) {
  return aggregate_csv(views(scenario, result).replications);
}

std::string paired_csv(const Scenario& scenario, const ExperimentResult& result) {
  return paired_csv(views(scenario, result).replications);
}

std::vector<OutputFile> result_files(const Scenario& scenario, const ExperimentResult& result) {
  return guarded([&]() -> std::vector<OutputFile> {
    const Views v = views(scenario, result);
    std::vector<OutputFile> files = {
        {"summary.json", summary_json(v.report, &v.replications)},
        {"cycles.csv", cycles_csv(v.report)},
        {"runs.csv", runs_csv(v.replications)},
        {"aggregate.csv", aggregate_csv(v.replications)},
        {"paired.csv", paired_csv(v.replications)},
    };
    if (result.replications() > 1) {
      files.push_back({"cycles_all.csv", cycles_all_csv(v.replications)});
    }
    return files;
  });
}

std::string results_table(const Scenario& scenario, const ExperimentResult& result) {
  const Views v = views(scenario, result);
  return result.replications() > 1 ? replications_table(v.replications) : results_table(v.report);
}

void write_file_atomically(const std::filesystem::path& path, const std::string& content) {
  guarded([&] { write_atomically(path, content); });
}

void write_files(const std::filesystem::path& dir, const std::vector<OutputFile>& files) {
  guarded([&] {
    std::vector<FileWrite> writes;
    writes.reserve(files.size());
    for (const OutputFile& file : files) {
      writes.push_back({dir / file.name, file.content});
    }
    write_all_atomically(writes);
  });
}

}  // namespace mrta
