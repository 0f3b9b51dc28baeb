#include "scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <set>

#include "toml.hpp"

#include "gpu_keys.hpp"
#include "input_file.hpp"
#include "mobility_keys.hpp"
#include "scenario_rules.hpp"
#include "toml_reader.hpp"
#include "workload_keys.hpp"

namespace mrta {
namespace {

using Reader = TomlReader;

// The reader as the GPU keys see it (gpu_keys.hpp).
class GpuReader final : public GpuKeyReader {
 public:
  explicit GpuReader(const Reader& reader) : reader_(reader) {}
  [[noreturn]] void fail(const toml::node* node, std::string_view key,
                         std::string_view what) const override {
    reader_.fail(node, key, what);
  }
  [[nodiscard]] double number(const toml::node* node, std::string_view key) const override {
    return reader_.number(node, key);
  }
  [[nodiscard]] bool boolean(const toml::node* node, std::string_view key) const override {
    const auto value = node->value_exact<bool>();
    if (!value) {
      reader_.fail(node, key,
                   fmt::format("expected true or false, got {}", Reader::type_name(*node)));
    }
    return *value;
  }

 private:
  const Reader& reader_;
};

// Parses the value of `--set key=value`: TOML if it parses as a TOML value,
// else the bare text as a string (so `--set transfer.range=all` works).
toml::table parse_override_value(std::string_view text) {
  try {
    const std::string document = fmt::format("v = {}", text);
    return toml::parse(std::string_view(document), std::string_view("--set"));
  } catch (const toml::parse_error&) {
    toml::table table;
    table.insert("v", std::string(text));
    return table;
  }
}

void apply_override(toml::table& root, const std::string& assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw ScenarioError(fmt::format("--set {}: expected KEY=VALUE", assignment));
  }
  const std::string path = assignment.substr(0, equals);
  toml::table value = parse_override_value(assignment.substr(equals + 1));
  toml::table* table = &root;
  std::size_t start = 0;
  for (;;) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) {
      throw ScenarioError(fmt::format("--set {}: empty key in '{}'", assignment, path));
    }
    if (dot == std::string::npos) {
      table->insert_or_assign(part, std::move(*value.get("v")));
      return;
    }
    toml::node* next = table->get(part);
    if (next == nullptr) {
      table->insert(part, toml::table{});
      next = table->get(part);
    }
    if (!next->is_table()) {
      throw ScenarioError(
          fmt::format("--set {}: '{}' is not a table", assignment, path.substr(0, dot)));
    }
    table = next->as_table();
    start = dot + 1;
  }
}

std::vector<double> numbers(const Reader& reader, const toml::node* node, std::string_view key) {
  const toml::array* array = node->as_array();
  if (array == nullptr) {
    reader.fail(node, key,
                fmt::format("expected an array of numbers, got {}", Reader::type_name(*node)));
  }
  std::vector<double> out;
  for (const toml::node& item : *array) {
    out.push_back(reader.number(&item, key));
  }
  return out;
}

void read_robots(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::node* node = root.get("robots");
  std::int64_t count = 7;
  std::vector<double> cpu;
  std::vector<double> mem;
  if (node == nullptr) {
    // defaults below
  } else if (node->is_integer()) {
    count = reader.integer(root, "", "robots", 7, kRobotsRange);
  } else if (const toml::table* table = node->as_table()) {
    reader.check_keys(*table, "robots", {"count", "cpu", "mem", "start_area", "gpu", "gpu_mem"});
    count = reader.integer(*table, "robots", "count", 7, kRobotsRange);
    scenario.start_area =
        static_cast<int>(reader.integer(*table, "robots", "start_area", 0, kStartAreaRange));
    for (const auto& [key, out] : {std::pair{"cpu", &cpu}, std::pair{"mem", &mem}}) {
      const toml::node* capacity = table->get(key);
      const std::string name = Reader::join("robots", key);
      if (capacity == nullptr) {
        continue;
      }
      if (capacity->is_array()) {
        *out = numbers(reader, capacity, name);
        if (static_cast<std::int64_t>(out->size()) != count) {
          reader.fail(capacity, name,
                      fmt::format("has {} entries but robots.count is {}", out->size(), count));
        }
      } else {
        out->assign(static_cast<std::size_t>(count), reader.number(capacity, name));
      }
      for (const double value : *out) {
        if (value <= 0) {
          reader.fail(capacity, name, "capacities must be > 0");
        }
      }
    }
  } else {
    reader.fail(node, "robots",
                fmt::format("expected a count or a table, got {}", Reader::type_name(*node)));
  }
  scenario.robots.assign(static_cast<std::size_t>(count), RobotSpec{});
  for (std::size_t i = 0; i < scenario.robots.size(); ++i) {
    if (!cpu.empty()) {
      scenario.robots[i].cpu_capacity = cpu[i];
    }
    if (!mem.empty()) {
      scenario.robots[i].mem_capacity = mem[i];
    }
  }
  if (node != nullptr && node->is_table()) {
    read_robot_gpu(GpuReader(reader), *node->as_table(), scenario.robots);
  }
}

