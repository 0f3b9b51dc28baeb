// summary.json: the run's settings and every allocator's summary; with
// replications also the "aggregate" and "paired" blocks of mrta::aggregate.
#include <mrta/writers.hpp>

#include <fmt/format.h>

#include <optional>
#include <string_view>

#include "numbers.hpp"
#include "output.hpp"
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

// How an allocator's summary metrics are grouped in its block: each entry a
// JSON key and either one metric or an object of (key, metric) members. The
// values and their printing come from the metric list (summary_metrics).
struct JsonMember {
  const char* key;
  const char* metric;
};
struct JsonEntry {
  const char* key;
  std::vector<JsonMember> members;  // one with a null key: a plain value
};

const std::vector<JsonEntry>& totals_layout() {
  static const std::vector<JsonEntry> layout = {{"totals",
                                                 {{"arrived", "arrived"},
                                                  {"completed", "completed"},
                                                  {"failed", "failed"},
                                                  {"pending_at_end", "pending_at_end"}}}};
  return layout;
}

const std::vector<JsonEntry>& window_layout() {
  static const std::vector<JsonEntry> layout = {
      {"completed", {{"1", "completed_1"}, {"2", "completed_2"}, {"3", "completed_3"}}},
      {"failed", {{"1", "failed_1"}, {"2", "failed_2"}, {"3", "failed_3"}}},
      {"load",
       {{"cpu_payload", "cpu_payload"},
        {"cpu_overhead", "cpu_overhead"},
        {"mem_payload", "mem_payload"},
        {"mem_overhead", "mem_overhead"}}},
      {"transfers",
       {{"succeeded", "transfers_succeeded"},
        {"failed", "transfers_failed"},
        {"own_wins", "own_wins"}}},
      {"preemptions", {{nullptr, "preemptions"}}},
      {"messages", {{nullptr, "messages"}}},
      {"invalid_actions", {{nullptr, "invalid_actions"}}},
  };
  return layout;
}

// `"key": value` or `"key": {"k": v, ...}` of one entry.
std::string json_entry(const JsonEntry& entry, const std::vector<double>& values) {
  const auto text = [&](const char* metric) {
    const std::size_t k = metric_index(metric).value();
    return metric_text(k, values[k]);
  };
  if (entry.members.size() == 1 && entry.members[0].key == nullptr) {
    return fmt::format("\"{}\": {}", entry.key, text(entry.members[0].metric));
  }
  std::string out = fmt::format("\"{}\": {{", entry.key);
  for (std::size_t i = 0; i < entry.members.size(); ++i) {
    out += fmt::format("{}\"{}\": {}", i == 0 ? "" : ", ", entry.members[i].key,
                       text(entry.members[i].metric));
  }
  return out + "}";
}

std::string estimate_json(const std::optional<Estimate>& e) {
  if (!e) {
    return "{\"n\": 0, \"mean\": null, \"sd\": null, \"ci95_low\": null, \"ci95_high\": null}";
  }
  return fmt::format("{{\"n\": {}, \"mean\": {}, \"sd\": {}, \"ci95_low\": {}, \"ci95_high\": {}}}",
                     e->n, stat_number(e->mean), stat_number(e->sd), stat_number(e->ci95_low),
                     stat_number(e->ci95_high));
}

std::string paired_json_value(const std::optional<PairedDifference>& p) {
  if (!p) {
    return "{\"n\": 0, \"mean_diff\": null, \"sd_diff\": null, \"ci95_low\": null, "
           "\"ci95_high\": null, \"welch_ci95_low\": null, \"welch_ci95_high\": null}";
  }
  return fmt::format(
      "{{\"n\": {}, \"mean_diff\": {}, \"sd_diff\": {}, \"ci95_low\": {}, "
      "\"ci95_high\": {}, \"welch_ci95_low\": {}, \"welch_ci95_high\": {}}}",
      p->difference.n, stat_number(p->difference.mean), stat_number(p->difference.sd),
      stat_number(p->difference.ci95_low), stat_number(p->difference.ci95_high),
      stat_number(p->welch_ci95_low), stat_number(p->welch_ci95_high));
}

