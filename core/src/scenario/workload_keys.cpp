// `[workload]` (docs/scenarios.md, "Workload files"): the keys of a CSV of
// real tasks, read and checked before anything runs. The rows themselves
// are read by the kernel (core/src/kernel/workload.cpp), which the scenario
// layer may not call (docs/architecture.md, "Layers").
#include "workload_keys.hpp"

#include "toml_reader.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <utility>

#include "errors.hpp"

namespace mrta {
namespace {

constexpr std::array<std::string_view, 9> kKeys = {
    "file",         "columns",       "arrival_offset",
    "arrival_unit", "duration_unit", "duration_rounding",
    "cpu_scale",    "mem_scale",     "priorities"};
constexpr std::array<std::string_view, 7> kColumnKeys = {"arrival",  "cpu",   "mem", "duration",
                                                         "priority", "robot", "type"};

bool finite_positive(double value) {
  return std::isfinite(value) && value > 0;
}

// The loader's reader (toml_reader.hpp), with the section's key lists as
// arrays.
class Keys : public TomlReader {
 public:
  using TomlReader::TomlReader;
  double number(const toml::node& node, std::string_view key) const {
    return TomlReader::number(&node, key);
  }
  std::string string(const toml::node& node, std::string_view key) const {
    return TomlReader::string(&node, key);
  }
  template <std::size_t N>
  void only(const toml::table& table, std::string_view prefix,
            const std::array<std::string_view, N>& allowed) const {
    check_keys(table, prefix, std::set<std::string, std::less<>>(allowed.begin(), allowed.end()));
  }
};

}  // namespace

WorkloadProblem workload_problem(const Scenario& scenario) {
  const WorkloadSpec& w = scenario.workload;
  if (!w.file) {
    return {};
  }
  if (w.file->empty()) {
    return {"workload.file", "is empty"};
  }
  if (scenario.trace_file) {
    return {"workload.file",
            "cannot be used with `trace` (a trace file already holds the tasks and the moves)"};
  }
  const std::array<std::pair<std::string_view, const std::string*>, 7> columns = {{
      {"arrival", &w.arrival_column},
      {"cpu", &w.cpu_column},
      {"mem", &w.mem_column},
      {"duration", &w.duration_column},
      {"priority", &w.priority_column},
      {"robot", w.robot_column ? &*w.robot_column : nullptr},
      {"type", w.type_column ? &*w.type_column : nullptr},
  }};
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const auto& [key, name] = columns[i];
    if (name == nullptr) {
      continue;
    }
    if (name->empty()) {
      return {fmt::format("workload.columns.{}", key), "the column name is empty"};
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (columns[j].second != nullptr && *columns[j].second == *name) {
        return {fmt::format("workload.columns.{}", key),
                fmt::format("'{}' is already the {} column", *name, columns[j].first)};
      }
    }
  }
  if (!std::isfinite(w.arrival_offset)) {
    return {"workload.arrival_offset",
            fmt::format("{} is out of range (must be a finite number)", w.arrival_offset)};
  }
  const std::array<std::pair<std::string_view, double>, 4> positive = {{
      {"workload.arrival_unit", w.arrival_unit},
      {"workload.duration_unit", w.duration_unit},
      {"workload.cpu_scale", w.cpu_scale},
      {"workload.mem_scale", w.mem_scale},
  }};
  for (const auto& [key, value] : positive) {
    if (!finite_positive(value)) {
      return {std::string(key),
              fmt::format("{} is out of range (must be a finite number > 0)", value)};
    }
  }
  if (w.duration_rounding != "ceil" && w.duration_rounding != "round" &&
      w.duration_rounding != "floor") {
    return {"workload.duration_rounding",
            fmt::format("'{}' is not \"ceil\", \"round\" or \"floor\"", w.duration_rounding)};
  }
  for (std::size_t i = 0; i < w.priorities.size(); ++i) {
    const WorkloadSpec::PriorityRange& range = w.priorities[i];
    const std::string key = fmt::format("workload.priorities.{}", range.priority);
    if (range.priority < 1 || range.priority > 3) {
      return {fmt::format("workload.priorities[{}]", i),
              fmt::format("priority {} is out of range (must be 1..3)", range.priority)};
    }
    if (!std::isfinite(range.low) || !std::isfinite(range.high) || range.low > range.high) {
      return {key, fmt::format("[{}, {}] is not a range of finite numbers, low <= high", range.low,
                               range.high)};
    }
    for (std::size_t j = 0; j < i; ++j) {
      const WorkloadSpec::PriorityRange& other = w.priorities[j];
      if (range.low <= other.high && other.low <= range.high) {
        return {key, fmt::format("[{}, {}] overlaps [{}, {}] of priority {}", range.low, range.high,
                                 other.low, other.high, other.priority)};
      }
    }
  }
  return {};
}

