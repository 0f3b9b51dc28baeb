#include "memory_estimate.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "errors.hpp"
#include "input_file.hpp"
#include "metrics.hpp"
#include "simulation.hpp"
#include "trace.hpp"
#include "world.hpp"

namespace mrta {
namespace {

// Bytes of CSV text: a cycles.csv row is 24 numeric fields (about 140
// bytes) besides the names and the seed; a runs.csv row about 400.
constexpr double kCycleRowBytes = 140;
constexpr double kRunRowBytes = 400;
// The shortest trace line that holds an arrival ("arrival,0,0,,1,1,1,1,,").
constexpr double kShortestArrivalLine = 22;
// The shortest workload row that holds a task ("0,1,1,0,1").
constexpr double kShortestWorkloadRow = 10;
// A vector filled by push_back holds up to twice its elements.
constexpr double kGrowth = 2;

// Everything in long double, so that no product overflows before the sum
// is saturated.
using Bytes = long double;

struct Sizes {
  Bytes cycles, robots, areas, edges, allocators, replications, concurrent;
  Bytes arrivals;       // of one trace
  Bytes file_arrivals;  // bound from the trace file's size, 0 when generated
  Bytes names;          // scenario and longest allocator name, and a seed
};

Sizes sizes_of(const Scenario& scenario, const MemoryPlan& plan) {
  Sizes s{};
  s.cycles = static_cast<Bytes>(scenario.cycles);
  s.robots = static_cast<Bytes>(scenario.robots.size());
  s.areas = static_cast<Bytes>(scenario.n_areas);
  s.edges = static_cast<Bytes>(scenario.area_edges.size());
  s.allocators = static_cast<Bytes>(plan.allocators);
  s.replications = static_cast<Bytes>(plan.replications);
  s.concurrent = static_cast<Bytes>(std::max<std::uint64_t>(plan.concurrent, 1));
  // The sawtooth's mean over a period (model section 10).
  s.arrivals = s.cycles * (scenario.min_per_cycle + scenario.max_per_cycle) / 2.0L;
  if (scenario.trace_file) {
    s.file_arrivals = static_cast<Bytes>(plan.trace_file_bytes) / kShortestArrivalLine;
    s.arrivals = s.file_arrivals;
  }
  if (scenario.workload.file) {
    s.file_arrivals = static_cast<Bytes>(plan.trace_file_bytes) / kShortestWorkloadRow;
    s.arrivals = s.file_arrivals;
  }
  std::size_t longest = 0;
  for (const AllocatorSpec& spec : scenario.allocators) {
    longest = std::max(longest, spec.name.size());
  }
  s.names = static_cast<Bytes>(scenario.name.size() + longest + 20);
  return s;
}

// One trace in memory (trace.hpp): three per-cycle vectors, the order rows,
// the move rows and the arrivals.
Bytes trace_bytes(const Scenario& scenario, const Sizes& s) {
  if (draw_as_it_runs(scenario)) {
    // Drawn a cycle at a time (trace.hpp): one cycle's rows are held.
    return 3 * sizeof(std::vector<int>) + s.robots * 2 * sizeof(int) +
           static_cast<Bytes>(scenario.max_per_cycle) * sizeof(Arrival);
  }
  Bytes bytes = s.cycles * (3 * sizeof(std::vector<int>) + s.robots * sizeof(int));
  if (scenario.move_period > 0) {
    bytes += s.cycles / scenario.move_period * s.robots * sizeof(int);
  }
  // Generated arrivals are reserved per cycle; read ones grow.
  bytes += s.arrivals * sizeof(Arrival) * (scenario.trace_file ? kGrowth : 1);
  return bytes;
}

// Tasks alive at once (world.hpp keeps only those): a generated task lives
// at most laxity + 1 cycles queued, one reserved and its execution time
// running (preemption requeues it within its deadline). A file's execution
// times are not known here: every arrival may be alive.
Bytes alive_tasks(const Scenario& scenario, const Sizes& s) {
  if (scenario.trace_file || scenario.workload.file) {
    return s.arrivals;
  }
  const Bytes lifetime =
      static_cast<Bytes>(scenario.laxity) + 2 + static_cast<Bytes>(scenario.execution_time);
  return std::min(s.arrivals, static_cast<Bytes>(scenario.max_per_cycle) * lifetime);
}

// One simulation while it runs (cycle_driver.cpp): the tasks alive and the
// window of their ids, the histogram of decision times, its per-cycle
// records, the robots and the areas: per area a list of its robots (every
// robot in one of them), its adjacency and breadth-first search entries
// (world.hpp).
Bytes simulation_bytes(const Scenario& scenario, const Sizes& s) {
  return alive_tasks(scenario, s) * (sizeof(Task) + 2 * sizeof(std::uint32_t)) * kGrowth +
         static_cast<Bytes>(DecisionTimes::kBuckets * sizeof(std::uint64_t)) +
         s.cycles * sizeof(CycleRecord) * (kGrowth + 1) +
         s.areas * (sizeof(std::vector<int>) + 5 * sizeof(int)) + s.edges * 2 * sizeof(int) +
         s.robots * (sizeof(Robot) + sizeof(std::size_t) + sizeof(int) * kGrowth);
}

Bytes estimate(const Scenario& scenario, const MemoryPlan& plan) {
  const Sizes s = sizes_of(scenario, plan);
  // A workload's tasks (workload.hpp) are held once, beside the runs that
  // draw from them a cycle at a time.
  const Bytes workload =
      scenario.workload.file ? s.file_arrivals * sizeof(WorkloadTask) * kGrowth : 0;
  const Bytes trace = trace_bytes(scenario, s);
  const Bytes simulation = simulation_bytes(scenario, s);
  const Bytes cycle_row = kCycleRowBytes + s.names;
  switch (plan.command) {
    case MemoryPlan::Command::Trace: {
      // The trace and its text: an arrival line (about 40 bytes), an order
      // line (a few bytes per robot) per cycle, a line per robot per move.
      Bytes text = s.arrivals * 40 + s.cycles * (20 + s.robots * 3);
      if (scenario.move_period > 0) {
        text += s.cycles / scenario.move_period * s.robots * 20;
      }
      return trace + workload + text * kGrowth;
    }
    case MemoryPlan::Command::Sweep: {
      const Bytes runs = static_cast<Bytes>(plan.points) * s.replications;
      // Each thread: its run's generated trace and one simulation; every
      // point's setup holds its own copy of a file trace.
      const Bytes held_traces = scenario.trace_file ? static_cast<Bytes>(plan.points) * trace : 0;
      const Bytes per_thread = (scenario.trace_file ? 0 : trace) + simulation;
      const Bytes threads = std::min(s.concurrent, runs);
      // The tables at the end: a runs.csv row per (run, allocator), and the
      // aggregate and paired rows per point.
      const Bytes tables =
          runs * s.allocators * kRunRowBytes * kGrowth +
          static_cast<Bytes>(plan.points) * s.allocators * s.allocators * 24 * kRunRowBytes;
      return held_traces + static_cast<Bytes>(plan.points) * workload + threads * per_thread +
             tables;
    }
    case MemoryPlan::Command::Run: break;
  }
  // `mrtasim run` (main.cpp, run_all): a result slot and an error text per
  // (replication, allocator) run, each finished run's per-cycle records,
  // the seeds (twice), the traces of the replications in progress, the
  // simulations running, and at the end every result file's text.
  const Bytes runs = s.replications * s.allocators;
  const Bytes threads = std::min(s.concurrent, runs);
  const Bytes slots = runs * (sizeof(std::optional<AllocatorResult>) + sizeof(std::string));
  const Bytes records = runs * s.cycles * sizeof(CycleRecord);
  // Replication 0's results are copied once more into the report.
  const Bytes report = s.allocators * s.cycles * sizeof(CycleRecord);
  const Bytes seeds = s.replications * sizeof(std::uint64_t) * 2;
  const Bytes traces =
      scenario.trace_file ? trace : std::min(s.concurrent + 1, s.replications) * trace;
  Bytes text = s.allocators * s.cycles * cycle_row + runs * kRunRowBytes +
               s.allocators * s.allocators * 24 * kRunRowBytes;
  if (plan.replications > 1) {
    text += runs * s.cycles * (cycle_row + 8);  // cycles_all.csv
  }
  return slots + records + report + seeds + traces + workload + threads * simulation +
         text * kGrowth;
}

std::uint64_t saturate(Bytes bytes) {
  constexpr auto kMax = std::numeric_limits<std::uint64_t>::max();
  if (!(bytes < static_cast<Bytes>(kMax))) {
    return kMax;
  }
  return static_cast<std::uint64_t>(bytes);
}

}  // namespace

std::uint64_t estimate_memory(const Scenario& scenario, const MemoryPlan& plan) {
  return saturate(estimate(scenario, plan));
}

std::string memory_key(const Scenario& scenario, const MemoryPlan& plan) {
  // Each key at its default, the others as given: the key whose default
  // lowers the estimate most is the one to name.
  std::string key = "cycles";
  Bytes lowest = estimate(scenario, plan);
  const auto consider = [&](const char* name, const Scenario& changed,
                            const MemoryPlan& changed_plan) {
    const Bytes bytes = estimate(changed, changed_plan);
    if (bytes < lowest) {
      lowest = bytes;
      key = name;
    }
  };
  if (scenario.cycles > 800) {
    Scenario changed = scenario;
    changed.cycles = 800;
    consider("cycles", changed, plan);
  }
  if (plan.replications > 1) {
    MemoryPlan changed = plan;
    changed.replications = 1;
    consider("replications", scenario, changed);
  }
  if (scenario.robots.size() > 7) {
    Scenario changed = scenario;
    changed.robots.resize(7);
    consider("robots", changed, plan);
  }
  if (scenario.max_per_cycle > 12) {
    Scenario changed = scenario;
    changed.max_per_cycle = 12;
    changed.min_per_cycle = std::min(changed.min_per_cycle, 12);
    consider("tasks.max_per_cycle", changed, plan);
  }
  if (scenario.n_areas > 3) {
    Scenario changed = scenario;
    changed.n_areas = 3;
    consider("areas.count", changed, plan);
  }
  return key;
}

std::optional<std::uint64_t> physical_memory_half() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) {
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(pages) / 2 * static_cast<std::uint64_t>(page_size);
}

