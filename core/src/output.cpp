#include "output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>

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

std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\n") == std::string_view::npos) {
    return std::string(text);
  }
  std::string out = "\"";
  for (const char c : text) {
    out += c == '"' ? std::string("\"\"") : std::string(1, c);
  }
  return out + "\"";
}

}  // namespace

void write_atomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path temporary =
      path.parent_path() / fmt::format(".{}.tmp.{}", path.filename().string(), ::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw std::runtime_error(fmt::format("{}: cannot write", temporary.string()));
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw std::runtime_error(
        fmt::format("{}: cannot rename into place: {}", path.string(), error.message()));
  }
}

std::string summary_json(const RunReport& report) {
  const Scenario& s = *report.scenario;
  std::string out = "{\n";
  out += fmt::format("  \"mrtasim_version\": {},\n", json_string(kVersion));
  out += fmt::format("  \"scenario\": {},\n", json_string(s.name));
  out += fmt::format("  \"seed\": {},\n", report.seed);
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
  std::string out =
      "scenario,seed,allocator,cycle,arrived,completed_1,completed_2,completed_3,failed_1,"
      "failed_2,failed_3,queued,reserved,running,cpu_payload,cpu_overhead,mem_payload,"
      "mem_overhead,transfers_succeeded,transfers_failed,own_wins,preemptions,messages,"
      "invalid_actions\n";
  const std::string scenario = csv_field(report.scenario->name);
  for (const AllocatorResult& r : report.results) {
    const std::string name = csv_field(r.name);
    for (const CycleRecord& c : r.cycles) {
      out += fmt::format(
          "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", scenario,
          report.seed, name, c.cycle, c.arrived, c.completed[0], c.completed[1], c.completed[2],
          c.failed[0], c.failed[1], c.failed[2], c.queued, c.reserved, c.running,
          number(c.cpu_payload), number(c.cpu_overhead), number(c.mem_payload),
          number(c.mem_overhead), c.transfers_succeeded, c.transfers_failed, c.own_wins,
          c.preemptions, c.messages, c.invalid_actions);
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

}  // namespace mrta
