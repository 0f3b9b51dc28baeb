// The one aggregation over replications (mrta/results.hpp): which runs each
// estimate and paired difference is made of, over the statistics of
// stats.hpp.
#include <mrta/results.hpp>

#include <fmt/format.h>

#include "errors.hpp"
#include "stats.hpp"

namespace mrta {
namespace {

// Whether metric k exists in a run: the run finished and, for a timing
// metric, was timed.
bool usable(const RunValues* run, std::size_t k) {
  return run != nullptr && (!summary_metrics()[k].timing || run->timed);
}

}  // namespace

Estimate estimate(std::span<const double> values) {
  if (values.empty()) {
    throw Error(ErrorCode::BadInput, "estimate: no values");
  }
  return stats::estimate(values);
}

PairedDifference paired_difference(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.empty()) {
    throw Error(ErrorCode::BadInput,
                fmt::format("paired_difference: needs two non-empty samples of equal size (got "
                            "{} and {} values)",
                            a.size(), b.size()));
  }
  const stats::Paired p = stats::compare_paired(a, b);
  return PairedDifference{p.difference, p.welch.low, p.welch.high};
}

Aggregates aggregate(const std::vector<std::string>& allocators,
                     const std::vector<std::vector<const RunValues*>>& runs) {
  const std::size_t n_metrics = summary_metrics().size();
  const std::size_t n = allocators.size();
  for (std::size_t r = 0; r < runs.size(); ++r) {
    if (runs[r].size() != n) {
      throw Error(ErrorCode::BadInput,
                  fmt::format("aggregate: replication {} has {} runs for {} allocators", r,
                              runs[r].size(), n));
    }
    for (const RunValues* run : runs[r]) {
      if (run != nullptr && run->values.size() != n_metrics) {
        throw Error(ErrorCode::BadInput,
                    fmt::format("aggregate: a run of replication {} has {} values for {} metrics",
                                r, run->values.size(), n_metrics));
      }
    }
  }
  Aggregates out;
  out.allocators = allocators;
  out.estimates.resize(n);
  std::vector<double> sample;
  for (std::size_t a = 0; a < n; ++a) {
    out.estimates[a].resize(n_metrics);
    for (std::size_t k = 0; k < n_metrics; ++k) {
      sample.clear();
      for (const auto& replication : runs) {
        if (usable(replication[a], k)) {
          sample.push_back(replication[a]->values[k]);
        }
      }
      if (!sample.empty()) {
        out.estimates[a][k] = estimate(sample);
      }
    }
  }
  std::vector<double> sample_b;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      Aggregates::Pair& pair = out.pairs.emplace_back();
      pair.a = a;
      pair.b = b;
      pair.differences.resize(n_metrics);
      for (std::size_t k = 0; k < n_metrics; ++k) {
        sample.clear();
        sample_b.clear();
        for (const auto& replication : runs) {
          if (usable(replication[a], k) && usable(replication[b], k)) {
            sample.push_back(replication[a]->values[k]);
            sample_b.push_back(replication[b]->values[k]);
          }
        }
        if (!sample.empty()) {
          pair.differences[k] = paired_difference(sample, sample_b);
        }
      }
    }
  }
  return out;
}

}  // namespace mrta
