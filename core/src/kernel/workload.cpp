#include "workload.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <functional>
#include <istream>
#include <map>
#include <optional>
#include <tuple>

#include "csv.hpp"
#include "input_file.hpp"

namespace mrta {
namespace {

// docs/scenarios.md and docs/model.md promise 40 bytes a task.
static_assert(sizeof(WorkloadTask) <= 40);

// The longest execution time a task may have (tasks.execution_time's range).
constexpr double kMaxExecutionCycles = 1 << 20;

// A quotient a hair below or above an integer (0.3 / 0.1) is that integer:
// a unit conversion should not lose a cycle to binary fractions.
double snapped(double x) {
  const double nearest = std::nearbyint(x);
  return std::abs(x - nearest) <= 1e-9 * std::max(1.0, std::abs(x)) ? nearest : x;
}

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) {
    text.remove_suffix(1);
  }
  return text;
}

// One mapped column: its key under workload.columns, its header name, and
// its index in the header once found.
struct Column {
  std::string_view key;
  std::string name;
  std::size_t index = 0;
};

class RowReader {
 public:
  RowReader(const std::string& file, std::size_t line) : file_(file), line_(line) {}

  [[noreturn]] void fail(const Column& column, std::string_view what) const {
    throw ScenarioError(fmt::format("{}:{}: column {} (workload.columns.{}): {}", file_, line_,
                                    column.name, column.key, what),
                        SourceLocation{file_, static_cast<int>(line_), 0,
                                       fmt::format("workload.columns.{}", column.key)});
  }
  [[noreturn]] void fail(std::string_view what) const {
    throw ScenarioError(fmt::format("{}:{}: {}", file_, line_, what),
                        SourceLocation{file_, static_cast<int>(line_), 0, "workload.file"});
  }
  double number(const std::vector<std::string>& fields, const Column& column) const {
    const std::string_view text = trimmed(fields[column.index]);
    if (text.empty()) {
      fail(column, "is empty (a number is needed)");
    }
    double value = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec == std::errc::result_out_of_range) {
      fail(column, fmt::format("'{}' is out of the range of a double", text));
    }
    if (result.ec != std::errc{} || result.ptr != text.data() + text.size()) {
      fail(column, fmt::format("'{}' is not a number", text));
    }
    if (!std::isfinite(value)) {
      fail(column, fmt::format("'{}' is not a finite number", text));
    }
    return value;
  }

 private:
  const std::string& file_;
  std::size_t line_;
};

std::string ranges_text(const WorkloadSpec& spec) {
  std::string text;
  for (const WorkloadSpec::PriorityRange& range : spec.priorities) {
    text += fmt::format("{}{} = [{}, {}]", text.empty() ? "" : ", ", range.priority, range.low,
                        range.high);
  }
  return text;
}