void read_areas(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::table empty;
  const toml::table* table = reader.table_or_null(root, "areas");
  const toml::table& areas = table != nullptr ? *table : empty;
  reader.check_keys(areas, "areas", {"count", "probabilities", "move_period", "edges"});
  scenario.n_areas = static_cast<int>(reader.integer(areas, "areas", "count", 3, kAreasRange));
  scenario.move_period =
      static_cast<int>(reader.integer(areas, "areas", "move_period", 10, kMovePeriodRange));
  if (const toml::node* node = areas.get("probabilities")) {
    scenario.area_probabilities = numbers(reader, node, "areas.probabilities");
    if (const std::string problem =
            probabilities_problem(scenario.area_probabilities, scenario.n_areas);
        !problem.empty()) {
      reader.fail(node, "areas.probabilities", problem);
    }
  } else if (scenario.n_areas == 3) {
    // The published, deliberately imbalanced mobility (model section 3).
    scenario.area_probabilities = {1.0 / 2.0, 1.0 / 3.0, 1.0 / 6.0};
  } else {
    scenario.area_probabilities.assign(static_cast<std::size_t>(scenario.n_areas),
                                       1.0 / scenario.n_areas);
  }
  if (const toml::node* node = areas.get("edges")) {
    const toml::array* edges = node->as_array();
    if (edges == nullptr) {
      reader.fail(node, "areas.edges", "expected an array of [a, b] pairs");
    }
    for (const toml::node& edge : *edges) {
      const toml::array* pair = edge.as_array();
      if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_integer() ||
          !(*pair)[1].is_integer()) {
        reader.fail(&edge, "areas.edges", "each edge is a pair of area indices [a, b]");
      }
      const auto a = *(*pair)[0].value<std::int64_t>();
      const auto b = *(*pair)[1].value<std::int64_t>();
      if (a < 0 || b < 0 || a >= scenario.n_areas || b >= scenario.n_areas) {
        reader.fail(&edge, "areas.edges",
                    fmt::format("area index out of range (0..{})", scenario.n_areas - 1));
      }
      scenario.area_edges.emplace_back(static_cast<int>(a), static_cast<int>(b));
    }
  }
  if (scenario.start_area >= scenario.n_areas) {
    const toml::node* robots = root.get("robots");
    const toml::node* node =
        robots != nullptr && robots->is_table() ? robots->as_table()->get("start_area") : nullptr;
    reader.fail(
        node, "robots.start_area",
        fmt::format("{} is out of range (0..{})", scenario.start_area, scenario.n_areas - 1));
  }
}

void read_transfer(const Reader& reader, const toml::table& root, Scenario& scenario,
                   const ErrorAt& error) {
  const toml::table empty;
  const toml::table* table = reader.table_or_null(root, "transfer");
  const toml::table& transfer = table != nullptr ? *table : empty;
  reader.check_keys(transfer, "transfer", {"range", "at_deadline"});
  if (scenario.mobility.enabled) {
    // A distance in metres (mobility_keys.cpp).
    read_mobility_range(transfer.get("range"), scenario, error);
  } else if (const toml::node* node = transfer.get("range")) {
    if (const auto text = node->value_exact<std::string>()) {
      if (*text == "area") {
        scenario.range_hops = 0;
      } else if (*text == "all") {
        scenario.range_hops = kUnboundedRange;
      } else {
        reader.fail(node, "transfer.range",
                    fmt::format("'{}' is not \"area\", \"all\" or a hop count", *text));
      }
    } else {
      scenario.range_hops =
          static_cast<int>(reader.integer(transfer, "transfer", "range", 0, kRangeHopsRange));
    }
  }
  scenario.transfer_at_deadline = reader.boolean(transfer, "transfer", "at_deadline", true);
}

