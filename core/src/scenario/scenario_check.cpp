// check_scenario: the loader's rules (scenario_rules.hpp) applied to a
// Scenario value, which a user of the library may have changed after
// loading. The checks follow the loader's order, so that of two faults the
// same one is reported first.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <string_view>

#include "mobility_keys.hpp"
#include "gpu_keys.hpp"
#include "scenario.hpp"
#include "scenario_rules.hpp"
#include "workload_keys.hpp"

namespace mrta {
namespace {

bool same_types(const std::vector<TaskType>& a, const std::vector<TaskType>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](const TaskType& x, const TaskType& y) {
                      return x.id == y.id && x.cpu == y.cpu && x.mem == y.mem;
                    });
}

class Checker {
 public:
  explicit Checker(const Scenario& scenario) : scenario_(scenario) {}

  // Throws for `key` (a dotted key of docs/scenarios.md, with [i] for an
  // entry of an array), naming the scenario: a Scenario checked here need
  // not come from a file, so there is no line to point at.
  [[noreturn]] void fail(std::string_view key, std::string_view what) const {
    throw ScenarioError(fmt::format("scenario {}: {}: {}", printable(scenario_.name), key, what),
                        SourceLocation{std::string(), 0, 0, std::string(key)});
  }

  void integer(std::string_view key, std::int64_t value, IntRange range) const {
    if (!range.contains(value)) {
      fail(key, range_text(value, range));
    }
  }

  // Capacities and task demands: the loader reads only finite numbers, and
  // a NaN would pass every comparison of the model.
  void positive(std::string_view key, double value) const {
    if (!std::isfinite(value) || value <= 0) {
      fail(key, fmt::format("{} is out of range (must be a finite number > 0)", value));
    }
  }

  void run() const {
    check_name();
    integer("cycles", scenario_.cycles, kCyclesRange);
    integer("warmup", scenario_.warmup, IntRange{kWarmupRange.min, scenario_.cycles - 1});
    integer("replications", scenario_.replications, kReplicationsRange);
    check_robots();
    check_areas();
    check_transfer();
    check_mobility(scenario_,
                   [this](std::string_view key, std::string_view what) { fail(key, what); });
    check_tasks();
    check_faults();
    check_messages();
    if (const WorkloadProblem problem = workload_problem(scenario_); !problem.key.empty()) {
      fail(problem.key, problem.what);
    }
    check_allocators();
  }

 private:
  void check_name() const {
    if (const std::string problem = scenario_name_problem(scenario_.name); !problem.empty()) {
      fail("name", fmt::format("'{}' {}", printable(scenario_.name), problem));
    }
  }

  void check_robots() const {
    integer("robots", static_cast<std::int64_t>(scenario_.robots.size()), kRobotsRange);
    integer("robots.start_area", scenario_.start_area, kStartAreaRange);
    for (std::size_t i = 0; i < scenario_.robots.size(); ++i) {
      positive(fmt::format("robots.cpu[{}]", i), scenario_.robots[i].cpu_capacity);
    }
    for (std::size_t i = 0; i < scenario_.robots.size(); ++i) {
      positive(fmt::format("robots.mem[{}]", i), scenario_.robots[i].mem_capacity);
    }
  }

  void check_areas() const {
    const int n = scenario_.n_areas;
    integer("areas.count", n, kAreasRange);
    integer("areas.move_period", scenario_.move_period, kMovePeriodRange);
    if (const std::string problem = probabilities_problem(scenario_.area_probabilities, n);
        !problem.empty()) {
      fail("areas.probabilities", problem);
    }
    for (std::size_t i = 0; i < scenario_.area_edges.size(); ++i) {
      const auto [a, b] = scenario_.area_edges[i];
      if (a < 0 || b < 0 || a >= n || b >= n) {
        fail(fmt::format("areas.edges[{}]", i),
             fmt::format("[{}, {}] is out of range (must be area indices 0..{})", a, b, n - 1));
      }
    }
    integer("robots.start_area", scenario_.start_area, IntRange{kStartAreaRange.min, n - 1});
  }

  void check_transfer() const {
    const int hops = scenario_.range_hops;
    if (hops != kUnboundedRange && !kRangeHopsRange.contains(hops)) {
      fail("transfer.range",
           fmt::format("{} is out of range (must be {} for \"all\", or {}..{})", hops,
                       kUnboundedRange, kRangeHopsRange.min, kRangeHopsRange.max));
    }
  }

  void check_faults() const {
    const FaultSpec& faults = scenario_.faults;
    if (faults.mtbf.empty()) {
      return;  // off
    }
    const std::size_t robots = scenario_.robots.size();
    for (const auto& [key, values] :
         {std::pair{"faults.mtbf", &faults.mtbf}, std::pair{"faults.mttr", &faults.mttr}}) {
      if (values->size() != robots) {
        fail(key, fmt::format("has {} entries but robots.count is {}", values->size(), robots));
      }
    }
    for (std::size_t i = 0; i < robots; ++i) {
      if (!std::isfinite(faults.mtbf[i]) || faults.mtbf[i] < 0) {
        fail(fmt::format("faults.mtbf[{}]", i),
             fmt::format("{} is out of range (must be a finite number >= 0)", faults.mtbf[i]));
      }
      positive(fmt::format("faults.mttr[{}]", i), faults.mttr[i]);
    }
  }

  void check_messages() const {
    const MessageSpec& messages = scenario_.messages;
    for (const auto& [key, value] :
         {std::pair{"messages.loss", messages.loss},
          std::pair{"messages.delay_probability", messages.delay_probability}}) {
      if (!(value >= 0 && value <= 1)) {
        fail(key, fmt::format("{} is not a probability (0..1)", value));
      }
    }
    if (messages.loss + messages.delay_probability > 1) {
      fail("messages.delay_probability",
           fmt::format("messages.loss + messages.delay_probability is {}, above 1",
                       messages.loss + messages.delay_probability));
    }
    integer("messages.delay", messages.delay, kMessageDelayRange);
  }

