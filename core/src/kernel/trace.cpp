#include "trace.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <functional>
#include <istream>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>

#include "csv.hpp"
#include "input_file.hpp"
#include "random.hpp"

namespace mrta {

std::uint32_t Trace::type_index(const std::string& name) {
  const auto found = std::find(types.begin(), types.end(), name);
  if (found != types.end()) {
    return static_cast<std::uint32_t>(found - types.begin());
  }
  types.push_back(name);
  return static_cast<std::uint32_t>(types.size() - 1);
}

Trace empty_trace(const Scenario& scenario) {
  Trace trace;
  trace.cycles = scenario.cycles;
  trace.n_robots = static_cast<int>(scenario.robots.size());
  const auto cycles = static_cast<std::size_t>(scenario.cycles);
  trace.arrivals.resize(cycles);
  trace.moves.resize(cycles);
  trace.order.resize(cycles);
  return trace;
}

TraceGenerator::TraceGenerator(const Scenario& scenario, std::uint64_t seed)
    : scenario_(&scenario),
      random_(derive_seed(seed, "environment")),
      areas_(scenario.area_probabilities),
      workload_(workload_for(scenario)),
      workload_random_(derive_seed(seed, "workload")) {}

void TraceGenerator::next(CycleTrace& out) {
  const Scenario& scenario = *scenario_;
  const std::int64_t t = cycle_++;
  // Moves every move_period cycles, the first at t = move_period (model 3).
  out.moves.clear();
  if (scenario.move_period > 0 && t > 0 && t % scenario.move_period == 0) {
    out.moves.resize(scenario.robots.size());
    for (int& area : out.moves) {
      area = static_cast<int>(random_.weighted(areas_));
    }
  }
  out.arrivals.clear();
  if (workload_) {
    // The file's tasks of cycle t, in file order; the environment stream
    // draws nothing for them.
    const std::vector<WorkloadTask>& tasks = workload_->tasks;
    for (; next_task_ < tasks.size() && tasks[next_task_].cycle <= t; ++next_task_) {
      const WorkloadTask& task = tasks[next_task_];
      Arrival arrival;
      arrival.type = task.type;
      arrival.cpu = task.cpu;
      arrival.mem = task.mem;
      arrival.priority = task.priority;
      arrival.robot = task.robot >= 0
                          ? task.robot
                          : static_cast<int>(workload_random_.below(scenario.robots.size()));
      arrival.execution_time = task.execution_time;
      out.arrivals.push_back(arrival);
    }
  }
  const int count = workload_ ? 0 : arrivals_at(scenario, t);
  out.arrivals.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const std::size_t type_index = random_.below(scenario.task_types.size());
    const TaskType& type = scenario.task_types[type_index];
    Arrival arrival;
    arrival.type = static_cast<std::uint32_t>(type_index);
    arrival.cpu = type.cpu;
    arrival.mem = type.mem;
    arrival.priority = static_cast<int>(random_.below(3)) + 1;
    arrival.robot = static_cast<int>(random_.below(scenario.robots.size()));
    arrival.execution_time = scenario.execution_time;
    out.arrivals.push_back(arrival);
  }
  // The order starts from the identity every cycle (not from the last
  // cycle's permutation).
  out.order.resize(scenario.robots.size());
  for (std::size_t r = 0; r < out.order.size(); ++r) {
    out.order[r] = static_cast<int>(r);
  }
  random_.shuffle(out.order);
}

bool draw_as_it_runs(const Scenario& scenario) {
  constexpr double kHeldTraceBytes = 32.0 * 1024 * 1024;
  // The sawtooth's mean over a period (model section 10), and a decision
  // order row per cycle.
  const auto cycles = static_cast<double>(scenario.cycles);
  const double arrivals = cycles * (scenario.min_per_cycle + scenario.max_per_cycle) / 2.0;
  const double bytes = arrivals * sizeof(Arrival) +
                       cycles * static_cast<double>(scenario.robots.size()) * sizeof(int);
  // A workload's tasks are held once for every run: no run copies them.
  return !scenario.trace_file && (scenario.workload.file || bytes > kHeldTraceBytes);
}

Trace generate_trace(const Scenario& scenario, std::uint64_t seed) {
  Trace trace = empty_trace(scenario);
  TraceGenerator generator(scenario, seed);
  if (generator.workload() != nullptr) {
    trace.types = generator.workload()->types;
  } else {
    for (const TaskType& type : scenario.task_types) {
      trace.types.push_back(type.id);
    }
  }
  CycleTrace cycle;
  for (std::size_t t = 0; t < static_cast<std::size_t>(scenario.cycles); ++t) {
    generator.next(cycle);
    trace.arrivals[t] = std::move(cycle.arrivals);
    trace.moves[t] = std::move(cycle.moves);
    trace.order[t] = std::move(cycle.order);
  }
  return trace;
}