// One value for every robot, or an array of robots.count values; each at
// least `min` (above it when `exclusive`).
std::vector<double> per_robot(const Reader& reader, const toml::table& table,
                              std::string_view prefix, std::string_view key, std::size_t robots,
                              double fallback, double min, bool exclusive) {
  const toml::node* node = table.get(key);
  const std::string name = Reader::join(prefix, key);
  std::vector<double> out;
  if (node == nullptr) {
    out.assign(robots, fallback);
    return out;
  }
  if (node->is_array()) {
    out = numbers(reader, node, name);
    if (out.size() != robots) {
      reader.fail(node, name,
                  fmt::format("has {} entries but robots.count is {}", out.size(), robots));
    }
  } else {
    out.assign(robots, reader.number(node, name));
  }
  for (const double value : out) {
    if (exclusive ? !(value > min) : !(value >= min)) {
      reader.fail(node, name, fmt::format("{} must be {} {}", value, exclusive ? ">" : ">=", min));
    }
  }
  return out;
}

// A string key that takes one of `choices`; the index of the one given.
std::size_t choice(const Reader& reader, const toml::table& table, std::string_view prefix,
                   std::string_view key, std::initializer_list<std::string_view> choices) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    return 0;
  }
  const std::string name = Reader::join(prefix, key);
  const std::string value = reader.string(node, name);
  std::size_t index = 0;
  std::string listed;
  for (const std::string_view c : choices) {
    if (value == c) {
      return index;
    }
    listed += fmt::format("{}\"{}\"",
                          index == 0                    ? ""
                          : index + 1 == choices.size() ? " or "
                                                        : ", ",
                          c);
    ++index;
  }
  reader.fail(node, name, fmt::format("'{}' is not {}", printable(value), listed));
}

// [faults] (docs/scenarios.md): off unless `mtbf` is given and not all 0.
void read_faults(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::table* table = reader.table_or_null(root, "faults");
  if (table == nullptr) {
    return;
  }
  reader.check_keys(*table, "faults",
                    {"mtbf", "mttr", "time_to_failure", "time_to_repair", "running", "queue"});
  const std::size_t robots = scenario.robots.size();
  FaultSpec& faults = scenario.faults;
  if (table->get("mtbf") != nullptr) {
    faults.mtbf = per_robot(reader, *table, "faults", "mtbf", robots, 0, 0, false);
  }
  faults.mttr = per_robot(reader, *table, "faults", "mttr", robots, kDefaultMttr, 0, true);
  using F = FaultSpec;
  faults.time_to_failure =
      choice(reader, *table, "faults", "time_to_failure", {"exponential", "fixed"}) == 0
          ? F::Times::Exponential
          : F::Times::Fixed;
  faults.time_to_repair =
      choice(reader, *table, "faults", "time_to_repair", {"exponential", "fixed"}) == 0
          ? F::Times::Exponential
          : F::Times::Fixed;
  faults.running = choice(reader, *table, "faults", "running", {"fail", "return"}) == 0
                       ? F::Running::Fail
                       : F::Running::Return;
  faults.queue = choice(reader, *table, "faults", "queue", {"held", "lost"}) == 0 ? F::Queue::Held
                                                                                  : F::Queue::Lost;
}

// [preemption] (docs/scenarios.md): what an evicted task keeps (model 5.4
// says it restarts from scratch: the default).
void read_preemption(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::table* table = reader.table_or_null(root, "preemption");
  if (table == nullptr) {
    return;
  }
  reader.check_keys(*table, "preemption", {"evicted"});
  scenario.preemption.evicted =
      choice(reader, *table, "preemption", "evicted", {"restart", "resume"}) == 0
          ? PreemptionSpec::Evicted::Restart
          : PreemptionSpec::Evicted::Resume;
}

// [messages] (docs/scenarios.md): off while both probabilities are 0.
void read_messages(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::table* table = reader.table_or_null(root, "messages");
  if (table == nullptr) {
    return;
  }
  reader.check_keys(*table, "messages", {"loss", "delay_probability", "delay"});
  MessageSpec& messages = scenario.messages;
  for (const auto& [key, out] : {std::pair{"loss", &messages.loss},
                                 std::pair{"delay_probability", &messages.delay_probability}}) {
    if (const toml::node* node = table->get(key)) {
      const std::string name = Reader::join("messages", key);
      *out = reader.number(node, name);
      if (!(*out >= 0 && *out <= 1)) {
        reader.fail(node, name, fmt::format("{} is not a probability (0..1)", *out));
      }
    }
  }
  if (messages.loss + messages.delay_probability > 1) {
    reader.fail(table->get("delay_probability"), "messages.delay_probability",
                fmt::format("messages.loss + messages.delay_probability is {}, above 1",
                            messages.loss + messages.delay_probability));
  }
  messages.delay =
      static_cast<int>(reader.integer(*table, "messages", "delay", 1, kMessageDelayRange));
}