// The window entries of the extensions a scenario turns on, after the
// published ones.
std::vector<JsonEntry> window_entries(std::uint32_t extensions) {
  std::vector<JsonEntry> entries = window_layout();
  if ((extensions & kExtensionFaults) != 0) {
    entries.push_back(
        {"faults", {{"lost", "lost"}, {"returned", "returned"}, {"availability", "availability"}}});
  }
  if ((extensions & kExtensionMessages) != 0) {
    entries.push_back(
        {"message_delivery", {{"delivered", "messages_delivered"}, {"late", "messages_late"}}});
  }
  return entries;
}

std::string aggregate_json(const Aggregates& aggregates, const std::vector<std::size_t>& shown) {
  const auto& metrics = summary_metrics();
  std::string out = "  \"aggregate\": {";
  for (std::size_t a = 0; a < aggregates.allocators.size(); ++a) {
    out += fmt::format("{}\n    {}: {{", a == 0 ? "" : ",", json_string(aggregates.allocators[a]));
    for (std::size_t i = 0; i < shown.size(); ++i) {
      const std::size_t k = shown[i];
      out += fmt::format("{}\n      {}: {}", i == 0 ? "" : ",", json_string(metrics[k].name),
                         estimate_json(aggregates.estimates[a][k]));
    }
    out += "\n    }";
  }
  return out + (aggregates.allocators.empty() ? "}" : "\n  }");
}

// Nested by allocator a, then b: the pairs come a-major, so each a's pairs
// are consecutive.
std::string paired_json(const Aggregates& aggregates, const std::vector<std::size_t>& shown) {
  const auto& metrics = summary_metrics();
  std::string out = "  \"paired\": {";
  const auto& names = aggregates.allocators;
  for (std::size_t i = 0; i < aggregates.pairs.size(); ++i) {
    const Aggregates::Pair& pair = aggregates.pairs[i];
    const bool first_of_a = i == 0 || aggregates.pairs[i - 1].a != pair.a;
    if (first_of_a) {
      out += fmt::format("{}\n    {}: {{", i == 0 ? "" : "\n    },", json_string(names[pair.a]));
    }
    out += fmt::format("{}\n      {}: {{", first_of_a ? "" : ",", json_string(names[pair.b]));
    for (std::size_t j = 0; j < shown.size(); ++j) {
      const std::size_t k = shown[j];
      out += fmt::format("{}\n        {}: {}", j == 0 ? "" : ",", json_string(metrics[k].name),
                         paired_json_value(pair.differences[k]));
    }
    out += "\n      }";
  }
  return out + (aggregates.pairs.empty() ? "}" : "\n    }\n  }");
}

}  // namespace

std::string summary_json(const RunReport& report, const Replications* replications) {
  const Scenario& s = *report.scenario;
  const bool replicated = replications != nullptr && replications->results.size() > 1;
  const std::uint32_t extensions = active_extensions(s);
  std::string out = "{\n";
  // First, so a reader can tell the layout before reading anything else.
  out += fmt::format("  \"format_version\": {},\n", kSummaryFormatVersion);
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
  // With mobility on, a distance in metres ("45 m"), not a hop count.
  out += fmt::format("  \"range\": {},\n",
                     s.range_hops == kUnboundedRange ? std::string("\"all\"")
                     : s.mobility.enabled            ? fmt::format("\"{} m\"", s.mobility.range)
                                                     : fmt::format("{}", s.range_hops));
  out += "  \"allocators\": {";
  bool first = true;
  for (const AllocatorResult* run : report.results) {
    const AllocatorResult& r = *run;
    const Summary& m = r.summary;
    const std::vector<double> values = metric_values(m);
    out += first ? "\n" : ",\n";
    first = false;
    out += fmt::format("    {}: {{\n", json_string(r.name));
    for (const JsonEntry& entry : totals_layout()) {
      out += fmt::format("      {},\n", json_entry(entry, values));
    }
    out += "      \"window\": {\n";
    const std::vector<JsonEntry> window = window_entries(extensions);
    for (std::size_t i = 0; i < window.size(); ++i) {
      out += fmt::format("        {}{}\n", json_entry(window[i], values),
                         i + 1 < window.size() ? "," : "");
    }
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
    const Aggregates aggregates = aggregate(*replications);
    out += ",\n";
    const std::vector<std::size_t>& shown = shown_metrics(extensions);
    out += aggregate_json(aggregates, shown);
    out += ",\n";
    out += paired_json(aggregates, shown);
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

}  // namespace mrta