std::shared_ptr<const WorkloadTasks> parse_workload(
    const std::function<bool(std::string&)>& next_line, const std::filesystem::path& path,
    const Scenario& scenario) {
  const WorkloadSpec& spec = scenario.workload;
  auto out = std::make_shared<WorkloadTasks>();
  out->key = workload_key(spec);
  out->robots = scenario.robots;
  out->cycles = scenario.cycles;
  const std::string file = path.string();
  const int n_robots = static_cast<int>(scenario.robots.size());
  // The order of the checks of a row is the order of this list.
  std::vector<Column> columns = {{"arrival", spec.arrival_column},
                                 {"cpu", spec.cpu_column},
                                 {"mem", spec.mem_column},
                                 {"duration", spec.duration_column},
                                 {"priority", spec.priority_column}};
  if (spec.robot_column) {
    columns.push_back({"robot", *spec.robot_column});
  }
  if (spec.type_column) {
    columns.push_back({"type", *spec.type_column});
  }
  const auto column = [&](std::string_view key) -> const Column* {
    for (const Column& c : columns) {
      if (c.key == key) {
        return &c;
      }
    }
    return nullptr;
  };
  std::map<std::string, std::uint32_t, std::less<>> type_of;
  if (!spec.type_column) {
    out->types.emplace_back("task");
  }
  std::string line;
  std::size_t number = 0;
  std::size_t header_fields = 0;
  bool header = false;
  double previous_arrival = 0;
  std::size_t previous_line = 0;
  while (next_line(line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (number == 1 && line.starts_with("\xEF\xBB\xBF")) {
      line.erase(0, 3);  // a UTF-8 byte order mark
    }
    if (trimmed(line).empty() || line.front() == '#') {
      continue;
    }
    const RowReader reader(file, number);
    const auto parsed = csv_fields(line);
    if (!parsed) {
      reader.fail("a quoted field is not closed, or has text after its closing quote");
    }
    const std::vector<std::string>& fields = *parsed;
    if (!header) {
      header = true;
      header_fields = fields.size();
      for (Column& c : columns) {
        std::optional<std::size_t> found;
        for (std::size_t i = 0; i < fields.size(); ++i) {
          if (trimmed(fields[i]) == c.name) {
            if (found) {
              reader.fail(c, "the header names this column twice");
            }
            found = i;
          }
        }
        if (!found) {
          reader.fail(c, "not in the header row");
        }
        c.index = *found;
      }
      continue;
    }
    if (fields.size() != header_fields) {
      reader.fail(fmt::format("expected {} fields as in the header row, found {}", header_fields,
                              fields.size()));
    }
    ++out->rows;
    const Column& arrival_column = *column("arrival");
    const double arrival = reader.number(fields, arrival_column);
    if (previous_line != 0 && arrival < previous_arrival) {
      reader.fail(arrival_column,
                  fmt::format("{} is before the arrival of line {} ({}): the rows must be sorted "
                              "by arrival",
                              arrival, previous_line, previous_arrival));
    }
    previous_arrival = arrival;
    previous_line = number;
    const double cycle = arrival_cycle(arrival, spec);
    if (cycle < 0) {
      reader.fail(
          arrival_column,
          fmt::format("{} is before cycle 0 (arrival - workload.arrival_offset < 0)", arrival));
    }
    WorkloadTask task;
    const Column& cpu_column = *column("cpu");
    const Column& mem_column = *column("mem");
    const double cpu = reader.number(fields, cpu_column);
    const double mem = reader.number(fields, mem_column);
    for (const auto& [c, value, scale] : {std::tuple{&cpu_column, cpu, spec.cpu_scale},
                                          std::tuple{&mem_column, mem, spec.mem_scale}}) {
      if (value < 0) {
        reader.fail(*c, fmt::format("{} is negative", value));
      }
      if (!(value * scale > 0) || !std::isfinite(value * scale)) {
        reader.fail(*c, fmt::format("{} is {} after scaling (a task needs a need > 0)", value,
                                    value * scale));
      }
    }
    task.cpu = cpu * spec.cpu_scale;
    task.mem = mem * spec.mem_scale;
    const bool fits =
        std::any_of(scenario.robots.begin(), scenario.robots.end(), [&](const RobotSpec& r) {
          return task.cpu <= r.cpu_capacity && task.mem <= r.mem_capacity;
        });
    if (!fits) {
      reader.fail(cpu_column,
                  fmt::format("the task ({} cpu, {} mem after scaling; column {} holds its mem) is "
                              "larger than every robot",
                              task.cpu, task.mem, mem_column.name));
    }
    const Column& duration_column = *column("duration");
    const double duration = reader.number(fields, duration_column);
    if (duration < 0) {
      reader.fail(duration_column, fmt::format("{} is negative", duration));
    }
    const double execution = execution_cycles(duration, spec);
    if (execution > kMaxExecutionCycles) {
      reader.fail(duration_column, fmt::format("{} is {} execution cycles, more than {}", duration,
                                               execution, kMaxExecutionCycles));
    }
    task.execution_time = static_cast<std::int32_t>(execution);
    const Column& priority_column = *column("priority");
    const double priority = reader.number(fields, priority_column);
    if (spec.priorities.empty()) {
      if (priority != 1 && priority != 2 && priority != 3) {
        reader.fail(
            priority_column,
            fmt::format("{} is not 1, 2 or 3 (workload.priorities maps another scale)", priority));
      }
      task.priority = static_cast<std::uint8_t>(priority);
    } else {
      const auto range = std::find_if(spec.priorities.begin(), spec.priorities.end(),
                                      [&](const WorkloadSpec::PriorityRange& r) {
                                        return r.low <= priority && priority <= r.high;
                                      });
      if (range == spec.priorities.end()) {
        reader.fail(priority_column, fmt::format("{} is outside workload.priorities ({})", priority,
                                                 ranges_text(spec)));
      }
      task.priority = static_cast<std::uint8_t>(range->priority);
    }
    if (const Column* robot_column = column("robot")) {
      const double robot = reader.number(fields, *robot_column);
      if (robot != std::floor(robot) || robot < 0 || robot >= n_robots) {
        reader.fail(*robot_column, fmt::format("{} is not a robot (0..{})", robot, n_robots - 1));
      }
      task.robot = static_cast<std::int32_t>(robot);
    }
    if (const Column* type_column = column("type")) {
      const std::string& name = fields[type_column->index];
      const auto known = type_of.find(name);
      if (known != type_of.end()) {
        task.type = known->second;
      } else {
        task.type = static_cast<std::uint32_t>(out->types.size());
        out->types.push_back(name);
        type_of.emplace(name, task.type);
      }
    }
    // A row past the run is checked like any other, then left out: one file
    // serves runs of any length (docs/scenarios.md).
    if (cycle >= static_cast<double>(scenario.cycles)) {
      ++out->beyond;
      continue;
    }
    task.cycle = static_cast<std::int64_t>(cycle);
    out->tasks.push_back(task);
  }
  if (!header) {
    RowReader(file, std::max<std::size_t>(number, 1))
        .fail(
            "no header row before the end of the file (the first line that is not blank or a "
            "# comment names the columns)");
  }
  out->tasks.shrink_to_fit();
  return out;
}

}  // namespace