void read_tasks(const Reader& reader, const toml::table& root, Scenario& scenario) {
  const toml::table empty;
  const toml::table* table = reader.table_or_null(root, "tasks");
  const toml::table& tasks = table != nullptr ? *table : empty;
  reader.check_keys(tasks, "tasks",
                    {"set", "min_per_cycle", "max_per_cycle", "execution_time", "laxity"});
  scenario.min_per_cycle =
      static_cast<int>(reader.integer(tasks, "tasks", "min_per_cycle", 2, kPerCycleRange));
  scenario.max_per_cycle =
      static_cast<int>(reader.integer(tasks, "tasks", "max_per_cycle", 12, kPerCycleRange));
  if (scenario.max_per_cycle < scenario.min_per_cycle) {
    reader.fail(tasks.get("max_per_cycle") != nullptr ? tasks.get("max_per_cycle")
                                                      : tasks.get("min_per_cycle"),
                "tasks.max_per_cycle",
                fmt::format("{} is below tasks.min_per_cycle ({})", scenario.max_per_cycle,
                            scenario.min_per_cycle));
  }
  scenario.execution_time =
      static_cast<int>(reader.integer(tasks, "tasks", "execution_time", 4, kExecutionTimeRange));
  scenario.laxity = static_cast<int>(reader.integer(tasks, "tasks", "laxity", 5, kLaxityRange));

  const toml::node* set = tasks.get("set");
  if (set == nullptr) {
    scenario.task_set = "balanced";
    scenario.task_types = balanced_task_set();
  } else if (const auto name = set->value_exact<std::string>()) {
    scenario.task_set = *name;
    if (*name == "balanced") {
      scenario.task_types = balanced_task_set();
    } else if (*name == "cpu_heavy") {
      scenario.task_types = cpu_heavy_task_set();
    } else {
      reader.fail(set, "tasks.set",
                  fmt::format("unknown task set '{}' (\"balanced\", \"cpu_heavy\" or an array "
                              "of {{id, cpu, mem}} tables)",
                              *name));
    }
  } else if (const toml::array* types = set->as_array()) {
    scenario.task_set = kCustomTaskSet;
    for (const toml::node& item : *types) {
      const toml::table* type = item.as_table();
      if (type == nullptr) {
        reader.fail(&item, "tasks.set", "each task type is a table {id, cpu, mem}");
      }
      reader.check_keys(*type, "tasks.set",
                        {"id", "cpu", "mem", "gpu", "gpu_mem", "gpu_speedup", "gpu_only"});
      TaskType parsed;
      for (const char* key : {"id", "cpu", "mem"}) {
        if (type->get(key) == nullptr) {
          reader.fail(&item, Reader::join("tasks.set", key), "missing");
        }
      }
      parsed.id = reader.string(type->get("id"), "tasks.set.id");
      // Ids are a column of trace files, which are read line by line.
      if (const std::string problem = text_problem(parsed.id); !problem.empty()) {
        reader.fail(type->get("id"), "tasks.set.id",
                    fmt::format("'{}' {}", printable(parsed.id), problem));
      }
      parsed.cpu = reader.number(type->get("cpu"), "tasks.set.cpu");
      parsed.mem = reader.number(type->get("mem"), "tasks.set.mem");
      if (parsed.cpu <= 0 || parsed.mem <= 0) {
        reader.fail(&item, "tasks.set",
                    fmt::format("task type {}: cpu and mem must be > 0", parsed.id));
      }
      read_type_gpu(GpuReader(reader), *type, parsed);
      scenario.task_types.push_back(parsed);
    }
    if (scenario.task_types.empty()) {
      reader.fail(set, "tasks.set", "needs at least one task type");
    }
  } else {
    reader.fail(
        set, "tasks.set",
        fmt::format("expected a name or an array of tables, got {}", Reader::type_name(*set)));
  }
  if (const TaskType* type = task_larger_than_every_robot(scenario)) {
    // With the default set, point at the robots that are too small.
    reader.fail(set != nullptr ? set : root.get("robots"), "tasks.set", task_too_large_text(*type));
  }
  if (const GpuProblem gpu = gpu_problem(scenario); !gpu.key.empty()) {
    reader.fail(set != nullptr ? set : root.get("robots"), gpu.key, gpu.what);
  }
}

