// The console tables of `mrtasim run`: one run's window results, and mean
// -/+ 95% half width per allocator over replications (mrta::aggregate).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "output.hpp"

namespace mrta {

std::string results_table(const RunReport& report) {
  const Scenario& s = *report.scenario;
  std::string out = fmt::format("{}: {} robots, {} cycles (window {}..{}), seed {}\n", s.name,
                                s.robots.size(), s.cycles, s.warmup, s.cycles - 1, report.seed);
  out += fmt::format("{:<12} {:>17} {:>17} {:>13} {:>13} {:>13} {:>7} {:>9}\n", "allocator",
                     "completed 1/2/3", "failed 1/2/3", "cpu % (+ovh)", "mem % (+ovh)",
                     "transfers ok/x", "preempt", "messages");
  for (const AllocatorResult* run : report.results) {
    const AllocatorResult& r = *run;
    const Summary& m = r.summary;
    out += fmt::format(
        "{:<12} {:>17} {:>17} {:>13} {:>13} {:>13} {:>7} {:>9}\n", r.name,
        fmt::format("{}/{}/{}", m.window_completed[0], m.window_completed[1],
                    m.window_completed[2]),
        fmt::format("{}/{}/{}", m.window_failed[0], m.window_failed[1], m.window_failed[2]),
        fmt::format("{:.1f}+{:.1f}", m.cpu_payload, m.cpu_overhead),
        fmt::format("{:.1f}+{:.1f}", m.mem_payload, m.mem_overhead),
        fmt::format("{}/{}", m.transfers_succeeded, m.transfers_failed), m.preemptions, m.messages);
  }
  for (const auto& [name, message] : report.errors) {
    out += fmt::format("{:<12} FAILED: {}\n", name, message);
  }
  return out;
}

namespace {

// Display width of UTF-8 text (one column per code point).
std::size_t display_width(std::string_view text) {
  std::size_t width = 0;
  for (const char c : text) {
    width += (static_cast<unsigned char>(c) & 0xC0U) != 0x80U ? 1 : 0;
  }
  return width;
}

std::string pad_left(const std::string& text, std::size_t width) {
  const std::size_t w = display_width(text);
  return w >= width ? text : std::string(width - w, ' ') + text;
}

std::string pad_right(const std::string& text, std::size_t width) {
  const std::size_t w = display_width(text);
  return w >= width ? text : text + std::string(width - w, ' ');
}

// The half width to two significant digits and the mean to the same
// decimal place (at most 3 decimals); `decimals` when the half width is 0.
std::string mean_and_half(double mean, double low, double high, int decimals) {
  const double half = (high - low) / 2;
  if (half > 0) {
    decimals = std::clamp(1 - static_cast<int>(std::floor(std::log10(half))), 0, 3);
  }
  return fmt::format("{:.{}f} ± {:.{}f}", mean, decimals, half, decimals);
}

}  // namespace

std::string replications_table(const Replications& reps) {
  const Scenario& s = *reps.scenario;
  const std::size_t n = reps.results.size();
  const Aggregates aggregates = aggregate(reps);
  std::string out = fmt::format(
      "{}: {} robots, {} cycles (window {}..{}), {} replications from seed {}; mean ± 95% CI "
      "half width\n",
      s.name, s.robots.size(), s.cycles, s.warmup, s.cycles - 1, n, reps.seeds.at(0));
  struct Column {
    const char* header;
    const char* metric;
    int decimals;
  };
  const std::vector<Column> columns = {
      {"completed", "completed_window", 0},
      {"failed 1", "failed_1", 0},
      {"failed 2", "failed_2", 0},
      {"failed 3", "failed_3", 0},
      {"cpu %", "cpu_payload", 1},
      {"cpu ovh %", "cpu_overhead", 1},
      {"transfers ok", "transfers_succeeded", 0},
      {"transfers x", "transfers_failed", 0},
      {"preempt", "preemptions", 0},
      {"messages", "messages", 0},
  };
  // cells[a][c], then right-aligned to the widest cell of each column.
  std::vector<std::vector<std::string>> cells(reps.allocators.size());
  std::vector<std::size_t> widths;
  widths.reserve(columns.size());
  for (const Column& column : columns) {
    widths.push_back(display_width(column.header));
  }
  std::size_t name_width = display_width("allocator");
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    name_width = std::max(name_width, display_width(reps.allocators[a]));
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const auto& e = aggregates.estimates[a][metric_index(columns[c].metric).value()];
      cells[a].push_back(e ? mean_and_half(e->mean, e->ci95_low, e->ci95_high, columns[c].decimals)
                           : std::string("-"));
      widths[c] = std::max(widths[c], display_width(cells[a].back()));
    }
  }
  out += pad_right("allocator", name_width);
  for (std::size_t c = 0; c < columns.size(); ++c) {
    out += fmt::format("  {}", pad_left(columns[c].header, widths[c]));
  }
  out += "\n";
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    out += pad_right(reps.allocators[a], name_width);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      out += fmt::format("  {}", pad_left(cells[a][c], widths[c]));
    }
    out += "\n";
  }
  // How much pairing on common random numbers tightens the comparison.
  if (reps.allocators.size() > 1) {
    out +=
        "paired differences in completed (window), a - b: mean ± half width (unpaired Welch "
        "half width)\n";
    const std::size_t k = metric_index("completed_window").value();
    for (const Aggregates::Pair& pair : aggregates.pairs) {
      const auto& p = pair.differences[k];
      const std::string label =
          pad_right(fmt::format("{} - {}", reps.allocators[pair.a], reps.allocators[pair.b]),
                    2 * name_width + 3);
      if (!p) {
        out += fmt::format("  {}  -\n", label);
        continue;
      }
      out += fmt::format("  {}  {:>+9.1f} ± {:.1f}  (± {:.1f})\n", label, p->difference.mean,
                         (p->difference.ci95_high - p->difference.ci95_low) / 2,
                         (p->welch_ci95_high - p->welch_ci95_low) / 2);
    }
  }
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    std::size_t failed = 0;
    for (const auto& replication : reps.results) {
      failed += replication[a] ? 0 : 1;
    }
    if (failed > 0) {
      out += fmt::format("{}: FAILED in {} of {} replications (statistics over the others)\n",
                         reps.allocators[a], failed, n);
    }
  }
  return out;
}

}  // namespace mrta
