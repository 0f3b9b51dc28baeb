#include "sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <deque>
#include <fstream>
#include <sstream>
#include <system_error>

#include "output.hpp"
#include "random.hpp"
#include "toml.hpp"
#include "version.hpp"

namespace mrta::sweep {
namespace {

constexpr std::string_view kRunMagic = "mrtasim-sweep-run 1";

std::string hex(std::uint64_t value) {
  return fmt::format("{:016x}", value);
}

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return {};
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Messages stay on one line of the run file.
std::string escape_line(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      default: out += c;
    }
  }
  return out;
}

std::string unescape_line(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\\' && i + 1 < text.size()) {
      ++i;
      out += text[i] == 'n' ? '\n' : text[i] == 'r' ? '\r' : text[i];
    } else {
      out += text[i];
    }
  }
  return out;
}

template <typename Number>
bool parse_number(std::string_view text, Number& value) {
  const auto* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  return error == std::errc() && ptr == end;
}

// "word rest": the first word and what follows the space.
std::pair<std::string_view, std::string_view> split_word(std::string_view line) {
  const std::size_t space = line.find(' ');
  if (space == std::string_view::npos) {
    return {line, {}};
  }
  return {line.substr(0, space), line.substr(space + 1)};
}

[[noreturn]] void bad_manifest(const std::filesystem::path& file, const toml::node* node,
                               std::string_view key, std::string_view what) {
  if (node != nullptr && node->source().begin.line > 0) {
    throw ScenarioError(fmt::format("{}:{}:{}: {}: {}", file.string(), node->source().begin.line,
                                    node->source().begin.column, key, what));
  }
  throw ScenarioError(fmt::format("{}: {}: {}", file.string(), key, what));
}

std::string manifest_string(const std::filesystem::path& file, const toml::table& table,
                            std::string_view key) {
  const toml::node* node = table.get(key);
  if (node == nullptr || !node->is_string()) {
    bad_manifest(file, node, key, node == nullptr ? "missing" : "expected a string");
  }
  return std::string(node->as_string()->get());
}

std::vector<std::string> manifest_strings(const std::filesystem::path& file,
                                          const toml::table& table, std::string_view key) {
  const toml::node* node = table.get(key);
  if (node == nullptr || !node->is_array()) {
    bad_manifest(file, node, key, node == nullptr ? "missing" : "expected an array of strings");
  }
  std::vector<std::string> out;
  for (const toml::node& element : *node->as_array()) {
    if (!element.is_string()) {
      bad_manifest(file, &element, key, "expected an array of strings");
    }
    out.emplace_back(element.as_string()->get());
  }
  return out;
}

std::int64_t manifest_integer(const std::filesystem::path& file, const toml::table& table,
                              std::string_view key, std::int64_t min) {
  const toml::node* node = table.get(key);
  if (node == nullptr || !node->is_integer() || node->as_integer()->get() < min) {
    bad_manifest(
        file, node, key,
        node == nullptr ? std::string("missing") : fmt::format("expected an integer >= {}", min));
  }
  return node->as_integer()->get();
}

}  // namespace

std::string manifest_toml(const Manifest& m) {
  toml::table root;
  root.insert("mrtasim_version", m.version);
  root.insert("fingerprint", m.fingerprint);
  root.insert("scenario", m.scenario);
  root.insert("scenario_file", m.scenario_file);
  toml::array allocators;
  for (const std::string& name : m.allocators) {
    allocators.push_back(name);
  }
  root.insert("allocators", std::move(allocators));
  root.insert("replications", static_cast<std::int64_t>(m.replications));
  toml::array keys;
  for (const std::string& key : m.keys) {
    keys.push_back(key);
  }
  root.insert("keys", std::move(keys));
  root.insert("where", m.where);
  if (m.extensions != 0) {
    toml::array extensions;
    for (const auto& [bit, name] : kExtensionNames) {
      if ((m.extensions & bit) != 0) {
        extensions.push_back(std::string(name));
      }
    }
    root.insert("extensions", std::move(extensions));
  }
  toml::array points;
  for (const Manifest::PointEntry& p : m.points) {
    toml::table entry;
    entry.insert("id", p.id);
    entry.insert("fingerprint", p.fingerprint);
    // TOML integers are signed 64-bit: the seed is kept as text.
    entry.insert("seed", fmt::format("{}", p.seed));
    toml::array display;
    toml::array values;
    for (std::size_t k = 0; k < p.display.size(); ++k) {
      display.push_back(p.display[k]);
      values.push_back(p.toml[k]);
    }
    entry.insert("values", std::move(display));
    entry.insert("toml", std::move(values));
    points.push_back(std::move(entry));
  }
  root.insert("points", std::move(points));
  std::ostringstream out;
  out << "# The campaign of `mrtasim sweep` (docs/sweeps.md); written by mrtasim, read by\n"
         "# `mrtasim sweep --collect` and `mrtasim report`.\n";
  out << root << "\n";
  return out.str();
}

