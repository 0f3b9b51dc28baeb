#include "output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <span>
#include <stdexcept>

#include "random.hpp"
#include "stats.hpp"
#include "version.hpp"

namespace mrta {
namespace {

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// Fixed precision keeps the files byte-identical across runs and machines.
std::string number(double value) {
  return fmt::format("{:.6f}", value);
}

// Statistics: fixed precision, and -0 printed as 0.
std::string stat_number(double value) {
  return number(value == 0 ? 0.0 : value);
}

// The metric values of every finished run: values[r][a], nullopt for a run
// that failed; `timed[r][a]` tells whether the timing metrics exist.
struct MetricTable {
  std::vector<std::vector<std::optional<std::vector<double>>>> values;
  std::vector<std::vector<bool>> timed;

  explicit MetricTable(const Replications& reps) {
    for (const auto& replication : reps.results) {
      auto& row = values.emplace_back();
      auto& timed_row = timed.emplace_back();
      for (const auto& result : replication) {
        row.push_back(result ? std::optional(metric_values(result->summary)) : std::nullopt);
        timed_row.push_back(result && result->summary.timed);
      }
    }
  }
  [[nodiscard]] bool usable(std::size_t r, std::size_t a, std::size_t metric) const {
    return values[r][a].has_value() && (!summary_metrics()[metric].timing || timed[r][a]);
  }
  // Allocator a's values of `metric` over the replications where it exists.
  [[nodiscard]] std::vector<double> column(std::size_t a, std::size_t metric) const {
    std::vector<double> out;
    for (std::size_t r = 0; r < values.size(); ++r) {
      if (usable(r, a, metric)) {
        out.push_back((*values[r][a])[metric]);
      }
    }
    return out;
  }
  // Both allocators' values over the replications where both exist.
  [[nodiscard]] std::pair<std::vector<double>, std::vector<double>> pair(std::size_t a,
                                                                         std::size_t b,
                                                                         std::size_t metric) const {
    std::pair<std::vector<double>, std::vector<double>> out;
    for (std::size_t r = 0; r < values.size(); ++r) {
      if (usable(r, a, metric) && usable(r, b, metric)) {
        out.first.push_back((*values[r][a])[metric]);
        out.second.push_back((*values[r][b])[metric]);
      }
    }
    return out;
  }
};

std::optional<stats::Estimate> estimate_of(const std::vector<double>& values) {
  return values.empty() ? std::nullopt : std::optional(stats::estimate(values));
}

std::optional<stats::Paired> paired_of(
    const std::pair<std::vector<double>, std::vector<double>>& p) {
  return p.first.empty() ? std::nullopt : std::optional(stats::compare_paired(p.first, p.second));
}

std::string aggregate_json(const Replications& reps, const MetricTable& table) {
  const auto& metrics = summary_metrics();
  std::string out = "  \"aggregate\": {";
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    out += fmt::format("{}\n    {}: {{", a == 0 ? "" : ",", json_string(reps.allocators[a]));
    for (std::size_t k = 0; k < metrics.size(); ++k) {
      const auto e = estimate_of(table.column(a, k));
      out += fmt::format("{}\n      {}: ", k == 0 ? "" : ",", json_string(metrics[k].name));
      if (e) {
        out += fmt::format(
            "{{\"n\": {}, \"mean\": {}, \"sd\": {}, \"ci95_low\": {}, \"ci95_high\": {}}}", e->n,
            stat_number(e->mean), stat_number(e->sd), stat_number(e->ci95_low),
            stat_number(e->ci95_high));
      } else {
        out += "{\"n\": 0, \"mean\": null, \"sd\": null, \"ci95_low\": null, \"ci95_high\": null}";
      }
    }
    out += "\n    }";
  }
  return out + (reps.allocators.empty() ? "}" : "\n  }");
}

std::string paired_json(const Replications& reps, const MetricTable& table) {
  const auto& metrics = summary_metrics();
  std::string out = "  \"paired\": {";
  bool first_a = true;
  for (std::size_t a = 0; a + 1 < reps.allocators.size(); ++a) {
    out += fmt::format("{}\n    {}: {{", first_a ? "" : ",", json_string(reps.allocators[a]));
    first_a = false;
    for (std::size_t b = a + 1; b < reps.allocators.size(); ++b) {
      out +=
          fmt::format("{}\n      {}: {{", b == a + 1 ? "" : ",", json_string(reps.allocators[b]));
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        const auto p = paired_of(table.pair(a, b, k));
        out += fmt::format("{}\n        {}: ", k == 0 ? "" : ",", json_string(metrics[k].name));
        if (p) {
          out += fmt::format(
              "{{\"n\": {}, \"mean_diff\": {}, \"sd_diff\": {}, \"ci95_low\": {}, "
              "\"ci95_high\": {}, \"welch_ci95_low\": {}, \"welch_ci95_high\": {}}}",
              p->difference.n, stat_number(p->difference.mean), stat_number(p->difference.sd),
              stat_number(p->difference.ci95_low), stat_number(p->difference.ci95_high),
              stat_number(p->welch.low), stat_number(p->welch.high));
        } else {
          out +=
              "{\"n\": 0, \"mean_diff\": null, \"sd_diff\": null, \"ci95_low\": null, "
              "\"ci95_high\": null, \"welch_ci95_low\": null, \"welch_ci95_high\": null}";
        }
      }
      out += "\n      }";
    }
    out += "\n    }";
  }
  return out + (first_a ? "}" : "\n  }");
}