  void check_tasks() const {
    integer("tasks.min_per_cycle", scenario_.min_per_cycle, kPerCycleRange);
    integer("tasks.max_per_cycle", scenario_.max_per_cycle,
            IntRange{scenario_.min_per_cycle, kPerCycleRange.max});
    integer("tasks.execution_time", scenario_.execution_time, kExecutionTimeRange);
    integer("tasks.laxity", scenario_.laxity, kLaxityRange);
    check_task_set();
    const std::vector<TaskType>& types = scenario_.task_types;
    if (types.empty()) {
      fail("tasks.set", "needs at least one task type");
    }
    for (std::size_t i = 0; i < types.size(); ++i) {
      // Ids are a column of trace files, which are read line by line.
      if (const std::string problem = text_problem(types[i].id); !problem.empty()) {
        fail(fmt::format("tasks.set[{}].id", i),
             fmt::format("'{}' {}", printable(types[i].id), problem));
      }
      positive(fmt::format("tasks.set[{}].cpu", i), types[i].cpu);
      positive(fmt::format("tasks.set[{}].mem", i), types[i].mem);
    }
    if (const TaskType* type = task_larger_than_every_robot(scenario_)) {
      fail("tasks.set", task_too_large_text(*type));
    }
    if (const GpuProblem gpu = gpu_problem(scenario_); !gpu.key.empty()) {
      fail(gpu.key, gpu.what);
    }
  }

  // `task_set` names the task types: a value that says "cpu_heavy" over
  // other types would describe a run that never happened.
  void check_task_set() const {
    const std::string& set = scenario_.task_set;
    const std::vector<TaskType>* published = set == "balanced"    ? &balanced_task_set()
                                             : set == "cpu_heavy" ? &cpu_heavy_task_set()
                                                                  : nullptr;
    if (published == nullptr && set != kCustomTaskSet) {
      fail("tasks.set", fmt::format("'{}' is not \"balanced\", \"cpu_heavy\" or \"{}\"",
                                    printable(set), kCustomTaskSet));
    }
    if (published != nullptr && !same_types(scenario_.task_types, *published)) {
      fail("tasks.set", fmt::format("the task types are not the {} set (set task_set to \"{}\" "
                                    "for other types)",
                                    set, kCustomTaskSet));
    }
  }

  void check_allocators() const {
    if (scenario_.allocators.empty()) {
      fail("allocators", "needs at least one allocator");
    }
    std::set<std::string_view> listed;
    for (std::size_t i = 0; i < scenario_.allocators.size(); ++i) {
      const std::string& name = scenario_.allocators[i].name;
      const std::string key = fmt::format("allocators[{}]", i);
      if (name.empty()) {
        fail(key, "an allocator name is empty");
      }
      if (const std::string problem = text_problem(name); !problem.empty()) {
        fail(key, fmt::format("'{}' {}", printable(name), problem));
      }
      if (!listed.insert(name).second) {
        fail(key, fmt::format("'{}' is listed twice", name));
      }
      // An allocator's table is the top-level table of its name.
      if (scenario_keys().contains(name)) {
        fail(key, fmt::format("'{}' is a key of the scenario, not an allocator name", name));
      }
    }
    // Unlisted tables are top-level tables of the file: neither a section
    // nor a listed allocator, each once.
    std::set<std::string_view> unlisted;
    for (const AllocatorSpec& spec : scenario_.unlisted_allocators) {
      const std::string& name = spec.name;
      if (listed.contains(name)) {
        fail(name, fmt::format("'{}' is listed in allocators and unlisted", printable(name)));
      }
      if (scenario_keys().contains(name)) {
        fail(name, fmt::format("'{}' is a key of the scenario, not an allocator name", name));
      }
      if (!unlisted.insert(name).second) {
        fail(name, fmt::format("unlisted allocator '{}' is given twice", printable(name)));
      }
    }
    for (const AllocatorSpec& spec : scenario_.allocators) {
      check_params(spec);
    }
    for (const AllocatorSpec& spec : scenario_.unlisted_allocators) {
      check_params(spec);
    }
  }

  // The keys of an allocator's table: each once (a TOML table has no
  // duplicates, the host would find only the first), none of the host's own.
  void check_params(const AllocatorSpec& spec) const {
    std::set<std::string_view> keys;
    for (const Param& param : spec.params) {
      const std::string key = fmt::format("{}.{}", spec.name, param.key);
      if (host_allocator_keys().contains(param.key)) {
        fail(key,
             "is read by the host (AllocatorSpec's plugin, load_state, save_state), not a "
             "plugin parameter");
      }
      if (!keys.insert(param.key).second) {
        fail(key, "is given twice");
      }
      switch (param.type) {
        case Param::Type::Bool:
        case Param::Type::Double:
        case Param::Type::String: break;
        case Param::Type::Int:
          // The loader sets both; a plugin reading an integer as a double
          // gets as_double.
          if (param.as_double != static_cast<double>(param.as_int)) {
            fail(key, fmt::format("an integer parameter's as_double ({}) is not its as_int ({})",
                                  param.as_double, param.as_int));
          }
          break;
        default: fail(key, "has no parameter type (bool, int, double or string)");
      }
    }
  }

  const Scenario& scenario_;
};

}  // namespace

void check_scenario(const Scenario& scenario) {
  Checker(scenario).run();
}

}  // namespace mrta