Param read_param(const Reader& reader, const toml::node& node, const std::string& key,
                 const std::string& table_name) {
  Param param;
  param.key = key;
  param.where = reader.where(&node);
  if (const auto b = node.value_exact<bool>()) {
    param.type = Param::Type::Bool;
    param.as_bool = *b;
  } else if (const auto i = node.value_exact<std::int64_t>()) {
    param.type = Param::Type::Int;
    param.as_int = *i;
    param.as_double = static_cast<double>(*i);
  } else if (const auto d = node.value_exact<double>()) {
    param.type = Param::Type::Double;
    param.as_double = *d;
  } else if (const auto s = node.value_exact<std::string>()) {
    param.type = Param::Type::String;
    param.as_string = *s;
  } else {
    reader.fail(&node, Reader::join(table_name, key),
                fmt::format("allocator parameters are booleans, numbers or strings, got {}",
                            Reader::type_name(node)));
  }
  return param;
}

void read_allocators(const Reader& reader, const toml::table& root, Scenario& scenario,
                     const ScenarioOptions& options, const std::filesystem::path& base) {
  const toml::node* list = root.get("allocators");
  std::vector<std::string> names;
  if (list == nullptr) {
    names = {"local"};
  } else {
    const toml::array* array = list->as_array();
    if (array == nullptr) {
      reader.fail(list, "allocators",
                  fmt::format("expected an array of names, got {}", Reader::type_name(*list)));
    }
    for (const toml::node& item : *array) {
      std::string name = reader.string(&item, "allocators");
      if (name.empty()) {
        reader.fail(&item, "allocators", "an allocator name is empty");
      }
      if (const std::string problem = text_problem(name); !problem.empty()) {
        reader.fail(&item, "allocators", fmt::format("'{}' {}", printable(name), problem));
      }
      if (std::find(names.begin(), names.end(), name) != names.end()) {
        reader.fail(&item, "allocators", fmt::format("'{}' is listed twice", name));
      }
      // An allocator's table is the top-level table of its name: a name that
      // is a section or key of the scenario would make that section its table.
      if (scenario_keys().contains(name)) {
        reader.fail(&item, "allocators",
                    fmt::format("'{}' is a key of the scenario, not an allocator name", name));
      }
      names.push_back(std::move(name));
    }
    if (names.empty()) {
      reader.fail(list, "allocators", "needs at least one allocator");
    }
  }
  // Tables that are not sections belong to allocators; one that belongs to
  // no listed allocator and neither is named after a plugin nor names one
  // (`plugin = ...`) is most likely a typo.
  std::vector<std::string> unlisted;
  for (const auto& [key, node] : root) {
    if (scenario_keys().contains(key.str())) {
      continue;
    }
    const std::string name(key.str());
    const bool listed = std::find(names.begin(), names.end(), name) != names.end();
    if (!node.is_table()) {
      reader.fail(&node, name, "unknown key");
    }
    if (!listed) {
      if (node.as_table()->get("plugin") == nullptr &&
          !(options.is_allocator && options.is_allocator(name))) {
        reader.fail(&node, name,
                    "unknown table (neither a section nor an allocator listed in 'allocators')");
      }
      unlisted.push_back(name);
    }
  }
  const auto read_spec = [&](const std::string& name) {
    AllocatorSpec spec;
    spec.name = name;
    spec.plugin = name;
    spec.where = reader.where(list);
    if (const toml::node* node = root.get(name)) {
      spec.where = reader.where(node);
      for (const auto& [key, value] : *node->as_table()) {
        const std::string key_text(key.str());
        const std::string full = Reader::join(name, key_text);
        if (key_text == "plugin") {
          spec.plugin = reader.string(&value, full);
          // A path (not a bare plugin name) is relative to the scenario file,
          // like `trace`, `load` and `save`.
          const std::filesystem::path as_path(spec.plugin);
          const bool is_path = spec.plugin.find('/') != std::string::npos ||
                               as_path.extension() == ".so" || as_path.extension() == ".dylib" ||
                               as_path.extension() == ".dll";
          if (is_path && as_path.is_relative()) {
            spec.plugin = (base / spec.plugin).string();
          }
          spec.where = reader.where(&value);
        } else if (key_text == "load") {
          spec.load_state = base / reader.string(&value, full);
          spec.load_where = reader.where(&value);
        } else if (key_text == "save") {
          spec.save_state = base / reader.string(&value, full);
          spec.save_where = reader.where(&value);
        } else {
          spec.params.push_back(read_param(reader, value, key_text, name));
        }
      }
    }
    return spec;
  };
  for (const std::string& name : names) {
    scenario.allocators.push_back(read_spec(name));
  }
  for (const std::string& name : unlisted) {
    scenario.unlisted_allocators.push_back(read_spec(name));
  }
}

// ---- TOML syntax errors
//
// toml++ 3.3 quotes the key of a redefinition from its recording buffer,
// which garbles quoted keys ('"seseed" ' for a second "seed"), and points at
// the value rather than the key. The key is read again from the source line.

