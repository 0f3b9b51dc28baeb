// The claims study (docs/claims.md, "Output"): one sweep campaign per
// scenario of the file (so its runs resume and are reused by fingerprint),
// the runs read back from the campaigns' runs.csv, every claim judged at
// every point, and claims.csv, sensitivity.csv and readings.csv written.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <mrta/claims.hpp>
#include <mrta/results.hpp>
#include <mrta/sweep.hpp>

#include "atomic_file.hpp"
#include "csv.hpp"
#include "errors.hpp"
#include "input_file.hpp"
#include "numbers.hpp"

namespace mrta {
namespace {

namespace fs = std::filesystem;

// A runs.csv (of `mrtasim run` or `mrtasim sweep`) read back: each point's
// runs by replication and allocator.
struct RunsTable {
  std::vector<std::string> allocators;  // in order of first appearance
  std::map<std::size_t, ClaimRuns> points;
};

RunsTable read_runs_csv(const fs::path& path, const std::vector<std::string>& known_allocators) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw ScenarioError(
        fmt::format("{}: no runs.csv: a claims scenario's results = \"DIR\" must "
                    "be the result directory of mrtasim run or mrtasim sweep",
                    name));
  }
  InputFile in(path, "runs", kMaxTraceBytes);
  std::string line;
  // A file saved with CRLF line ends reads the same.
  const auto next_line = [&] {
    const bool got = in.getline(line);
    if (got && !line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    return got;
  };
  if (!next_line()) {
    throw ScenarioError(fmt::format("{}:1: empty file", name));
  }
  const auto header = csv_fields(line);
  if (!header) {
    throw ScenarioError(fmt::format("{}:1: not a CSV header", name));
  }
  std::optional<std::size_t> point_column;
  std::optional<std::size_t> replication_column;
  std::optional<std::size_t> allocator_column;
  std::vector<std::pair<std::size_t, std::size_t>> metric_columns;  // (column, metric)
  for (std::size_t c = 0; c < header->size(); ++c) {
    const std::string& field = (*header)[c];
    if (field == "point" && !point_column) {
      point_column = c;
    } else if (field == "replication") {
      replication_column = c;
    } else if (field == "allocator") {
      allocator_column = c;
    } else if (allocator_column) {
      if (const auto k = metric_index(field)) {
        metric_columns.emplace_back(c, *k);
      }
    }
  }
  if (!replication_column || !allocator_column) {
    throw ScenarioError(fmt::format(
        "{}:1: expected the columns replication and allocator (a runs.csv of mrtasim run or "
        "sweep)",
        name));
  }
  RunsTable table;
  table.allocators = known_allocators;
  const std::size_t metrics = summary_metrics().size();
  std::size_t line_number = 1;
  while (next_line()) {
    ++line_number;
    if (line.empty()) {
      continue;
    }
    const auto fields = csv_fields(line);
    if (!fields || fields->size() != header->size()) {
      throw ScenarioError(
          fmt::format("{}:{}: expected {} fields", name, line_number, header->size()));
    }
    const auto integer = [&](std::size_t column) {
      const std::string& text = (*fields)[column];
      std::size_t value = 0;
      const auto [ptr, err] = std::from_chars(text.data(), text.data() + text.size(), value);
      // At most the replications a study may have (the table is dense).
      if (err != std::errc() || ptr != text.data() + text.size() || value >= 1'000'000) {
        throw ScenarioError(fmt::format("{}:{}: column {}: '{}' is not a count", name, line_number,
                                        (*header)[column], text));
      }
      return value;
    };
    const std::size_t point = point_column ? integer(*point_column) : 0;
    const std::size_t replication = integer(*replication_column);
    const std::string& allocator = (*fields)[*allocator_column];
    auto found = std::find(table.allocators.begin(), table.allocators.end(), allocator);
    if (found == table.allocators.end()) {
      table.allocators.push_back(allocator);
      found = table.allocators.end() - 1;
    }
    const auto a = static_cast<std::size_t>(found - table.allocators.begin());
    ClaimRuns& runs = table.points[point];
    if (runs.values.size() <= replication) {
      runs.values.resize(replication + 1);
    }
    auto& row = runs.values[replication];
    if (row.size() <= a) {
      row.resize(a + 1);
    }
    if (row[a]) {
      // Two rows for one run (e.g. concatenated shards): which is right?
      throw ScenarioError(
          fmt::format("{}:{}: a second row for point {}, replication {}, allocator {}", name,
                      line_number, point, replication, allocator));
    }
    std::vector<double> values(metrics, std::numeric_limits<double>::quiet_NaN());
    for (const auto& [column, k] : metric_columns) {
      const std::string& text = (*fields)[column];
      if (text.empty()) {
        continue;  // an untimed run's decision time
      }
      double value = 0;
      const auto [ptr, err] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (err != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) {
        throw ScenarioError(fmt::format("{}:{}: column {}: '{}' is not a number", name, line_number,
                                        (*header)[column], text));
      }
      values[k] = value;
    }
    row[a] = std::move(values);
  }
  for (auto& [point, runs] : table.points) {
    runs.allocators = table.allocators;
    for (auto& row : runs.values) {
      row.resize(table.allocators.size());
    }
  }
  return table;
}

// Forwards a campaign's news to the claims listener.
struct ScenarioListener final : SweepListener {
  ScenarioListener(ClaimsListener* listener, std::string id) : to(listener), id(std::move(id)) {}
  void warning(const std::string& text) override {
    if (to != nullptr) {
      to->warning(fmt::format("scenario {}: {}", id, text));
    }
  }
  void finished() override {
    if (to != nullptr) {
      to->scenario_finished(id);
    }
  }
  ClaimsListener* to;
  std::string id;
};

// Ten significant digits: a difference of 1e-7 (a share, a small margin)
// must not print as the 0 of its threshold.
std::string optional_number(double value, bool present) {
  return present ? fmt::format("{:.10g}", value == 0 ? 0.0 : value) : std::string();
}

std::string claims_csv(const ClaimsFile& file, const ClaimsOutcome& outcome) {
  std::string out = "point";
  for (const std::string& key : outcome.keys) {
    out += "," + csv_field(key);
  }
  out +=
      ",claim,verdict,n,comparison,relation,estimate,ci_low,ci_high,threshold,level,p_value,"
      "replications_needed,note,text\n";
  for (std::size_t p = 0; p < outcome.readings.size(); ++p) {
    const ClaimsReading& reading = outcome.readings[p];
    std::string keys;
    for (const std::string& value : reading.values) {
      keys += "," + csv_field(value);
    }
    for (std::size_t i = 0; i < reading.results.size(); ++i) {
      const ClaimResult& r = reading.results[i];
      const bool judged = r.verdict != Verdict::invalid;
      std::string needed;
      if (r.replications_needed) {
        needed = *r.replications_needed == ClaimResult::kNever
                     ? std::string("inf")
                     : fmt::format("{}", *r.replications_needed);
      }
      const std::vector<std::string> fields = {
          fmt::format("{}{}", p, keys),
          csv_field(r.id),
          std::string(verdict_name(r.verdict)),
          fmt::format("{}", r.n),
          csv_field(r.comparison),
          r.relation,
          optional_number(r.estimate, judged),
          optional_number(r.ci_low, judged),
          optional_number(r.ci_high, judged),
          optional_number(r.threshold, judged),
          judged ? number(r.level) : std::string(),
          judged ? fmt::format("{:.6g}", r.p_value) : std::string(),
          needed,
          csv_field(r.note),
          csv_field(file.claims[i].text)};
      out += fmt::format("{}\n", fmt::join(fields, ","));
    }
  }
  return out;
}

// The choices of a reading: one per varied key, except that a --zip group
// is one choice.
std::vector<std::vector<std::size_t>> choices(const std::vector<std::string>& keys,
                                              const std::vector<std::string>& zips) {
  std::vector<std::vector<std::size_t>> out;
  std::vector<bool> grouped(keys.size(), false);
  for (const std::string& zip : zips) {
    std::vector<std::size_t> group;
    std::string_view rest = zip;
    while (!rest.empty()) {
      const std::size_t comma = rest.find(',');
      std::string_view name = rest.substr(0, comma);
      while (!name.empty() && name.front() == ' ') {
        name.remove_prefix(1);
      }
      while (!name.empty() && name.back() == ' ') {
        name.remove_suffix(1);
      }
      for (std::size_t k = 0; k < keys.size(); ++k) {
        if (keys[k] == name && !grouped[k]) {
          grouped[k] = true;
          group.push_back(k);
        }
      }
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    if (!group.empty()) {
      out.push_back(group);
    }
  }
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (!grouped[k]) {
      out.push_back({k});
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string sensitivity_csv(const ClaimsFile& file, const ClaimsOutcome& outcome) {
  std::string out = "claim,reference,holds,fails,undecided,invalid,flipped_by,text\n";
  for (std::size_t i = 0; i < file.claims.size(); ++i) {
    const ClaimSensitivity& s = outcome.sensitivity[i];
    std::vector<std::string> flips;
    flips.reserve(s.flipped_by.size());
    for (const auto& [point, verdict] : s.flipped_by) {
      flips.push_back(
          fmt::format("{}: {}", outcome.readings[point].changed, verdict_name(verdict)));
    }
    out += fmt::format("{},{},{},{},{},{},{},{}\n", csv_field(file.claims[i].id),
                       verdict_name(outcome.readings.front().results[i].verdict), s.verdicts[0],
                       s.verdicts[1], s.verdicts[2], s.verdicts[3],
                       csv_field(fmt::format("{}", fmt::join(flips, "; "))),
                       csv_field(file.claims[i].text));
  }
  return out;
}

std::string readings_csv(const ClaimsOutcome& outcome) {
  std::string out = "point";
  for (const std::string& key : outcome.keys) {
    out += "," + csv_field(key);
  }
  out += ",changes,holds,fails,undecided,invalid\n";
  for (std::size_t p = 0; p < outcome.readings.size(); ++p) {
    const ClaimsReading& reading = outcome.readings[p];
    out += fmt::format("{}", p);
    for (const std::string& value : reading.values) {
      out += "," + csv_field(value);
    }
    const auto& v = reading.verdicts;
    out += fmt::format(",{},{},{},{},{}\n", reading.changes, v[0], v[1], v[2], v[3]);
  }
  return out;
}

struct Source {
  const ClaimsScenario* scenario = nullptr;
  std::optional<Campaign> campaign;
  std::optional<RunsTable> results;  // a results directory, read before anything runs
  std::vector<std::string> allocators;
};

}  // namespace

ClaimsOutcome run_claims(const ClaimsFile& file, const PluginRegistry& plugins,
                         const ClaimsSettings& settings, ClaimsListener* listener) {
  return guarded([&] {
    ClaimsOutcome outcome;
    outcome.out =
        settings.out.empty() ? fs::path("results") / (file.name + "-claims") : settings.out;
    const std::optional<std::int64_t> replications =
        settings.replications ? settings.replications : file.replications;

    // Everything the input can get wrong is refused here, before any run.
    std::vector<Source> sources;
    std::map<std::string, std::vector<std::string>, std::less<>> allocators;
    std::optional<std::size_t> points;
    for (const ClaimsScenario& scenario : file.scenarios) {
      Source source;
      source.scenario = &scenario;
      if (!scenario.file.empty()) {
        SweepDefinition definition;
        definition.scenario_file = scenario.file;
        definition.overrides = scenario.overrides;
        definition.vary = settings.vary;
        definition.zip = settings.zip;
        definition.where = settings.where;
        definition.replications = replications;
        definition.replications_source =
            settings.replications ? "--replications" : "[study] replications";
        definition.jobs = settings.jobs;
        definition.contain_failures = settings.contain_failures;
        definition.max_memory = settings.max_memory;
        try {
          source.campaign.emplace(definition, plugins);
        } catch (const Error& error) {
          throw Error(
              error.code(),
              fmt::format("{}: scenario {}: {}", file.path.string(), scenario.id, error.what()),
              error.location());
        }
        source.allocators = source.campaign->allocators();
        if (points && *points != source.campaign->points()) {
          throw ScenarioError("the scenarios give different numbers of points");
        }
        points = source.campaign->points();
        if (outcome.keys.empty()) {
          outcome.keys = source.campaign->keys();
        }
      } else {
        if (!settings.vary.empty()) {
          throw ScenarioError(fmt::format(
              "{}: scenario {} reads the results in {}: --vary needs scenarios that mrtasim "
              "claims runs (file = \"...\")",
              file.path.string(), scenario.id, scenario.results.string()));
        }
        if (replications && listener != nullptr) {
          // Not an error: the directory's runs are what they are.
          listener->warning(fmt::format(
              "scenario {} reads the results in {} as they are: {} replications do not apply "
              "to it",
              scenario.id, scenario.results.string(), *replications));
        }
        source.results = read_runs_csv(scenario.results / "runs.csv", {});
        if (source.results->points.size() != 1) {
          throw ScenarioError(fmt::format(
              "{}: scenario {}: {} holds {} points of a sweep; a claims scenario reads one",
              file.path.string(), scenario.id, (scenario.results / "runs.csv").string(),
              source.results->points.size()));
        }
        source.allocators = source.results->allocators;
      }
      allocators[scenario.id] = source.allocators;
      sources.push_back(std::move(source));
    }
    check_claims(file, allocators);
    const std::size_t n_points = points.value_or(1);

    // Run (or reuse) each scenario's campaign into DIR/<id>/. The verdicts
    // of an earlier study go first: an interrupted or failed one must not
    // leave them beside the new claims.toml, read as its own.
    std::error_code ec;
    fs::create_directories(outcome.out, ec);
    if (ec) {
      throw IoError(
          fmt::format("{}: cannot create the directory: {}", outcome.out.string(), ec.message()));
    }
    for (const char* stale : {"claims.csv", "sensitivity.csv", "readings.csv"}) {
      fs::remove(outcome.out / stale, ec);
      if (ec) {
        throw IoError(
            fmt::format("{}: cannot remove it: {}", (outcome.out / stale).string(), ec.message()));
      }
    }
    write_atomically(outcome.out / "claims.toml",
                     read_input_file(file.path, "claims", kMaxScenarioBytes));
    for (Source& source : sources) {
      if (!source.campaign) {
        continue;
      }
      const fs::path dir = outcome.out / source.scenario->id;
      ScenarioListener forward(listener, source.scenario->id);
      SweepSettings sweep;
      sweep.out = dir;
      sweep.force = settings.force;
      sweep.run = settings.run;
      sweep.listener = &forward;
      std::string copy = fmt::format("# copied by mrtasim claims from {}\n",
                                     source.scenario->file.filename().string());
      for (const std::string& assignment : source.scenario->overrides) {
        copy += fmt::format("# --set {}\n", assignment);
      }
      copy += read_input_file(source.scenario->file, "scenario", kMaxScenarioBytes);
      sweep.scenario_copy = copy;
      if (listener != nullptr) {
        const SweepStatus status = source.campaign->status(dir, std::nullopt, settings.force);
        listener->scenario(source.scenario->id, status.todo, status.done);
      }
      const SweepOutcome ran = source.campaign->run(sweep);
      for (const std::string& failure : ran.table_status.failures) {
        outcome.failures.push_back(fmt::format("scenario {}: {}", source.scenario->id, failure));
      }
      outcome.missing += ran.table_status.missing;
      if (!ran.stopped_by.empty() || !ran.completed) {
        outcome.stopped_by = ran.stopped_by;
        outcome.completed = false;
        return outcome;  // nothing judged from an incomplete set of runs
      }
      source.results = read_runs_csv(dir / "runs.csv", source.allocators);
    }

    // Judge every claim at every point.
    const std::vector<std::vector<std::size_t>> groups = choices(outcome.keys, settings.zip);
    for (std::size_t p = 0; p < n_points; ++p) {
      ClaimData data;
      ClaimsReading reading;
      for (const Source& source : sources) {
        const RunsTable& table = *source.results;
        ClaimRuns runs;
        const std::size_t point = source.campaign ? p : table.points.begin()->first;
        if (const auto found = table.points.find(point); found != table.points.end()) {
          runs = found->second;
        }
        runs.allocators = source.allocators;
        data[source.scenario->id] = std::move(runs);
        if (source.campaign && reading.values.empty()) {
          reading.values = source.campaign->point_values(p);
        }
      }
      if (p > 0) {
        const std::vector<std::string>& reference = outcome.readings.front().values;
        for (const std::vector<std::size_t>& group : groups) {
          std::vector<std::string> assignments;
          for (const std::size_t k : group) {
            assignments.push_back(fmt::format("{}={}", outcome.keys[k], reading.values[k]));
          }
          const bool differs = std::any_of(group.begin(), group.end(), [&](std::size_t k) {
            return reading.values[k] != reference[k];
          });
          if (differs) {
            ++reading.changes;
            reading.changed = fmt::format("{}", fmt::join(assignments, " & "));
          }
        }
        if (reading.changes != 1) {
          reading.changed.clear();
        }
      }
      reading.results = judge_claims(file, data);
      for (const ClaimResult& r : reading.results) {
        ++reading.verdicts[static_cast<std::size_t>(r.verdict)];
      }
      const bool all_hold = reading.verdicts[0] == reading.results.size();
      if (all_hold && (!outcome.nearest_reading ||
                       reading.changes < outcome.readings[*outcome.nearest_reading].changes)) {
        outcome.nearest_reading = p;
      }
      outcome.readings.push_back(std::move(reading));
    }
    // Per claim over the readings: the counts, and the single choices that
    // change its verdict (sensitivity.csv, the console, Python).
    outcome.sensitivity.resize(file.claims.size());
    for (std::size_t i = 0; i < file.claims.size(); ++i) {
      ClaimSensitivity& s = outcome.sensitivity[i];
      const Verdict at_reference = outcome.readings.front().results[i].verdict;
      for (std::size_t p = 0; p < outcome.readings.size(); ++p) {
        const ClaimsReading& reading = outcome.readings[p];
        const Verdict verdict = reading.results[i].verdict;
        ++s.verdicts[static_cast<std::size_t>(verdict)];
        if (reading.changes == 1 && verdict != at_reference) {
          s.flipped_by.emplace_back(p, verdict);
        }
      }
    }

    const std::string claims = claims_csv(file, outcome);
    std::vector<FileWrite> writes{{outcome.out / "claims.csv", claims}};
    std::string sensitivity;
    std::string readings;
    if (!settings.vary.empty()) {
      sensitivity = sensitivity_csv(file, outcome);
      readings = readings_csv(outcome);
      writes.push_back({outcome.out / "sensitivity.csv", sensitivity});
      writes.push_back({outcome.out / "readings.csv", readings});
    }
    write_all_atomically(writes);
    if (settings.vary.empty()) {
      // A reading of another --vary must not be read as this one's.
      fs::remove(outcome.out / "sensitivity.csv", ec);
      fs::remove(outcome.out / "readings.csv", ec);
    }
    return outcome;
  });
}

}  // namespace mrta