std::string workload_key(const WorkloadSpec& spec) {
  std::string key =
      fmt::format("{}\n{}\n{}\n{}\n{}\n{}\n{}\n{}\n", spec.file ? spec.file->string() : "",
                  spec.arrival_column, spec.cpu_column, spec.mem_column, spec.duration_column,
                  spec.priority_column, spec.robot_column ? "+" + *spec.robot_column : "-",
                  spec.type_column ? "+" + *spec.type_column : "-");
  key += fmt::format("{:a} {:a} {:a} {} {:a} {:a}\n", spec.arrival_offset, spec.arrival_unit,
                     spec.duration_unit, spec.duration_rounding, spec.cpu_scale, spec.mem_scale);
  for (const WorkloadSpec::PriorityRange& range : spec.priorities) {
    key += fmt::format("{} {:a} {:a}\n", range.priority, range.low, range.high);
  }
  return key;
}

double arrival_cycle(double value, const WorkloadSpec& spec) {
  return std::floor(snapped((value - spec.arrival_offset) / spec.arrival_unit));
}

double execution_cycles(double duration, const WorkloadSpec& spec) {
  const double x = snapped(duration / spec.duration_unit);
  double cycles = 0;
  if (spec.duration_rounding == "floor") {
    cycles = std::floor(x);
  } else if (spec.duration_rounding == "round") {
    cycles = std::floor(x + 0.5);
  } else {
    cycles = std::ceil(x);
  }
  return std::max(1.0, cycles);
}

std::shared_ptr<const WorkloadTasks> read_workload(const Scenario& scenario) {
  const WorkloadSpec& spec = scenario.workload;
  const std::filesystem::path& file = spec.file.value();
  std::optional<InputFile> in;
  try {
    in.emplace(file, "workload", kMaxTraceBytes);
  } catch (const ScenarioError& error) {
    // A file that cannot be read is the key's fault: name where it was given.
    if (spec.where.empty()) {
      throw;
    }
    throw ScenarioError(fmt::format("{}: workload.file: {}", spec.where, error.what()),
                        location_of(spec.where, "workload.file"));
  }
  return parse_workload([&in](std::string& line) { return in->getline(line); }, file, scenario);
}

std::shared_ptr<const WorkloadTasks> read_workload(std::istream& in,
                                                   const std::filesystem::path& file,
                                                   const Scenario& scenario) {
  return parse_workload(
      [&in](std::string& line) { return static_cast<bool>(std::getline(in, line)); }, file,
      scenario);
}

bool workload_matches(const WorkloadTasks& tasks, const Scenario& scenario) {
  return tasks.cycles >= scenario.cycles && tasks.key == workload_key(scenario.workload) &&
         std::equal(tasks.robots.begin(), tasks.robots.end(), scenario.robots.begin(),
                    scenario.robots.end(), [](const RobotSpec& a, const RobotSpec& b) {
                      return a.cpu_capacity == b.cpu_capacity && a.mem_capacity == b.mem_capacity;
                    });
}

std::shared_ptr<const WorkloadTasks> workload_for(const Scenario& scenario) {
  if (!scenario.workload.file) {
    return nullptr;
  }
  const auto& held = scenario.workload.tasks;
  if (held && workload_matches(*held, scenario)) {
    return held;
  }
  return read_workload(scenario);
}

void attach_workload(Scenario& scenario) {
  if (scenario.workload.file) {
    scenario.workload.tasks = workload_for(scenario);
  }
}

}  // namespace mrta