void write_trace(const Trace& trace, std::ostream& out) {
  out << "# mrtasim trace 1\n";
  out << "kind,cycle,robot,type,cpu,mem,priority,execution_time,area,order\n";
  for (std::int64_t t = 0; t < trace.cycles; ++t) {
    const auto index = static_cast<std::size_t>(t);
    const auto& moves = trace.moves[index];
    for (std::size_t r = 0; r < moves.size(); ++r) {
      out << fmt::format("move,{},{},,,,,,{},\n", t, r, moves[r]);
    }
    for (const Arrival& a : trace.arrivals[index]) {
      out << fmt::format("arrival,{},{},{},{},{},{},{},,\n", t, a.robot,
                         csv_field(trace.type_name(a)), a.cpu, a.mem, a.priority, a.execution_time);
    }
    std::string order;
    for (const int r : trace.order[index]) {
      order += order.empty() ? fmt::format("{}", r) : fmt::format(" {}", r);
    }
    out << fmt::format("order,{},,,,,,,,{}\n", t, order);
  }
}

namespace {

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream stream(line);
  while (std::getline(stream, field, separator)) {
    fields.push_back(field);
  }
  if (!line.empty() && line.back() == separator) {
    fields.emplace_back();
  }
  return fields;
}

class TraceReader {
 public:
  TraceReader(std::string file, std::size_t line) : file_(std::move(file)), line_(line) {}

  [[noreturn]] void fail(std::string_view what) const {
    throw ScenarioError(fmt::format("{}:{}: {}", file_, line_, what));
  }
  std::int64_t integer(const std::string& text, std::string_view column, std::int64_t min,
                       std::int64_t max) const {
    std::int64_t value = 0;
    const auto* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (text.empty() || result.ec != std::errc{} || result.ptr != end) {
      fail(fmt::format("column {}: '{}' is not an integer", column, text));
    }
    if (value < min || value > max) {
      fail(fmt::format("column {}: {} is out of range ({}..{})", column, value, min, max));
    }
    return value;
  }
  double number(const std::string& text, std::string_view column) const {
    double value = 0;
    const auto* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (text.empty() || result.ec != std::errc{} || result.ptr != end || !(value > 0)) {
      fail(fmt::format("column {}: '{}' is not a positive number", column, text));
    }
    return value;
  }

 private:
  std::string file_;
  std::size_t line_;
};

// The trace format's reader over a source of lines (a file or a stream);
// `file` names the source in errors.
Trace parse_trace(const std::function<bool(std::string&)>& next_line,
                  const std::filesystem::path& file, const Scenario& scenario);

}  // namespace

Trace read_trace(const std::filesystem::path& file, const Scenario& scenario) {
  InputFile in(file, "trace", kMaxTraceBytes);
  return parse_trace([&in](std::string& line) { return in.getline(line); }, file, scenario);
}

Trace read_trace(std::istream& in, const std::filesystem::path& file, const Scenario& scenario) {
  return parse_trace([&in](std::string& line) { return static_cast<bool>(std::getline(in, line)); },
                     file, scenario);
}