const char* const kCyclesHeader =
    "scenario,seed,allocator,cycle,arrived,completed_1,completed_2,completed_3,failed_1,"
    "failed_2,failed_3,queued,reserved,running,cpu_payload,cpu_overhead,mem_payload,"
    "mem_overhead,transfers_succeeded,transfers_failed,own_wins,preemptions,messages,"
    "invalid_actions\n";

// `prefix` (e.g. "3,") goes before every row.
void append_cycle_rows(std::string& out, const std::string& prefix, const std::string& scenario,
                       std::uint64_t seed, const AllocatorResult& r) {
  const std::string name = csv_field(r.name);
  for (const CycleRecord& c : r.cycles) {
    out += prefix;
    out +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                    scenario, seed, name, c.cycle, c.arrived, c.completed[0], c.completed[1],
                    c.completed[2], c.failed[0], c.failed[1], c.failed[2], c.queued, c.reserved,
                    c.running, number(c.cpu_payload), number(c.cpu_overhead), number(c.mem_payload),
                    number(c.mem_overhead), c.transfers_succeeded, c.transfers_failed, c.own_wins,
                    c.preemptions, c.messages, c.invalid_actions);
  }
}

}  // namespace

std::string metric_fields(const std::vector<double>& values, bool timed) {
  const auto& metrics = summary_metrics();
  std::string out;
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    if (metrics[k].timing && !timed) {
      out += ",";
    } else if (metrics[k].integer) {
      out += fmt::format(",{:.0f}", values[k]);
    } else {
      out += fmt::format(",{}", number(values[k]));
    }
  }
  return out;
}

std::string estimate_fields(const std::vector<double>& sample) {
  if (sample.empty()) {
    return "0,,,,";
  }
  const stats::Estimate e = stats::estimate(sample);
  return fmt::format("{},{},{},{},{}", e.n, stat_number(e.mean), stat_number(e.sd),
                     stat_number(e.ci95_low), stat_number(e.ci95_high));
}

std::string paired_fields(const std::vector<double>& a, const std::vector<double>& b) {
  const auto p = paired_of({a, b});
  if (!p) {
    return "0,,,,,,";
  }
  return fmt::format("{},{},{},{},{},{},{}", p->difference.n, stat_number(p->difference.mean),
                     stat_number(p->difference.sd), stat_number(p->difference.ci95_low),
                     stat_number(p->difference.ci95_high), stat_number(p->welch.low),
                     stat_number(p->welch.high));
}

std::uint64_t replication_seed(std::uint64_t seed, std::size_t replication) {
  return replication == 0 ? seed : derive_seed(seed, fmt::format("replication:{}", replication));
}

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
          m.decision_mean_us,
          m.decision_p99_us};
}

void write_atomically(const std::filesystem::path& path, const std::string& content) {
  // A name no other thread, process or host writing the same directory
  // picks (sweep shards on a shared file system write one manifest).
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t process_salt = std::random_device{}();
  const std::filesystem::path temporary =
      path.parent_path() / fmt::format(".{}.tmp.{}.{:x}.{}", path.filename().string(), ::getpid(),
                                       process_salt, counter.fetch_add(1));
  const auto fail = [&](std::string_view what) {
    const int code = errno;
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(code)));
  };
  // POSIX calls rather than a stream: the data must be on the disk (fsync)
  // before the rename makes it visible, or a power loss could leave a
  // complete-looking name over an empty file.
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    fail("cannot create a temporary file beside it");
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ::ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      ::close(fd);
      fail("cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("cannot flush to disk");
  }
  if (::close(fd) != 0) {
    fail("cannot write");
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    fail("cannot rename into place");
  }
  // The rename itself is durable once the directory is flushed; a file
  // system that cannot fsync a directory still has the file.
  const std::filesystem::path dir = path.parent_path().empty() ? "." : path.parent_path();
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

