// Results as plain values: what one allocator's run gives (per-cycle
// records, the summary of the run, diagnostics), the list of summary
// metrics that every table and file follows, and the statistics over
// replications (estimates with 95% intervals, paired differences).
#ifndef MRTA_RESULTS_HPP
#define MRTA_RESULTS_HPP

#include <mrta/export.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace mrta {

// Everything recorded for one cycle (one row of cycles.csv; model section 8).
struct CycleRecord {
  std::int64_t cycle = 0;
  std::uint64_t arrived = 0;
  std::array<std::uint64_t, 3> completed{};  // by priority 1..3
  std::array<std::uint64_t, 3> failed{};
  std::uint64_t queued = 0;    // at the end of the cycle
  std::uint64_t reserved = 0;  // incoming transfers
  std::uint64_t running = 0;
  // In % of a robot's capacity, averaged over robots, sampled after decide.
  double cpu_payload = 0, cpu_overhead = 0, mem_payload = 0, mem_overhead = 0;
  std::uint64_t transfers_succeeded = 0;
  std::uint64_t transfers_failed = 0;
  std::uint64_t own_wins = 0;  // an auctioneer won its own auction (local run)
  std::uint64_t preemptions = 0;
  std::uint64_t messages = 0;
  std::uint64_t invalid_actions = 0;  // refused requests of the allocator
  // Robot failures (shown when the scenario has [faults]): robots up after
  // the decide phase, tasks lost with a failed robot (also in `failed`),
  // tasks a failure returned to their origin robot.
  std::uint64_t robots_up = 0;
  std::uint64_t lost = 0;
  std::uint64_t returned = 0;
  // Lossy messages (shown with [messages]): of `messages` sent, those that
  // arrived (late ones included) and those that arrived late.
  std::uint64_t messages_delivered = 0;
  std::uint64_t messages_late = 0;

  bool operator==(const CycleRecord&) const = default;
};

// The results of one run (model section 8): totals over the whole run, the
// rest over the measurement window [warmup, cycles).
struct Summary {
  std::uint64_t arrived = 0, completed = 0, failed = 0, pending_at_end = 0;
  std::array<std::uint64_t, 3> window_completed{};  // by priority 1..3
  std::array<std::uint64_t, 3> window_failed{};
  double cpu_payload = 0, cpu_overhead = 0, mem_payload = 0, mem_overhead = 0;
  std::uint64_t transfers_succeeded = 0, transfers_failed = 0, own_wins = 0, preemptions = 0,
                messages = 0, invalid_actions = 0;
  // Robot failures and lossy messages (window; see CycleRecord):
  // availability is the mean share of robots up, in %.
  std::uint64_t lost = 0, returned = 0;
  double availability = 100;
  std::uint64_t messages_delivered = 0, messages_late = 0;
  // Wall clock per allocator call (robot or coordinator turn), microseconds:
  // only when the run was timed, the one output that is not deterministic.
  bool timed = false;
  std::uint64_t decision_calls = 0;
  double decision_mean_us = 0, decision_p99_us = 0;
};

// What a run noticed about the allocator's behaviour that is not a result of
// the model: kept out of the metrics, so the result files do not change,
// and reported as warnings by the command line.
struct MRTA_API Diagnostics {
  // Requests the host refused over the whole run (warm-up included), by
  // status: refused[i] counts status -i (MRTA_E_NO_FIT is -2, ...);
  // refused[0] any status outside the header's range.
  static constexpr std::size_t kCodes = 10;
  std::array<std::uint64_t, kCodes> refused{};
  struct Refusal {
    std::int64_t cycle = 0;
    std::size_t replication = 0;  // set by merge()
    // The turn: "robot" (robot), "answer" (robot answering an offer) or
    // "coordinator" (area).
    const char* turn = "robot";
    int robot = -1;
    int area = -1;
    const char* service = "";  // the host service refused, e.g. "run"
    std::int32_t status = 0;   // an mrta_status of mrta/policy.h
  };
  std::optional<Refusal> first_refusal;
  // Offers broadcast while the allocator has no `answer`: no robot could
  // bid or accept, so each is a transfer that could never happen.
  std::uint64_t offers_without_answer = 0;