Manifest read_manifest(const std::filesystem::path& file) {
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& error) {
    if (!std::filesystem::exists(file)) {
      throw ScenarioError(fmt::format(
          "{}: no such file (not a sweep directory, or the sweep never started)", file.string()));
    }
    throw ScenarioError(fmt::format("{}:{}:{}: {}", file.string(), error.source().begin.line,
                                    error.source().begin.column, error.description()));
  }
  Manifest m;
  m.version = manifest_string(file, root, "mrtasim_version");
  m.fingerprint = manifest_string(file, root, "fingerprint");
  m.scenario = manifest_string(file, root, "scenario");
  m.scenario_file = manifest_string(file, root, "scenario_file");
  m.allocators = manifest_strings(file, root, "allocators");
  m.replications = static_cast<std::size_t>(manifest_integer(file, root, "replications", 1));
  m.keys = manifest_strings(file, root, "keys");
  m.where = manifest_string(file, root, "where");
  if (root.get("extensions") != nullptr) {
    for (const std::string& name : manifest_strings(file, root, "extensions")) {
      const auto* known = std::find_if(std::begin(kExtensionNames), std::end(kExtensionNames),
                                       [&](const auto& entry) { return entry.second == name; });
      if (known == std::end(kExtensionNames)) {
        bad_manifest(file, root.get("extensions"), "extensions",
                     fmt::format("unknown extension '{}'", name));
      }
      m.extensions |= known->first;
    }
  }
  const toml::node* points = root.get("points");
  if (points == nullptr || !points->is_array_of_tables()) {
    bad_manifest(file, points, "points", "expected an array of tables");
  }
  for (const toml::node& node : *points->as_array()) {
    const toml::table& table = *node.as_table();
    Manifest::PointEntry entry;
    entry.id = manifest_string(file, table, "id");
    entry.fingerprint = manifest_string(file, table, "fingerprint");
    const std::string seed = manifest_string(file, table, "seed");
    if (!parse_number(seed, entry.seed)) {
      bad_manifest(file, table.get("seed"), "points.seed", "expected an unsigned integer");
    }
    entry.display = manifest_strings(file, table, "values");
    entry.toml = manifest_strings(file, table, "toml");
    if (entry.display.size() != m.keys.size() || entry.toml.size() != m.keys.size()) {
      bad_manifest(file, &node, "points",
                   fmt::format("a point needs one value per key ({})", m.keys.size()));
    }
    m.points.push_back(std::move(entry));
  }
  return m;
}

std::string point_id(const Point& point) {
  std::vector<std::string> lines;
  lines.reserve(point.assignments.size());
  for (const auto& [key, value] : point.assignments) {
    lines.push_back(fmt::format("{}={}\n", key, value.toml));
  }
  std::sort(lines.begin(), lines.end());
  std::string text;
  for (const std::string& line : lines) {
    text += line;
  }
  return hex(fnv1a(text));
}

std::string point_fingerprint(const std::string& campaign, const PointSetup& setup,
                              FileDigests& digests) {
  const auto digest = [&](const std::filesystem::path& file) -> const std::string& {
    auto found = digests.find(file);
    if (found == digests.end()) {
      std::error_code error;
      const std::string bytes = read_file(file);
      found = digests
                  .emplace(file, std::filesystem::exists(file, error)
                                     ? fmt::format("{} {}", bytes.size(), hex(fnv1a(bytes)))
                                     : std::string("missing"))
                  .first;
    }
    return found->second;
  };
  std::string inputs = fmt::format("campaign {}\n", campaign);
  if (setup.scenario.trace_file) {
    inputs += fmt::format("trace {}\n", digest(*setup.scenario.trace_file));
  }
  if (setup.scenario.workload.file) {
    inputs += fmt::format("workload {}\n", digest(*setup.scenario.workload.file));
  }
  for (const PreparedAllocator& allocator : setup.allocators) {
    inputs += fmt::format("plugin {} {}\n", allocator.spec.name, digest(allocator.library->path()));
    if (allocator.spec.load_state) {
      inputs +=
          fmt::format("load {} {}\n", allocator.spec.name, digest(*allocator.spec.load_state));
    }
  }
  return hex(fnv1a(inputs));
}