// Byte offset of the 1-based code-point `column` in `line` (toml++ counts
// columns in code points), or npos past its end.
std::size_t byte_offset(std::string_view line, std::size_t column) {
  std::size_t points = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if ((static_cast<unsigned char>(line[i]) & 0xC0) != 0x80 && ++points == column) {
      return i;
    }
  }
  return points + 1 == column ? line.size() : std::string_view::npos;
}

std::size_t column_of(std::string_view line, std::size_t offset) {
  std::size_t points = 0;
  for (std::size_t i = 0; i < offset && i < line.size(); ++i) {
    points += (static_cast<unsigned char>(line[i]) & 0xC0) != 0x80 ? 1 : 0;
  }
  return points + 1;
}

bool is_bare_key_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

std::size_t skip_blanks(std::string_view line, std::size_t i) {
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
    ++i;
  }
  return i;
}

// A dotted TOML key starting at `i`, as `a.b` (a quoted segment unquoted
// when it is a bare key, else as written), and the offset after it;
// nullopt when none is there.
std::optional<std::pair<std::string, std::size_t>> key_at(std::string_view line, std::size_t i) {
  std::string key;
  for (;;) {
    const std::size_t start = i;
    std::string_view segment;
    if (i < line.size() && (line[i] == '"' || line[i] == '\'')) {
      const char quote = line[i++];
      while (i < line.size() && line[i] != quote) {
        i += quote == '"' && line[i] == '\\' ? 2 : 1;
      }
      if (i >= line.size()) {
        return std::nullopt;
      }
      ++i;
      segment = line.substr(start, i - start);
      const std::string_view inner = segment.substr(1, segment.size() - 2);
      if (!inner.empty() && std::all_of(inner.begin(), inner.end(), is_bare_key_char)) {
        segment = inner;
      }
    } else {
      while (i < line.size() && is_bare_key_char(line[i])) {
        ++i;
      }
      if (i == start) {
        return std::nullopt;
      }
      segment = line.substr(start, i - start);
    }
    key += segment;
    i = skip_blanks(line, i);
    if (i < line.size() && line[i] == '.') {
      key += '.';
      i = skip_blanks(line, i + 1);
      continue;
    }
    return std::pair{key, i};
  }
}

// The key of the key/value pair on `line` whose value starts at byte
// `value`, and the offset where the key starts. Keys start the line or
// follow '{' or ',' of an inline table (outside strings).
std::optional<std::pair<std::string, std::size_t>> key_before_value(std::string_view line,
                                                                    std::size_t value) {
  const auto try_at = [&](std::size_t start) -> std::optional<std::pair<std::string, std::size_t>> {
    start = skip_blanks(line, start);
    const auto key = key_at(line, start);
    if (!key || key->second >= line.size() || line[key->second] != '=') {
      return std::nullopt;
    }
    if (skip_blanks(line, key->second + 1) != value) {
      return std::nullopt;
    }
    return std::pair{key->first, start};
  };
  if (auto found = try_at(0)) {
    return found;
  }
  for (std::size_t i = 0; i < value && i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' || c == '\'') {
      const char quote = c;
      for (++i; i < line.size() && line[i] != quote;) {
        i += quote == '"' && line[i] == '\\' ? 2 : 1;
      }
    } else if (c == '{' || c == ',') {
      if (auto found = try_at(i + 1)) {
        return found;
      }
    }
  }
  return std::nullopt;
}

std::string syntax_message(const toml::parse_error& error, std::string_view text,
                           const std::string& source) {
  const std::string description(error.description());
  const std::size_t line_number = error.source().begin.line;
  const std::size_t column = error.source().begin.column;
  const std::string plain = fmt::format("{}:{}:{}: {}", source, line_number, column, description);
  // The line the error is on.
  std::size_t start = 0;
  for (std::size_t n = 1; n < line_number; ++n) {
    start = text.find('\n', start);
    if (start == std::string_view::npos) {
      return plain;
    }
    ++start;
  }
  std::string_view line = text.substr(start, text.find('\n', start) - start);
  if (!line.empty() && line.back() == '\r') {
    line.remove_suffix(1);
  }
  const std::size_t at = byte_offset(line, column);
  if (at == std::string_view::npos) {
    return plain;
  }
  constexpr std::string_view kExisting = "cannot redefine existing ";
  const auto existing = description.find(kExisting);
  if (existing == std::string::npos) {
    return plain;
  }
  // "integer", "table", "array", ...: what the key already is.
  const std::size_t type_start = existing + kExisting.size();
  const std::string type =
      description.substr(type_start, description.find(' ', type_start) - type_start);
  if (description.find("while parsing key-value pair") != std::string::npos &&
      description.back() == '\'') {
    if (const auto key = key_before_value(line, at)) {
      return fmt::format("{}:{}:{}: duplicate key '{}'", source, line_number,
                         column_of(line, key->second), key->first);
    }
  } else if (description.find("while parsing table header") != std::string::npos &&
             line.substr(at).starts_with("[")) {
    const bool array = line.substr(at).starts_with("[[");
    const auto key = key_at(line, skip_blanks(line, at + (array ? 2 : 1)));
    if (key && key->second < line.size() && line[key->second] == ']') {
      const std::string header =
          fmt::format("{}{}{}", array ? "[[" : "[", key->first, array ? "]]" : "]");
      if (type == "table" && !array) {
        return fmt::format("{}:{}:{}: duplicate table {}", source, line_number, column, header);
      }
      return fmt::format("{}:{}:{}: {}: '{}' is already {} {}", source, line_number, column, header,
                         key->first, type == "array" || type == "integer" ? "an" : "a", type);
    }
  }
  return plain;
}