bool is_temporary_file(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  return name.starts_with('.') && name.find(".tmp.") != std::string::npos;
}

std::string summary_json(const RunReport& report, const Replications* replications) {
  const Scenario& s = *report.scenario;
  const bool replicated = replications != nullptr && replications->results.size() > 1;
  std::string out = "{\n";
  out += fmt::format("  \"mrtasim_version\": {},\n", json_string(kVersion));
  out += fmt::format("  \"scenario\": {},\n", json_string(s.name));
  out += fmt::format("  \"seed\": {},\n", report.seed);
  if (replicated) {
    out += fmt::format("  \"replications\": {},\n", replications->results.size());
  }
  out += fmt::format("  \"cycles\": {},\n", s.cycles);
  out += fmt::format("  \"warmup\": {},\n", s.warmup);
  out += fmt::format("  \"robots\": {},\n", s.robots.size());
  out += fmt::format("  \"areas\": {},\n", s.n_areas);
  out += fmt::format("  \"range\": {},\n", s.range_hops == kUnboundedRange
                                               ? std::string("\"all\"")
                                               : fmt::format("{}", s.range_hops));
  out += "  \"allocators\": {";
  bool first = true;
  for (const AllocatorResult& r : report.results) {
    const Summary& m = r.summary;
    out += first ? "\n" : ",\n";
    first = false;
    out += fmt::format("    {}: {{\n", json_string(r.name));
    out += fmt::format(
        "      \"totals\": {{\"arrived\": {}, \"completed\": {}, \"failed\": {}, "
        "\"pending_at_end\": {}}},\n",
        m.arrived, m.completed, m.failed, m.pending_at_end);
    out += "      \"window\": {\n";
    out += fmt::format("        \"completed\": {{\"1\": {}, \"2\": {}, \"3\": {}}},\n",
                       m.window_completed[0], m.window_completed[1], m.window_completed[2]);
    out += fmt::format("        \"failed\": {{\"1\": {}, \"2\": {}, \"3\": {}}},\n",
                       m.window_failed[0], m.window_failed[1], m.window_failed[2]);
    out += fmt::format(
        "        \"load\": {{\"cpu_payload\": {}, \"cpu_overhead\": {}, \"mem_payload\": {}, "
        "\"mem_overhead\": {}}},\n",
        number(m.cpu_payload), number(m.cpu_overhead), number(m.mem_payload),
        number(m.mem_overhead));
    out += fmt::format(
        "        \"transfers\": {{\"succeeded\": {}, \"failed\": {}, \"own_wins\": {}}},\n",
        m.transfers_succeeded, m.transfers_failed, m.own_wins);
    out += fmt::format("        \"preemptions\": {},\n", m.preemptions);
    out += fmt::format("        \"messages\": {},\n", m.messages);
    out += fmt::format("        \"invalid_actions\": {}\n", m.invalid_actions);
    out += "      },\n";
    if (m.timed) {
      out +=
          fmt::format("      \"decision_time_us\": {{\"mean\": {}, \"p99\": {}, \"calls\": {}}}\n",
                      number(m.decision_mean_us), number(m.decision_p99_us), m.decision_calls);
    } else {
      out += "      \"decision_time_us\": null\n";
    }
    out += "    }";
  }
  out += report.results.empty() ? "}" : "\n  }";
  if (replicated) {
    const MetricTable table(*replications);
    out += ",\n";
    out += aggregate_json(*replications, table);
    out += ",\n";
    out += paired_json(*replications, table);
  }
  if (!report.errors.empty()) {
    out += ",\n  \"errors\": {";
    bool first_error = true;
    for (const auto& [name, message] : report.errors) {
      out += fmt::format("{}\n    {}: {}", first_error ? "" : ",", json_string(name),
                         json_string(message));
      first_error = false;
    }
    out += "\n  }";
  }
  out += "\n}\n";
  return out;
}

std::string cycles_csv(const RunReport& report) {
  std::string out = kCyclesHeader;
  const std::string scenario = csv_field(report.scenario->name);
  for (const AllocatorResult& r : report.results) {
    append_cycle_rows(out, "", scenario, report.seed, r);
  }
  return out;
}