std::string campaign_fingerprint(const std::filesystem::path& scenario_file,
                                 const std::vector<std::string>& overrides) {
  std::string inputs = fmt::format("version {}\n", kVersion);
  const std::string scenario_text = read_file(scenario_file);
  inputs += fmt::format("scenario {}\n{}\n", scenario_text.size(), scenario_text);
  for (const std::string& assignment : overrides) {
    inputs += fmt::format("set {}\n", assignment);
  }
  return hex(fnv1a(inputs));
}

std::string serialize(const RunRecord& r) {
  std::string out = std::string(kRunMagic) + "\n";
  out += fmt::format("version {}\nfingerprint {}\npoint {}\nreplication {}\nseed {}\n", r.version,
                     r.fingerprint, r.point, r.replication, r.seed);
  for (const Outcome& o : r.outcomes) {
    if (o.ok) {
      out += fmt::format("ok {} {} {}", o.values.size(), o.timed ? "timed" : "untimed",
                         escape_line(o.allocator));
      out += "\n";
      for (std::size_t k = 0; k < o.values.size(); ++k) {
        // fmt's shortest round-trip form: parsing gives the same double.
        out += fmt::format("{}{}", k == 0 ? "" : " ", o.values[k]);
      }
      out += "\n";
    } else {
      out += fmt::format("failed {}\n{}\n", escape_line(o.allocator), escape_line(o.error));
    }
  }
  out += fmt::format("end {}\n", hex(fnv1a(out)));
  return out;
}

std::optional<RunRecord> parse_run(std::string_view text, std::string* why) {
  const auto broken = [&](std::string reason) -> std::optional<RunRecord> {
    if (why != nullptr) {
      *why = std::move(reason);
    }
    return std::nullopt;
  };
  // The checksum line first: anything truncated or altered stops here.
  if (text.empty() || text.back() != '\n') {
    return broken("truncated (no final line)");
  }
  const std::size_t last = text.rfind('\n', text.size() - 2);
  const std::size_t body_end = last == std::string_view::npos ? 0 : last + 1;
  const auto [end_word, checksum] = split_word(text.substr(body_end, text.size() - body_end - 1));
  if (end_word != "end") {
    return broken("truncated (no checksum line)");
  }
  if (checksum != hex(fnv1a(text.substr(0, body_end)))) {
    return broken("checksum mismatch");
  }
  std::vector<std::string_view> lines;
  for (std::size_t at = 0; at < body_end;) {
    const std::size_t nl = text.find('\n', at);
    lines.push_back(text.substr(at, nl - at));
    at = nl + 1;
  }
  if (lines.size() < 6 || lines[0] != kRunMagic) {
    return broken("not a run file");
  }
  RunRecord r;
  const auto field = [&](std::size_t i, std::string_view name) -> std::optional<std::string_view> {
    const auto [word, rest] = split_word(lines[i]);
    return word == name ? std::optional(rest) : std::nullopt;
  };
  const auto version = field(1, "version");
  const auto fingerprint = field(2, "fingerprint");
  const auto point = field(3, "point");
  const auto replication = field(4, "replication");
  const auto seed = field(5, "seed");
  if (!version || !fingerprint || !point || !replication || !seed ||
      !parse_number(*replication, r.replication) || !parse_number(*seed, r.seed)) {
    return broken("bad header");
  }
  r.version = *version;
  r.fingerprint = *fingerprint;
  r.point = *point;
  for (std::size_t i = 6; i < lines.size(); i += 2) {
    if (i + 1 >= lines.size()) {
      return broken(fmt::format("line {}: an outcome without its second line", i + 1));
    }
    Outcome o;
    const auto [kind, rest] = split_word(lines[i]);
    if (kind == "ok") {
      const auto [count_text, rest2] = split_word(rest);
      const auto [timing, name] = split_word(rest2);
      std::size_t count = 0;
      if (!parse_number(count_text, count) || (timing != "timed" && timing != "untimed")) {
        return broken(fmt::format("line {}: bad outcome", i + 1));
      }
      o.ok = true;
      o.timed = timing == "timed";
      o.allocator = unescape_line(name);
      std::string_view values = lines[i + 1];
      while (!values.empty()) {
        const auto [word, tail] = split_word(values);
        double value = 0;
        if (!parse_number(word, value)) {
          return broken(fmt::format("line {}: bad value '{}'", i + 2, word));
        }
        o.values.push_back(value);
        values = tail;
      }
      if (o.values.size() != count) {
        return broken(
            fmt::format("line {}: {} values, expected {}", i + 2, o.values.size(), count));
      }
    } else if (kind == "failed") {
      o.allocator = unescape_line(rest);
      o.error = unescape_line(lines[i + 1]);
    } else {
      return broken(fmt::format("line {}: bad outcome", i + 1));
    }
    r.outcomes.push_back(std::move(o));
  }
  return r;
}