toml::table parse_document(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& error) {
    throw ScenarioError(syntax_message(error, text, source),
                        {source, static_cast<int>(error.source().begin.line),
                         static_cast<int>(error.source().begin.column), ""});
  }
}

// `seed`: an integer >= 0, or a decimal string for the whole unsigned
// 64-bit range (replication seeds are 64-bit; TOML integers stop at 2^63 - 1).
std::uint64_t read_seed(const Reader& reader, const toml::table& root) {
  const toml::node* node = root.get("seed");
  if (node == nullptr) {
    return 1;
  }
  if (const auto text = node->value_exact<std::string>()) {
    const auto seed = parse_seed(*text);
    if (!seed) {
      reader.fail(node, "seed",
                  fmt::format("'{}' is not a decimal integer 0..18446744073709551615", *text));
    }
    return *seed;
  }
  if (!node->is_integer()) {
    reader.fail(
        node, "seed",
        fmt::format("expected an integer or a decimal string, got {}", Reader::type_name(*node)));
  }
  return static_cast<std::uint64_t>(reader.integer(root, "", "seed", 1, kSeedRange));
}

Scenario build(toml::table& root, const std::string& source, const std::filesystem::path& file,
               const ScenarioOptions& options) {
  for (const std::string& assignment : options.overrides) {
    apply_override(root, assignment);
  }
  const Reader reader(source);
  Scenario scenario;
  scenario.file = file;
  const std::filesystem::path base = file.empty() ? std::filesystem::path{} : file.parent_path();

  const toml::node* name = root.get("name");
  if (name != nullptr) {
    scenario.name = reader.string(name, "name");
  } else {
    scenario.name = file.empty() ? std::string("scenario") : file.stem().string();
  }
  if (const std::string problem = scenario_name_problem(scenario.name); !problem.empty()) {
    reader.fail(
        name, "name",
        fmt::format("'{}' {}{}", printable(scenario.name), problem,
                    name != nullptr ? "" : " (the name comes from the file name: set `name`)"));
  }
  if (const toml::node* node = root.get("description")) {
    scenario.description = reader.string(node, "description");
  }
  scenario.seed = read_seed(reader, root);
  scenario.cycles = reader.integer(root, "", "cycles", 800, kCyclesRange);
  scenario.warmup = reader.integer(root, "", "warmup", 300, kWarmupRange);
  if (scenario.warmup >= scenario.cycles) {
    // With the default warmup, point at the cycles that are too few.
    reader.fail(root.get("warmup") != nullptr ? root.get("warmup") : root.get("cycles"), "warmup",
                fmt::format("{} must be below cycles ({})", scenario.warmup, scenario.cycles));
  }
  scenario.replications = reader.integer(root, "", "replications", 1, kReplicationsRange);
  const ErrorAt error = [&](const toml::node* node, std::string_view key, std::string_view what) {
    const std::string at = reader.where(node);
    return ScenarioError(fmt::format("{}: {}: {}", at, key, what), location_of(at, key));
  };
  read_mobility(root, scenario, error);
  read_robots(reader, root, scenario);
  read_areas(reader, root, scenario);
  apply_mobility_areas(root, scenario, error);
  read_transfer(reader, root, scenario, error);
  read_tasks(reader, root, scenario);
  read_faults(reader, root, scenario);
  read_preemption(reader, root, scenario);
  read_messages(reader, root, scenario);
  if (const toml::node* node = root.get("trace")) {
    scenario.trace_file = base / reader.string(node, "trace");
  }
  read_workload_keys(root, source, base, scenario);
  read_allocators(reader, root, scenario, options, base);
  const auto at = [&](std::string_view section, std::string_view key) -> const toml::node* {
    const toml::node* node = root.get(section);
    if (node != nullptr && !key.empty()) {
      node = node->is_table() ? node->as_table()->get(key) : nullptr;
    }
    return node;
  };
  scenario.locations = {
      {"cycles", reader.where(at("cycles", ""))},
      {"replications", reader.where(at("replications", ""))},
      {"robots",
       reader.where(root["robots"].is_table() ? at("robots", "count") : at("robots", ""))},
      {"tasks.max_per_cycle", reader.where(at("tasks", "max_per_cycle"))},
      {"areas.count", reader.where(at("areas", "count"))},
  };
  return scenario;
}

}  // namespace