void read_workload_keys(const toml::table& root, const std::string& source,
                        const std::filesystem::path& base, Scenario& scenario) {
  const Keys keys(source);
  const toml::node* section = root.get("workload");
  if (section == nullptr) {
    return;
  }
  if (!section->is_table()) {
    keys.fail(section, "workload", "expected a table");
  }
  const toml::table& table = *section->as_table();
  keys.only(table, "workload", kKeys);
  WorkloadSpec& w = scenario.workload;
  const toml::node* file = table.get("file");
  if (file == nullptr) {
    keys.fail(section, "workload.file", "missing (the workload's CSV file)");
  }
  const std::string name = keys.string(*file, "workload.file");
  w.file = name.empty() ? std::filesystem::path{} : base / name;
  w.where = keys.where(file);
  if (const toml::node* node = table.get("columns")) {
    if (!node->is_table()) {
      keys.fail(node, "workload.columns", "expected a table");
    }
    keys.only(*node->as_table(), "workload.columns", kColumnKeys);
    const std::array<std::pair<std::string_view, std::string*>, 5> required = {{
        {"arrival", &w.arrival_column},
        {"cpu", &w.cpu_column},
        {"mem", &w.mem_column},
        {"duration", &w.duration_column},
        {"priority", &w.priority_column},
    }};
    for (const auto& [key, column] : required) {
      if (const toml::node* value = node->as_table()->get(key)) {
        *column = keys.string(*value, fmt::format("workload.columns.{}", key));
      }
    }
    if (const toml::node* value = node->as_table()->get("robot")) {
      w.robot_column = keys.string(*value, "workload.columns.robot");
    }
    if (const toml::node* value = node->as_table()->get("type")) {
      w.type_column = keys.string(*value, "workload.columns.type");
    }
  }
  const std::array<std::pair<std::string_view, double*>, 5> numbers = {{
      {"arrival_offset", &w.arrival_offset},
      {"arrival_unit", &w.arrival_unit},
      {"duration_unit", &w.duration_unit},
      {"cpu_scale", &w.cpu_scale},
      {"mem_scale", &w.mem_scale},
  }};
  for (const auto& [key, value] : numbers) {
    if (const toml::node* node = table.get(key)) {
      *value = keys.number(*node, fmt::format("workload.{}", key));
    }
  }
  if (const toml::node* node = table.get("duration_rounding")) {
    w.duration_rounding = keys.string(*node, "workload.duration_rounding");
  }
  if (const toml::node* node = table.get("priorities")) {
    if (!node->is_table()) {
      keys.fail(node, "workload.priorities", "expected a table");
    }
    for (const auto& [key, value] : *node->as_table()) {
      const std::string full = fmt::format("workload.priorities.{}", key.str());
      if (key.str() != "1" && key.str() != "2" && key.str() != "3") {
        keys.fail(&value, full, "unknown key (the priorities are 1, 2 and 3)");
      }
      WorkloadSpec::PriorityRange range;
      range.priority = key.str()[0] - '0';
      if (const toml::array* array = value.as_array()) {
        if (array->size() != 2) {
          keys.fail(&value, full,
                    fmt::format("expected [low, high], got {} numbers", array->size()));
        }
        range.low = keys.number(*array->get(0), full);
        range.high = keys.number(*array->get(1), full);
      } else {
        range.low = range.high = keys.number(value, full);
      }
      w.priorities.push_back(range);
    }
  }
  if (const WorkloadProblem problem = workload_problem(scenario); !problem.key.empty()) {
    // Point at the key the rule names, or at the section.
    const toml::node* at = section;
    const std::string_view rest =
        std::string_view(problem.key).substr(std::string("workload.").size());
    if (const auto dot = rest.find('.'); dot != std::string_view::npos) {
      const toml::node* inner = table.get(rest.substr(0, dot));
      if (inner != nullptr && inner->is_table()) {
        const toml::node* leaf = inner->as_table()->get(rest.substr(dot + 1));
        at = leaf != nullptr ? leaf : inner;
      }
    } else if (const toml::node* leaf = table.get(rest)) {
      at = leaf;
    }
    keys.fail(at, problem.key, problem.what);
  }
}

}  // namespace mrta