std::filesystem::path run_file(const std::filesystem::path& dir, const std::string& point,
                               std::size_t replication) {
  return dir / "runs" / fmt::format("{}-r{}.run", point, replication);
}

RunRecord execute(const PointSetup& setup, const Manifest& manifest, std::size_t point,
                  std::size_t replication, const RunOptions& run_options, ContainedRunner* runner) {
  // A run file holds each allocator's summary only: no per-cycle records.
  RunOptions options = run_options;
  options.keep_cycles = false;
  RunRecord record;
  record.version = kVersion;
  record.fingerprint = manifest.points.at(point).fingerprint;
  record.point = manifest.points.at(point).id;
  record.replication = replication;
  record.seed = replication_seed(setup.scenario.seed, replication);
  std::optional<Trace> generated;
  const bool drawn_as_it_runs = !setup.file_trace && draw_as_it_runs(setup.scenario);
  if (!setup.file_trace && runner == nullptr && !drawn_as_it_runs) {
    generated = generate_trace(setup.scenario, record.seed);
  }
  const Trace* trace = setup.file_trace ? &*setup.file_trace : generated ? &*generated : nullptr;
  for (const PreparedAllocator& allocator : setup.allocators) {
    Outcome outcome;
    outcome.allocator = allocator.spec.name;
    try {
      const AllocatorResult result =
          runner != nullptr ? runner->simulate(setup.scenario, trace, record.seed, allocator,
                                               record.seed, options)
          : drawn_as_it_runs
              ? simulate_generated(setup.scenario, record.seed, allocator, record.seed, options)
              : simulate(setup.scenario, *trace, allocator, record.seed, options);
      outcome.ok = true;
      outcome.timed = result.summary.timed;
      outcome.values = metric_values(result.summary);
    } catch (const RunKilled&) {
      throw;
    } catch (const SimulationError& error) {
      outcome.error = error.what();
    }
    record.outcomes.push_back(std::move(outcome));
  }
  return record;
}

namespace {

// The state of a run's file and, when it is Done, its record.
std::pair<RunStatus, std::optional<RunRecord>> inspect_run(const std::filesystem::path& dir,
                                                           const Manifest& manifest,
                                                           std::size_t point,
                                                           std::size_t replication) {
  const std::filesystem::path file = run_file(dir, manifest.points.at(point).id, replication);
  std::error_code error;
  if (!std::filesystem::exists(file, error)) {
    return {};
  }
  std::string why;
  auto record = parse_run(read_file(file), &why);
  if (!record) {
    return {{RunState::Broken, why}, {}};
  }
  if (record->point != manifest.points[point].id || record->replication != replication) {
    return {{RunState::Broken, "its header names another run"}, {}};
  }
  if (record->version != manifest.version) {
    return {{RunState::Stale, fmt::format("made by mrtasim {}", record->version)}, {}};
  }
  if (record->fingerprint != manifest.points[point].fingerprint) {
    return {{RunState::Stale,
             "made from other inputs (scenario, --set values, or a trace, state or plugin file)"},
            {}};
  }
  if (record->outcomes.size() != manifest.allocators.size()) {
    return {{RunState::Stale, "made with other allocators"}, {}};
  }
  for (std::size_t a = 0; a < record->outcomes.size(); ++a) {
    const Outcome& o = record->outcomes[a];
    if (o.allocator != manifest.allocators[a] ||
        (o.ok && o.values.size() != summary_metrics().size())) {
      return {{RunState::Stale, "made with other allocators or metrics"}, {}};
    }
  }
  return {RunStatus{RunState::Done, {}}, std::move(record)};
}

}  // namespace