namespace {

Trace parse_trace(const std::function<bool(std::string&)>& next_line,
                  const std::filesystem::path& file, const Scenario& scenario) {
  Trace trace = empty_trace(scenario);
  const auto cycles = static_cast<std::size_t>(scenario.cycles);
  const int robots = trace.n_robots;
  std::string line;
  std::size_t number = 0;
  bool header = false;
  // The line of the first move row of each cycle with moves.
  std::map<std::size_t, std::size_t> first_move_line;
  std::map<std::string, std::uint32_t, std::less<>> type_of;
  while (next_line(line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    const TraceReader reader(file.string(), number);
    if (number == 1) {
      if (line != "# mrtasim trace 1") {
        reader.fail("not an mrtasim trace (first line must be '# mrtasim trace 1')");
      }
      continue;
    }
    if (line.empty() || line.front() == '#') {
      continue;
    }
    if (!header) {
      if (line != "kind,cycle,robot,type,cpu,mem,priority,execution_time,area,order") {
        reader.fail("unexpected column header");
      }
      header = true;
      continue;
    }
    const auto parsed = csv_fields(line);
    if (!parsed) {
      reader.fail("a quoted field is not closed, or has text after its closing quote");
    }
    const std::vector<std::string>& fields = *parsed;
    if (fields.size() != 10) {
      reader.fail(fmt::format("expected 10 columns, found {}", fields.size()));
    }
    const auto t = reader.integer(fields[1], "cycle", 0, scenario.cycles - 1);
    const auto index = static_cast<std::size_t>(t);
    if (fields[0] == "arrival") {
      Arrival arrival;
      arrival.robot = static_cast<int>(reader.integer(fields[2], "robot", 0, robots - 1));
      // A file may name many types: look them up in a map, not the list.
      const auto known = type_of.find(fields[3]);
      if (known != type_of.end()) {
        arrival.type = known->second;
      } else {
        arrival.type = trace.type_index(fields[3]);
        type_of.emplace(fields[3], arrival.type);
      }
      arrival.cpu = reader.number(fields[4], "cpu");
      arrival.mem = reader.number(fields[5], "mem");
      arrival.priority = static_cast<int>(reader.integer(fields[6], "priority", 1, 3));
      arrival.execution_time =
          static_cast<int>(reader.integer(fields[7], "execution_time", 1, 1 << 20));
      const RobotSpec& largest = *std::max_element(
          scenario.robots.begin(), scenario.robots.end(),
          [](const RobotSpec& a, const RobotSpec& b) { return a.cpu_capacity < b.cpu_capacity; });
      const bool fits =
          std::any_of(scenario.robots.begin(), scenario.robots.end(), [&](const RobotSpec& r) {
            return arrival.cpu <= r.cpu_capacity && arrival.mem <= r.mem_capacity;
          });
      if (!fits) {
        reader.fail(fmt::format("task ({} cpu, {} mem) is larger than every robot (largest CPU {})",
                                arrival.cpu, arrival.mem, largest.cpu_capacity));
      }
      trace.arrivals[index].push_back(arrival);
    } else if (fields[0] == "move") {
      const auto robot =
          static_cast<std::size_t>(reader.integer(fields[2], "robot", 0, robots - 1));
      const auto area =
          static_cast<int>(reader.integer(fields[8], "area", 0, scenario.n_areas - 1));
      auto& moves = trace.moves[index];
      if (moves.empty()) {
        moves.assign(static_cast<std::size_t>(robots), -1);
        first_move_line.emplace(index, number);
      }
      if (moves[robot] != -1) {
        reader.fail(fmt::format("robot {} moves twice in cycle {}", robot, t));
      }
      moves[robot] = area;
    } else if (fields[0] == "order") {
      if (!trace.order[index].empty()) {
        reader.fail(fmt::format("second order row for cycle {}", t));
      }
      std::vector<int> order;
      std::vector<bool> seen(static_cast<std::size_t>(robots), false);
      for (const std::string& item : split(fields[9], ' ')) {
        if (item.empty()) {
          continue;
        }
        const auto robot = static_cast<int>(reader.integer(item, "order", 0, robots - 1));
        if (seen[static_cast<std::size_t>(robot)]) {
          reader.fail(fmt::format("robot {} appears twice in the order", robot));
        }
        seen[static_cast<std::size_t>(robot)] = true;
        order.push_back(robot);
      }
      if (static_cast<int>(order.size()) != robots) {
        reader.fail(
            fmt::format("the order lists {} robots, the scenario has {}", order.size(), robots));
      }
      trace.order[index] = std::move(order);
    } else {
      reader.fail(fmt::format("unknown row kind '{}' (arrival, move or order)", fields[0]));
    }
  }
  // What is missing is known only at the end of the file: those errors name
  // its last line (line 1 of an empty file), or the first move row of a
  // cycle that moves some robots but not all.
  const TraceReader at_end(file.string(), std::max<std::size_t>(number, 1));
  if (number == 0) {
    at_end.fail("the file is empty (its first line must be '# mrtasim trace 1')");
  }
  if (!header) {
    at_end.fail("no column header before the end of the file");
  }
  for (std::size_t t = 0; t < cycles; ++t) {
    const auto& moves = trace.moves[t];
    if (!moves.empty() && std::find(moves.begin(), moves.end(), -1) != moves.end()) {
      const int robot = static_cast<int>(std::find(moves.begin(), moves.end(), -1) - moves.begin());
      TraceReader(file.string(), first_move_line.at(t))
          .fail(fmt::format("cycle {} moves some robots but not all of them (no move row for "
                            "robot {})",
                            t, robot));
    }
    if (trace.order[t].empty()) {
      at_end.fail(fmt::format("no order row for cycle {} before the end of the file", t));
    }
  }
  return trace;
}

}  // namespace

Trace scenario_trace(const Scenario& scenario, std::uint64_t seed) {
  if (scenario.trace_file) {
    return read_trace(*scenario.trace_file, scenario);
  }
  return generate_trace(scenario, seed);
}

}  // namespace mrta
