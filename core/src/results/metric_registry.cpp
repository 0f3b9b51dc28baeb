// The summary metrics (mrta/results.hpp): the one list that runs.csv,
// aggregate.csv, paired.csv, summary.json, the console tables and a sweep's
// tables follow, and the values of a Summary in its order.
#include <mrta/results.hpp>
#include <mrta/scenario.hpp>

#include <string_view>

namespace mrta {

const std::vector<MetricInfo>& summary_metrics() {
  static const std::vector<MetricInfo> metrics = {
      {"arrived", true, false},
      {"completed", true, false},
      {"failed", true, false},
      {"pending_at_end", true, false},
      {"completed_1", true, false},
      {"completed_2", true, false},
      {"completed_3", true, false},
      {"failed_1", true, false},
      {"failed_2", true, false},
      {"failed_3", true, false},
      {"completed_window", true, false},
      {"failed_window", true, false},
      {"cpu_payload", false, false},
      {"cpu_overhead", false, false},
      {"mem_payload", false, false},
      {"mem_overhead", false, false},
      {"transfers_succeeded", true, false},
      {"transfers_failed", true, false},
      {"own_wins", true, false},
      {"preemptions", true, false},
      {"messages", true, false},
      {"invalid_actions", true, false},
      {"lost", true, false, kExtensionFaults},
      {"returned", true, false, kExtensionFaults},
      {"availability", false, false, kExtensionFaults},
      {"messages_delivered", true, false, kExtensionMessages},
      {"messages_late", true, false, kExtensionMessages},
      {"decision_mean_us", false, true},
      {"decision_p99_us", false, true},
  };
  return metrics;
}

std::vector<double> metric_values(const Summary& m) {
  const auto d = [](std::uint64_t value) { return static_cast<double>(value); };
  const auto& c = m.window_completed;
  const auto& f = m.window_failed;
  return {d(m.arrived),
          d(m.completed),
          d(m.failed),
          d(m.pending_at_end),
          d(c[0]),
          d(c[1]),
          d(c[2]),
          d(f[0]),
          d(f[1]),
          d(f[2]),
          d(c[0] + c[1] + c[2]),
          d(f[0] + f[1] + f[2]),
          m.cpu_payload,
          m.cpu_overhead,
          m.mem_payload,
          m.mem_overhead,
          d(m.transfers_succeeded),
          d(m.transfers_failed),
          d(m.own_wins),
          d(m.preemptions),
          d(m.messages),
          d(m.invalid_actions),
          d(m.lost),
          d(m.returned),
          m.availability,
          d(m.messages_delivered),
          d(m.messages_late),
          m.decision_mean_us,
          m.decision_p99_us};
}

const std::vector<std::size_t>& shown_metrics(std::uint32_t extensions) {
  // One list per combination of the extensions, made once (the bits are
  // few): every result file asks for it.
  constexpr std::uint32_t kAll = kExtensionFaults | kExtensionMessages;
  static const auto lists = [] {
    std::vector<std::vector<std::size_t>> out(kAll + 1);
    const auto& metrics = summary_metrics();
    for (std::uint32_t bits = 0; bits <= kAll; ++bits) {
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        if ((metrics[k].extension & ~bits) == 0) {
          out[bits].push_back(k);
        }
      }
    }
    return out;
  }();
  return lists[extensions & kAll];
}

std::optional<std::size_t> metric_index(std::string_view name) {
  const auto& metrics = summary_metrics();
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    if (name == metrics[k].name) {
      return k;
    }
  }
  return std::nullopt;
}

}  // namespace mrta