RunStatus run_status(const std::filesystem::path& dir, const Manifest& manifest, std::size_t point,
                     std::size_t replication) {
  return inspect_run(dir, manifest, point, replication).first;
}

std::string describe_point(const Manifest& manifest, std::size_t point) {
  std::string out;
  for (std::size_t k = 0; k < manifest.keys.size(); ++k) {
    out += fmt::format("{}{}={}", k == 0 ? "" : ", ", manifest.keys[k],
                       manifest.points.at(point).display[k]);
  }
  return out;
}

Tables build_tables(const std::filesystem::path& dir, const Manifest& manifest) {
  const auto& metrics = summary_metrics();
  const std::vector<std::size_t>& shown = shown_metrics(manifest.extensions);
  const std::string scenario = csv_field(manifest.scenario);
  const std::string version = csv_field(manifest.version);
  std::string key_header;
  for (const std::string& key : manifest.keys) {
    key_header += "," + csv_field(key);
  }
  Tables tables;
  tables.runs_csv = "scenario,point" + key_header + ",replication,seed,mrtasim_version,allocator";
  tables.runs_csv += metric_header(shown);
  tables.runs_csv += "\n";
  tables.aggregate_csv =
      "scenario,point" + key_header + ",allocator,metric,n,mean,sd,ci95_low,ci95_high\n";
  tables.paired_csv = "scenario,point" + key_header +
                      ",allocator_a,allocator_b,metric,n,mean_diff,sd_diff,ci95_low,ci95_high,"
                      "welch_ci95_low,welch_ci95_high\n";

  const std::size_t n_allocators = manifest.allocators.size();
  for (std::size_t p = 0; p < manifest.points.size(); ++p) {
    const Manifest::PointEntry& entry = manifest.points[p];
    std::string point_fields = fmt::format("{}", p);
    for (const std::string& value : entry.display) {
      point_fields += "," + csv_field(value);
    }
    // runs[r][a]: allocator a's values in replication r, null when it
    // failed; replications whose file is not Done are left out.
    std::deque<RunValues> values;  // stable addresses for `runs`
    std::vector<std::vector<const RunValues*>> runs;
    for (std::size_t r = 0; r < manifest.replications; ++r) {
      auto [status, loaded] = inspect_run(dir, manifest, p, r);
      if (status.state != RunState::Done) {
        ++tables.missing;
        continue;
      }
      ++tables.done;
      const RunRecord& record = *loaded;
      auto& row = runs.emplace_back(n_allocators, nullptr);
      for (std::size_t a = 0; a < n_allocators; ++a) {
        const Outcome& o = record.outcomes[a];
        if (!o.ok) {
          tables.failures.push_back(fmt::format("point {} ({}) replication {}: {}: {}", p,
                                                describe_point(manifest, p), r, o.allocator,
                                                o.error));
          continue;
        }
        tables.runs_csv += fmt::format("{},{},{},{},{},{}", scenario, point_fields, r, record.seed,
                                       version, csv_field(o.allocator));
        tables.runs_csv += metric_fields(o.values, o.timed, shown);
        tables.runs_csv += "\n";
        row[a] = &values.emplace_back(RunValues{o.timed, o.values});
      }
    }
    const Aggregates aggregates = aggregate(manifest.allocators, runs);
    for (const Aggregates::Pair& pair : aggregates.pairs) {
      for (const std::size_t k : shown) {
        tables.paired_csv += fmt::format("{},{},{},{},{},{}\n", scenario, point_fields,
                                         csv_field(manifest.allocators[pair.a]),
                                         csv_field(manifest.allocators[pair.b]), metrics[k].name,
                                         paired_fields(pair.differences[k]));
      }
    }
    for (std::size_t a = 0; a < n_allocators; ++a) {
      for (const std::size_t k : shown) {
        tables.aggregate_csv += fmt::format("{},{},{},{},{}\n", scenario, point_fields,
                                            csv_field(manifest.allocators[a]), metrics[k].name,
                                            estimate_fields(aggregates.estimates[a][k]));
      }
    }
  }
  return tables;
}

}  // namespace mrta::sweep