std::optional<std::uint64_t> parse_memory_size(std::string_view text) {
  std::size_t digits = 0;
  while (digits < text.size() &&
         ((text[digits] >= '0' && text[digits] <= '9') || text[digits] == '.')) {
    ++digits;
  }
  if (digits == 0) {
    return std::nullopt;
  }
  double value = 0;
  const auto result = std::from_chars(text.data(), text.data() + digits, value);
  if (result.ec != std::errc{} || result.ptr != text.data() + digits) {
    return std::nullopt;
  }
  std::string_view unit = text.substr(digits);
  double scale = 1;
  if (!unit.empty()) {
    constexpr std::string_view kUnits = "kmgt";
    const char lower = static_cast<char>(unit.front() | 0x20);
    if (const auto index = kUnits.find(lower); index != std::string_view::npos) {
      scale = std::ldexp(1.0, 10 * static_cast<int>(index + 1));
      unit.remove_prefix(1);
      if (!unit.empty() && unit.front() == 'i') {
        unit.remove_prefix(1);
      }
    }
    if (unit == "B" || unit == "b") {
      unit.remove_prefix(1);
    }
    if (!unit.empty()) {
      return std::nullopt;
    }
  }
  const double bytes = std::floor(value * scale);
  if (!(bytes >= 1) || !(bytes < 0x1p63)) {
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(bytes);
}

std::uint64_t default_memory_limit() {
  return physical_memory_half().value_or(std::numeric_limits<std::uint64_t>::max());
}

MemoryPlan run_plan(const Scenario& scenario, std::int64_t replications, std::size_t jobs) {
  MemoryPlan plan;
  plan.command = MemoryPlan::Command::Run;
  plan.replications = static_cast<std::uint64_t>(replications);
  plan.allocators = scenario.allocators.size();
  plan.concurrent = jobs;
  if (scenario.trace_file || scenario.workload.file) {
    // A missing file is reported when it is read.
    std::error_code error;
    const auto size = std::filesystem::file_size(
        scenario.trace_file ? *scenario.trace_file : *scenario.workload.file, error);
    plan.trace_file_bytes = error ? 0 : std::min<std::uint64_t>(size, kMaxTraceBytes);
  }
  return plan;
}

void check_memory(const Scenario& scenario, const MemoryPlan& plan, std::uint64_t limit,
                  const std::string& replications_where) {
  const std::uint64_t need = estimate_memory(scenario, plan);
  if (need <= limit) {
    return;
  }
  const std::string key = memory_key(scenario, plan);
  std::string where = scenario.locations.contains(key) ? scenario.locations.at(key) : "";
  if (key == "replications" && !replications_where.empty()) {
    where = replications_where;
  }
  const std::uint64_t value = key == "cycles"         ? static_cast<std::uint64_t>(scenario.cycles)
                              : key == "replications" ? plan.replications
                              : key == "robots"       ? scenario.robots.size()
                              : key == "areas.count"
                                  ? static_cast<std::uint64_t>(scenario.n_areas)
                                  : static_cast<std::uint64_t>(scenario.max_per_cycle);
  throw ScenarioError(
      fmt::format("{}{}: {} would make the {} need about {} of memory, more than the limit of {} "
                  "(--max-memory)",
                  where.empty() ? "" : where + ": ", key, value,
                  plan.command == MemoryPlan::Command::Sweep   ? "sweep"
                  : plan.command == MemoryPlan::Command::Trace ? "trace"
                                                               : "run",
                  need == std::numeric_limits<std::uint64_t>::max()
                      ? std::string("more than 16 EiB")
                      : size_text(need),
                  size_text(limit)),
      location_of(where, key));
}

}  // namespace mrta