  [[nodiscard]] std::uint64_t refused_total() const;
  // Adds another run's counts (replication `replication`); the first
  // refusal stays the one of the earliest replication that had one.
  void merge(const Diagnostics& other, std::size_t replication);
  // One line per problem, without a "warning: " prefix; empty when none.
  // `runs` is the number of runs merged (named when more than one).
  [[nodiscard]] std::vector<std::string> warnings(const std::string& allocator,
                                                  std::size_t runs) const;
};

// One allocator's run on one trace.
struct AllocatorResult {
  std::string name;                 // the allocator's name in the scenario
  std::vector<CycleRecord> cycles;  // one per cycle, warm-up included
  Summary summary;
  Diagnostics diagnostics;  // not part of any result file
};

// ---- The summary metrics: one list for every table and file ----

// A metric of Summary, in the column order of runs.csv and aggregate.csv
// (docs/scenarios.md). The decision-time metrics exist only for timed runs.
struct MetricInfo {
  const char* name;  // e.g. "completed_window"
  bool integer;      // a count (printed without decimals)
  bool timing;       // wall clock: absent when the run was not timed
  // The extension (mrta::Extension bits, mrta/scenario.hpp) the metric
  // belongs to; 0 for the published metrics. A result file shows it only
  // for a scenario that turns the extension on (shown_metrics).
  std::uint32_t extension = 0;
};
// Every metric, the extensions' included.
MRTA_API const std::vector<MetricInfo>& summary_metrics();
// The indices into summary_metrics() of the metrics a result file of a
// scenario with these extensions (active_extensions) shows, in order: with
// none, exactly the published metrics.
MRTA_API const std::vector<std::size_t>& shown_metrics(std::uint32_t extensions);
// The summary's values in summary_metrics() order.
MRTA_API std::vector<double> metric_values(const Summary& summary);
// The index of a metric in summary_metrics(); nullopt for an unknown name.
MRTA_API std::optional<std::size_t> metric_index(std::string_view name);

// ---- Statistics over replications ----

// Mean, sample standard deviation (divisor n - 1) and the two-sided 95%
// Student-t interval mean -/+ t(0.975, n - 1) * sd / sqrt(n). With n = 1 the
// interval is the mean itself.
struct Estimate {
  std::size_t n = 0;
  double mean = 0;
  double sd = 0;
  double ci95_low = 0;
  double ci95_high = 0;
};

// A paired comparison of a and b measured on the same replications (common
// random numbers): `difference` estimates a[i] - b[i]; welch_* is Welch's
// unpaired interval of the same samples, to show what pairing gains.
struct PairedDifference {
  Estimate difference;
  double welch_ci95_low = 0;
  double welch_ci95_high = 0;
};

// The metric values of one allocator's run (summary_metrics() order), as an
// aggregation reads them.
struct RunValues {
  bool timed = false;  // whether the timing metrics exist
  std::vector<double> values;
};

// Every estimate and paired difference of one comparison: allocators x
// replications on the same traces.
struct Aggregates {
  std::vector<std::string> allocators;
  // estimates[a][k]: allocator a's metric k over the replications where its
  // run finished (and, for a timing metric, was timed); nullopt when none.
  std::vector<std::vector<std::optional<Estimate>>> estimates;
  // One per unordered pair of allocators a < b, in list order (a-major).
  struct Pair {
    std::size_t a = 0;
    std::size_t b = 0;
    // differences[k]: a - b of metric k over the replications where both
    // finished; nullopt when none did.
    std::vector<std::optional<PairedDifference>> differences;
  };
  std::vector<Pair> pairs;
};

// The one aggregation routine behind every table and file (aggregate.csv,
// paired.csv, the "aggregate" and "paired" blocks of summary.json, the
// console table, and a sweep's tables per point). runs[r][a] is allocator
// a's run in replication r, null when it failed or is missing.
MRTA_API Aggregates aggregate(const std::vector<std::string>& allocators,
                              const std::vector<std::vector<const RunValues*>>& runs);

// The statistics themselves. REQUIRES: !values.empty(), and for the paired
// one a.size() == b.size() (throws mrta::Error otherwise).
MRTA_API Estimate estimate(std::span<const double> values);
MRTA_API PairedDifference paired_difference(std::span<const double> a, std::span<const double> b);

}  // namespace mrta

#endif  // MRTA_RESULTS_HPP
