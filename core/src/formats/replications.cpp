// What the result files of a run with replications share: the seed of each
// replication, and the aggregation over its runs.
#include <fmt/format.h>

#include <deque>

#include "output.hpp"
#include "random.hpp"

namespace mrta {

std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication) {
  return replication == 0 ? seed : derive_seed(seed, fmt::format("replication:{}", replication));
}

Aggregates aggregate(const Replications& reps) {
  std::deque<RunValues> values;  // stable addresses for `runs`
  std::vector<std::vector<const RunValues*>> runs;
  runs.reserve(reps.results.size());
  for (const auto& replication : reps.results) {
    auto& row = runs.emplace_back();
    for (const auto& result : replication) {
      row.push_back(result ? &values.emplace_back(
                                 RunValues{result->summary.timed, metric_values(result->summary)})
                           : nullptr);
    }
  }
  return aggregate(reps.allocators, runs);
}

}  // namespace mrta