std::optional<std::uint64_t> parse_seed(std::string_view text) {
  std::uint64_t value = 0;
  const char* const end = text.data() + text.size();
  if (text.empty() || text.front() < '0' || text.front() > '9') {
    return std::nullopt;  // from_chars would take a '-'
  }
  const auto result = std::from_chars(text.data(), end, value);
  if (result.ec != std::errc{} || result.ptr != end) {
    return std::nullopt;
  }
  return value;
}

std::uint32_t active_extensions(const Scenario& scenario) {
  std::uint32_t bits = 0;
  if (scenario.faults.enabled()) {
    bits |= kExtensionFaults;
  }
  if (scenario.messages.enabled()) {
    bits |= kExtensionMessages;
  }
  return bits;
}

const std::set<std::string, std::less<>>& scenario_keys() {
  static const std::set<std::string, std::less<>> keys = {
      "name",   "description", "seed",     "cycles",   "warmup",     "robots",
      "areas",  "transfer",    "tasks",    "trace",    "allocators", "replications",
      "faults", "messages",    "workload", "mobility", "preemption",
  };
  return keys;
}

Scenario parse_scenario(std::string_view text, std::string_view source_name,
                        const ScenarioOptions& options) {
  return guarded([&]() -> Scenario {
    toml::table root = parse_document(text, std::string(source_name));
    return build(root, std::string(source_name), {}, options);
  });
}

Scenario load_scenario(const std::filesystem::path& file, const ScenarioOptions& options) {
  return guarded([&]() -> Scenario {
    const std::string document = read_input_file(file, "scenario", kMaxScenarioBytes);
    toml::table root = parse_document(document, file.string());
    return build(root, file.string(), file, options);
  });
}

const std::vector<TaskType>& balanced_task_set() {
  // Model section 4, balanced set (22 types).
  static const std::vector<TaskType> set = {
      {"T1", 5, 30},   {"T2", 5, 5},    {"T3", 10, 15},  {"T4", 10, 40},  {"T5", 10, 10},
      {"T6", 15, 10},  {"T7", 15, 25},  {"T8", 15, 15},  {"T9", 20, 35},  {"T10", 20, 30},
      {"T11", 20, 20}, {"T12", 25, 15}, {"T13", 25, 35}, {"T14", 25, 25}, {"T15", 30, 5},
      {"T16", 30, 20}, {"T17", 30, 30}, {"T18", 35, 20}, {"T19", 35, 25}, {"T20", 35, 35},
      {"T21", 40, 10}, {"T22", 40, 40},
  };
  return set;
}

const std::vector<TaskType>& cpu_heavy_task_set() {
  // Model section 4, CPU-heavy set (15 types; T11 is (30, 25) as published).
  static const std::vector<TaskType> set = {
      {"T1", 5, 5},    {"T2", 10, 10},  {"T3", 15, 10},  {"T4", 15, 15},  {"T5", 20, 20},
      {"T6", 25, 15},  {"T7", 25, 25},  {"T8", 30, 5},   {"T9", 30, 20},  {"T10", 30, 30},
      {"T11", 30, 25}, {"T12", 35, 25}, {"T13", 35, 35}, {"T14", 40, 10}, {"T15", 40, 40},
  };
  return set;
}

int arrivals_at(const Scenario& scenario, std::int64_t t) {
  // Sawtooth starting at its minimum at t = 0, period 2 (max - min) (model 10).
  const std::int64_t span = scenario.max_per_cycle - scenario.min_per_cycle;
  if (span == 0) {
    return scenario.min_per_cycle;
  }
  const std::int64_t k = t % (2 * span);
  return static_cast<int>(scenario.min_per_cycle + (k <= span ? k : 2 * span - k));
}

toml::table parse_toml_document(std::string_view text, const std::string& source) {
  return parse_document(text, source);
}

}  // namespace mrta
