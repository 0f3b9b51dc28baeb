// The CSV result files: cycles.csv and cycles_all.csv (one row per cycle),
// runs.csv (one row per run), aggregate.csv and paired.csv (the statistics
// of mrta::aggregate), and the fields a sweep's tables share with them.
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <iterator>
#include <system_error>

#include "numbers.hpp"
#include "output.hpp"
#include "version.hpp"

namespace mrta {
namespace {

// The columns of cycles.csv after "scenario,seed,allocator", in order: the
// one list its header and its rows are made from.
struct CycleColumn {
  const char* name;
  void (*append)(std::string& out, const CycleRecord&);  // the field, after a comma
};

// The per-cycle rows are most of a run's output (800 rows of 21 numbers
// for the baseline): std::to_chars writes a field without parsing a format
// string, a few times faster than fmt::format_to, and gives the same text
// for integers and for "{:.6f}" of a finite double (correctly rounded in
// both, ties to even).
void append_integer(std::string& out, std::integral auto value) {
  std::array<char, 24> text;
  text[0] = ',';
  const auto end = std::to_chars(text.data() + 1, text.data() + text.size(), value).ptr;
  out.append(text.data(), end);
}

template <auto Member>
void count(std::string& out, const CycleRecord& c) {
  append_integer(out, c.*Member);
}
template <auto Member, std::size_t I>
void count_of(std::string& out, const CycleRecord& c) {
  append_integer(out, (c.*Member)[I]);
}
template <auto Member>
void share(std::string& out, const CycleRecord& c) {
  const double value = c.*Member;
  std::array<char, 48> text;
  text[0] = ',';
  const auto [end, error] =
      std::to_chars(text.data() + 1, text.data() + text.size(), value, std::chars_format::fixed, 6);
  if (error == std::errc{} && std::isfinite(value)) {
    out.append(text.data(), end);
  } else {
    // Not a share of a robot's capacity (a huge or non-finite value): as
    // number() prints it.
    fmt::format_to(std::back_inserter(out), ",{:.6f}", value);
  }
}

const CycleColumn kCycleColumns[] = {
    {"cycle", count<&CycleRecord::cycle>},
    {"arrived", count<&CycleRecord::arrived>},
    {"completed_1", count_of<&CycleRecord::completed, 0>},
    {"completed_2", count_of<&CycleRecord::completed, 1>},
    {"completed_3", count_of<&CycleRecord::completed, 2>},
    {"failed_1", count_of<&CycleRecord::failed, 0>},
    {"failed_2", count_of<&CycleRecord::failed, 1>},
    {"failed_3", count_of<&CycleRecord::failed, 2>},
    {"queued", count<&CycleRecord::queued>},
    {"reserved", count<&CycleRecord::reserved>},
    {"running", count<&CycleRecord::running>},
    {"cpu_payload", share<&CycleRecord::cpu_payload>},
    {"cpu_overhead", share<&CycleRecord::cpu_overhead>},
    {"mem_payload", share<&CycleRecord::mem_payload>},
    {"mem_overhead", share<&CycleRecord::mem_overhead>},
    {"transfers_succeeded", count<&CycleRecord::transfers_succeeded>},
    {"transfers_failed", count<&CycleRecord::transfers_failed>},
    {"own_wins", count<&CycleRecord::own_wins>},
    {"preemptions", count<&CycleRecord::preemptions>},
    {"messages", count<&CycleRecord::messages>},
    {"invalid_actions", count<&CycleRecord::invalid_actions>},
};

// The per-cycle columns of the extensions (docs/scenarios.md), after the
// published ones, each only when the scenario turns its extension on.
struct ExtensionColumn {
  CycleColumn column;
  std::uint32_t extension;
};
const ExtensionColumn kExtensionColumns[] = {
    {{"robots_up", count<&CycleRecord::robots_up>}, kExtensionFaults},
    {{"lost", count<&CycleRecord::lost>}, kExtensionFaults},
    {{"returned", count<&CycleRecord::returned>}, kExtensionFaults},
    {{"messages_delivered", count<&CycleRecord::messages_delivered>}, kExtensionMessages},
    {{"messages_late", count<&CycleRecord::messages_late>}, kExtensionMessages},
};

// The columns of cycles.csv for a scenario with these extensions.
std::vector<CycleColumn> cycle_columns(std::uint32_t extensions) {
  std::vector<CycleColumn> columns(std::begin(kCycleColumns), std::end(kCycleColumns));
  for (const ExtensionColumn& extra : kExtensionColumns) {
    if ((extra.extension & extensions) != 0) {
      columns.push_back(extra.column);
    }
  }
  return columns;
}

std::string cycles_header(const std::vector<CycleColumn>& columns) {
  std::string out = "scenario,seed,allocator";
  for (const CycleColumn& column : columns) {
    out += fmt::format(",{}", column.name);
  }
  return out + "\n";
}

// `prefix` (e.g. "3,") goes before every row.
void append_cycle_rows(std::string& out, const std::vector<CycleColumn>& columns,
                       const std::string& prefix, const std::string& scenario, std::uint64_t seed,
                       const AllocatorResult& r) {
  const std::string start = fmt::format("{}{},{},{}", prefix, scenario, seed, csv_field(r.name));
  // About 90 bytes a row after `start`: one allocation, not a doubling.
  out.reserve(out.size() + r.cycles.size() * (start.size() + 128));
  for (const CycleRecord& c : r.cycles) {
    out += start;
    for (const CycleColumn& column : columns) {
      column.append(out, c);
    }
    out += '\n';
  }
}

}  // namespace

std::string metric_fields(const std::vector<double>& values, bool timed,
                          const std::vector<std::size_t>& shown) {
  const auto& metrics = summary_metrics();
  std::string out;
  for (const std::size_t k : shown) {
    out += ",";
    if (!metrics[k].timing || timed) {
      out += metric_text(k, values[k]);
    }
  }
  return out;
}

std::string metric_header(const std::vector<std::size_t>& shown) {
  std::string out;
  for (const std::size_t k : shown) {
    out += fmt::format(",{}", summary_metrics()[k].name);
  }
  return out;
}

std::string estimate_fields(const std::optional<Estimate>& e) {
  if (!e) {
    return "0,,,,";
  }
  return fmt::format("{},{},{},{},{}", e->n, stat_number(e->mean), stat_number(e->sd),
                     stat_number(e->ci95_low), stat_number(e->ci95_high));
}

std::string paired_fields(const std::optional<PairedDifference>& p) {
  if (!p) {
    return "0,,,,,,";
  }
  return fmt::format("{},{},{},{},{},{},{}", p->difference.n, stat_number(p->difference.mean),
                     stat_number(p->difference.sd), stat_number(p->difference.ci95_low),
                     stat_number(p->difference.ci95_high), stat_number(p->welch_ci95_low),
                     stat_number(p->welch_ci95_high));
}

std::string cycles_csv(const RunReport& report) {
  const std::vector<CycleColumn> columns = cycle_columns(active_extensions(*report.scenario));
  std::string out = cycles_header(columns);
  const std::string scenario = csv_field(report.scenario->name);
  for (const AllocatorResult* r : report.results) {
    append_cycle_rows(out, columns, "", scenario, report.seed, *r);
  }
  return out;
}

std::string cycles_all_csv(const Replications& reps) {
  const std::vector<CycleColumn> columns = cycle_columns(active_extensions(*reps.scenario));
  std::string out = "replication," + cycles_header(columns);
  const std::string scenario = csv_field(reps.scenario->name);
  for (std::size_t r = 0; r < reps.results.size(); ++r) {
    const std::string prefix = fmt::format("{},", r);
    for (const auto& result : reps.results[r]) {
      if (result) {
        append_cycle_rows(out, columns, prefix, scenario, reps.seeds[r], *result);
      }
    }
  }
  return out;
}

std::string runs_csv(const Replications& reps) {
  const std::vector<std::size_t>& shown = shown_metrics(active_extensions(*reps.scenario));
  std::string out = "scenario,seed,replication,mrtasim_version,allocator";
  out += metric_header(shown);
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
      out += metric_fields(metric_values(result->summary), result->summary.timed, shown);
      out += "\n";
    }
  }
  return out;
}