std::string cycles_all_csv(const Replications& reps) {
  std::string out = std::string("replication,") + kCyclesHeader;
  const std::string scenario = csv_field(reps.scenario->name);
  for (std::size_t r = 0; r < reps.results.size(); ++r) {
    const std::string prefix = fmt::format("{},", r);
    for (const auto& result : reps.results[r]) {
      if (result) {
        append_cycle_rows(out, prefix, scenario, reps.seeds[r], *result);
      }
    }
  }
  return out;
}

std::string runs_csv(const Replications& reps) {
  const auto& metrics = summary_metrics();
  std::string out = "scenario,seed,replication,mrtasim_version,allocator";
  for (const MetricInfo& metric : metrics) {
    out += fmt::format(",{}", metric.name);
  }
  out += "\n";
  const std::string scenario = csv_field(reps.scenario->name);
  const std::string version = csv_field(kVersion);
  for (std::size_t r = 0; r < reps.results.size(); ++r) {
    for (const auto& result : reps.results[r]) {
      if (!result) {
        continue;
      }
      out += fmt::format("{},{},{},{},{}", scenario, reps.seeds[r], r, version,
                         csv_field(result->name));
      out += metric_fields(metric_values(result->summary), result->summary.timed);
      out += "\n";
    }
  }
  return out;
}

std::string aggregate_csv(const Replications& reps) {
  const auto& metrics = summary_metrics();
  const MetricTable table(reps);
  std::string out = "scenario,allocator,metric,n,mean,sd,ci95_low,ci95_high\n";
  const std::string scenario = csv_field(reps.scenario->name);
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    for (std::size_t k = 0; k < metrics.size(); ++k) {
      out += fmt::format("{},{},{},{}\n", scenario, csv_field(reps.allocators[a]), metrics[k].name,
                         estimate_fields(table.column(a, k)));
    }
  }
  return out;
}

std::string paired_csv(const Replications& reps) {
  const auto& metrics = summary_metrics();
  const MetricTable table(reps);
  std::string out =
      "scenario,allocator_a,allocator_b,metric,n,mean_diff,sd_diff,ci95_low,ci95_high,"
      "welch_ci95_low,welch_ci95_high\n";
  const std::string scenario = csv_field(reps.scenario->name);
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    for (std::size_t b = a + 1; b < reps.allocators.size(); ++b) {
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        const auto [values_a, values_b] = table.pair(a, b, k);
        out += fmt::format("{},{},{},{},{}\n", scenario, csv_field(reps.allocators[a]),
                           csv_field(reps.allocators[b]), metrics[k].name,
                           paired_fields(values_a, values_b));
      }
    }
  }
  return out;
}

std::string results_table(const RunReport& report) {
  const Scenario& s = *report.scenario;
  std::string out = fmt::format("{}: {} robots, {} cycles (window {}..{}), seed {}\n", s.name,
                                s.robots.size(), s.cycles, s.warmup, s.cycles - 1, report.seed);
  out += fmt::format("{:<12} {:>17} {:>17} {:>13} {:>13} {:>13} {:>7} {:>9}\n", "allocator",
                     "completed 1/2/3", "failed 1/2/3", "cpu % (+ovh)", "mem % (+ovh)",
                     "transfers ok/x", "preempt", "messages");
  for (const AllocatorResult& r : report.results) {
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

std::size_t metric_position(std::string_view name) {
  const auto& metrics = summary_metrics();
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    if (name == metrics[k].name) {
      return k;
    }
  }
  throw std::logic_error(fmt::format("no metric '{}'", name));
}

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
  const MetricTable table(reps);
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
      const auto e = estimate_of(table.column(a, metric_position(columns[c].metric)));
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
    const std::size_t k = metric_position("completed_window");
    for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
      for (std::size_t b = a + 1; b < reps.allocators.size(); ++b) {
        const auto p = paired_of(table.pair(a, b, k));
        const std::string label = pad_right(
            fmt::format("{} - {}", reps.allocators[a], reps.allocators[b]), 2 * name_width + 3);
        if (!p) {
          out += fmt::format("  {}  -\n", label);
          continue;
        }
        out += fmt::format("  {}  {:>+9.1f} ± {:.1f}  (± {:.1f})\n", label, p->difference.mean,
                           (p->difference.ci95_high - p->difference.ci95_low) / 2,
                           (p->welch.high - p->welch.low) / 2);
      }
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