std::string aggregate_csv(const Replications& reps) {
  const auto& metrics = summary_metrics();
  const std::vector<std::size_t>& shown = shown_metrics(active_extensions(*reps.scenario));
  const Aggregates aggregates = aggregate(reps);
  std::string out = "scenario,allocator,metric,n,mean,sd,ci95_low,ci95_high\n";
  const std::string scenario = csv_field(reps.scenario->name);
  for (std::size_t a = 0; a < reps.allocators.size(); ++a) {
    for (const std::size_t k : shown) {
      out += fmt::format("{},{},{},{}\n", scenario, csv_field(reps.allocators[a]), metrics[k].name,
                         estimate_fields(aggregates.estimates[a][k]));
    }
  }
  return out;
}

std::string paired_csv(const Replications& reps) {
  const auto& metrics = summary_metrics();
  const std::vector<std::size_t>& shown = shown_metrics(active_extensions(*reps.scenario));
  const Aggregates aggregates = aggregate(reps);
  std::string out =
      "scenario,allocator_a,allocator_b,metric,n,mean_diff,sd_diff,ci95_low,ci95_high,"
      "welch_ci95_low,welch_ci95_high\n";
  const std::string scenario = csv_field(reps.scenario->name);
  for (const Aggregates::Pair& pair : aggregates.pairs) {
    for (const std::size_t k : shown) {
      out += fmt::format("{},{},{},{},{}\n", scenario, csv_field(reps.allocators[pair.a]),
                         csv_field(reps.allocators[pair.b]), metrics[k].name,
                         paired_fields(pair.differences[k]));
    }
  }
  return out;
}

}  // namespace mrta
