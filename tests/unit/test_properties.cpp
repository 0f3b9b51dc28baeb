// Property tests: many random small scenarios run with the `local` plugin
// (L-Bound, model 6.1) through simulate(), invariants checked every cycle.
// Each property is a law of the model that holds for any scenario; the event
// log is replayed to check them independently of the simulator's counters.
#include <doctest/doctest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support.hpp"

using namespace mrta;

namespace {

constexpr int kScenarios = 200;

// One random small scenario, as TOML text, from a fixed generator seed.
std::string random_scenario(std::mt19937_64& gen) {
  const auto pick = [&gen](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(gen);
  };
  const int robots = pick(1, 6);
  const int areas = pick(1, 3);
  const int cycles = pick(5, 40);
  std::ostringstream out;
  out << "seed = " << pick(0, 1000000) << "\n";
  out << "cycles = " << cycles << "\n";
  out << "warmup = " << pick(0, cycles - 1) << "\n";
  out << "[robots]\ncount = " << robots << "\n";
  // Heterogeneous capacities of at least 40, so every task fits some robot.
  for (const char* key : {"cpu", "mem"}) {
    out << key << " = [";
    for (int r = 0; r < robots; ++r) {
      out << (r == 0 ? "" : ", ") << pick(40, 150);
    }
    out << "]\n";
  }
  out << "start_area = " << pick(0, areas - 1) << "\n";
  out << "[areas]\ncount = " << areas << "\nmove_period = " << pick(0, 5) << "\nedges = [";
  bool first = true;
  for (int a = 0; a < areas; ++a) {
    for (int b = a + 1; b < areas; ++b) {
      if (pick(0, 1) == 1) {
        out << (first ? "" : ", ") << "[" << a << ", " << b << "]";
        first = false;
      }
    }
  }
  out << "]\n";
  static const char* const kRanges[] = {"\"area\"", "\"all\"", "0", "1", "2"};
  out << "[transfer]\nrange = " << kRanges[pick(0, 4)] << "\n";
  out << "at_deadline = " << (pick(0, 1) == 1 ? "true" : "false") << "\n";
  const int min_per_cycle = pick(0, 4);
  out << "[tasks]\nmin_per_cycle = " << min_per_cycle
      << "\nmax_per_cycle = " << min_per_cycle + pick(0, 8) << "\n";
  out << "laxity = " << pick(0, 5) << "\nexecution_time = " << pick(1, 5) << "\n";
  switch (pick(0, 2)) {
    case 0: out << "set = \"balanced\"\n"; break;
    case 1: out << "set = \"cpu_heavy\"\n"; break;
    default:
      // Fractional sizes exercise the floating-point bookkeeping.
      out << "set = [{id = \"a\", cpu = 12.5, mem = 7.25}, {id = \"b\", cpu = 33.3, mem = 0.1},"
             " {id = \"c\", cpu = 40, mem = 39.9}]\n";
      break;
  }
  return out.str();
}

struct LogLine {
  Time t = 0;
  std::string kind;
  TaskId task = 0;
  int robot = 0;
};

LogLine parse_line(const std::string& line) {
  // "t=3 start task=5 robot=2 prio=1"
  LogLine out;
  std::istringstream in(line);
  std::string time;
  std::string task;
  std::string robot;
  in >> time >> out.kind >> task >> robot;
  out.t = std::stoll(time.substr(2));
  out.task = std::stoull(task.substr(5));
  out.robot = std::stoi(robot.substr(6));
  return out;
}

const PreparedAllocator& local_plugin() {
  static const PreparedAllocator prepared = [] {
    AllocatorSpec spec;
    spec.name = "local";
    spec.plugin = "local";
    return prepare_allocator(spec);
  }();
  return prepared;
}

struct Run {
  AllocatorResult result;
  std::vector<std::string> log;
};

Run run_local(const Scenario& scenario, const Trace& trace) {
  Run run;
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  options.event_log = &run.log;
  run.result = simulate(scenario, trace, local_plugin(), scenario.seed, options);
  return run;
}

// Per task, what its log lines say.
struct TaskHistory {
  int arrivals = 0;
  Time arrived = -1;
  int starts = 0;
  Time started = -1;
  int postpones = 0;
  int completes = 0;
  Time completed = -1;
  int fails = 0;
  Time failed = -1;
  int after_end = 0;  // lines after its completion or failure
  int robot = -1;
};

// What the runs exercised, so that the properties are not vacuous.
struct Coverage {
  std::uint64_t completed = 0, failed = 0, pending = 0, postponed = 0, moved_cycles = 0;
};

// Checks every property on one scenario.
Coverage check_properties(const Scenario& scenario) {
  const Trace trace = generate_trace(scenario, scenario.seed);
  std::vector<Arrival> arrivals;  // task id = position in arrival order
  for (const auto& cycle : trace.arrivals) {
    arrivals.insert(arrivals.end(), cycle.begin(), cycle.end());
  }

  Run run;
  // Invariants (capacity, bookkeeping, one state per task, sorted queues)
  // are checked by the host after every cycle and throw on a breach.
  REQUIRE_NOTHROW(run = run_local(scenario, trace));
  const Summary& s = run.result.summary;

  // Conservation (model 8): every arrival ends in exactly one of completed,
  // failed, pending/running at the end.
  CHECK(s.arrived == arrivals.size());
  CHECK(s.arrived == s.completed + s.failed + s.pending_at_end);
  std::uint64_t window_completed = 0;
  std::uint64_t window_failed = 0;
  for (std::size_t p = 0; p < 3; ++p) {
    window_completed += s.window_completed[p];
    window_failed += s.window_failed[p];
  }
  CHECK(window_completed <= s.completed);
  CHECK(window_failed <= s.failed);

  // L-Bound never communicates, transfers or preempts (model 6.1), and only
  // asks for what the mechanics allow.
  CHECK(s.messages == 0);
  CHECK(s.transfers_succeeded == 0);
  CHECK(s.transfers_failed == 0);
  CHECK(s.own_wins == 0);
  CHECK(s.preemptions == 0);
  CHECK(s.invalid_actions == 0);
  CHECK(s.cpu_overhead == 0);
  CHECK(s.mem_overhead == 0);

  // Replay the log: per-task histories and per-robot used resources.
  std::map<TaskId, TaskHistory> tasks;
  const auto n_robots = scenario.robots.size();
  std::vector<double> cpu_used(n_robots, 0);
  std::vector<double> mem_used(n_robots, 0);
  std::vector<std::array<std::uint64_t, 3>> completed_at(static_cast<std::size_t>(scenario.cycles));
  std::vector<std::array<std::uint64_t, 3>> failed_at(static_cast<std::size_t>(scenario.cycles));
  std::vector<double> cpu_payload(static_cast<std::size_t>(scenario.cycles), 0);
  std::vector<double> mem_payload(static_cast<std::size_t>(scenario.cycles), 0);
  Time last_t = 0;
  const auto snapshot = [&](Time t) {
    // The state after the last line of cycle t is the state the sample phase
    // of t sees (the next cycle's completions are logged with t + 1).
    double cpu = 0;
    double mem = 0;
    for (std::size_t r = 0; r < n_robots; ++r) {
      cpu += 100.0 * cpu_used[r] / scenario.robots[r].cpu_capacity;
      mem += 100.0 * mem_used[r] / scenario.robots[r].mem_capacity;
    }
    cpu_payload[static_cast<std::size_t>(t)] = cpu / static_cast<double>(n_robots);
    mem_payload[static_cast<std::size_t>(t)] = mem / static_cast<double>(n_robots);
  };
  for (const std::string& text : run.log) {
    CAPTURE(text);
    const LogLine line = parse_line(text);
    REQUIRE(line.t >= last_t);  // the log is in time order
    while (last_t < line.t) {
      snapshot(last_t++);
    }
    REQUIRE(line.task < arrivals.size());
    const Arrival& a = arrivals[line.task];
    TaskHistory& h = tasks[line.task];
    const auto r = static_cast<std::size_t>(line.robot);
    REQUIRE(r < n_robots);
    if (h.completes + h.fails > 0) {
      ++h.after_end;
    }
    if (line.kind == "arrive") {
      ++h.arrivals;
      h.arrived = line.t;
      h.robot = line.robot;
      CHECK(line.robot == a.robot);
    } else if (line.kind == "start") {
      // Never starts twice (there is no preemption in between, see above).
      CHECK(h.starts == 0);
      ++h.starts;
      h.started = line.t;
      // Local runs tasks on their own robot.
      CHECK(line.robot == h.robot);
      cpu_used[r] += a.cpu;
      mem_used[r] += a.mem;
      // A robot never runs over capacity (model 2).
      CHECK(cpu_used[r] <= scenario.robots[r].cpu_capacity + 1e-9);
      CHECK(mem_used[r] <= scenario.robots[r].mem_capacity + 1e-9);
    } else if (line.kind == "postpone") {
      ++h.postpones;
      // Local postpones only what does not fit at that moment (model 6.1).
      const bool fits = cpu_used[r] + a.cpu <= scenario.robots[r].cpu_capacity &&
                        mem_used[r] + a.mem <= scenario.robots[r].mem_capacity;
      CHECK_FALSE(fits);
    } else if (line.kind == "complete") {
      ++h.completes;
      h.completed = line.t;
      cpu_used[r] -= a.cpu;
      mem_used[r] -= a.mem;
      ++completed_at[static_cast<std::size_t>(line.t)][static_cast<std::size_t>(a.priority - 1)];
    } else if (line.kind == "fail") {
      ++h.fails;
      h.failed = line.t;
      // Failing at the deadline also means it did not fit then.
      const bool fits = cpu_used[r] + a.cpu <= scenario.robots[r].cpu_capacity &&
                        mem_used[r] + a.mem <= scenario.robots[r].mem_capacity;
      CHECK_FALSE(fits);
      ++failed_at[static_cast<std::size_t>(line.t)][static_cast<std::size_t>(a.priority - 1)];
    } else {
      FAIL("unexpected event kind for local: " << line.kind);
    }
  }
  while (last_t < scenario.cycles) {
    snapshot(last_t++);
  }

  // Every task of the trace appears, and ends in exactly one outcome.
  CHECK(tasks.size() == arrivals.size());
  std::uint64_t pending = 0;
  const Time laxity = scenario.laxity;
  for (const auto& [id, h] : tasks) {
    CAPTURE(id);
    CHECK(h.arrivals == 1);
    CHECK(h.completes + h.fails <= 1);
    CHECK(h.after_end == 0);
    CHECK(h.starts <= 1);
    if (h.completes + h.fails == 0) {
      ++pending;
    }
    if (h.starts == 1) {
      // It starts within a .. a + L (model 4), after one postponement per
      // cycle waited (model 10: j = t - a at its decision), and runs its full
      // execution time.
      CHECK(h.started >= h.arrived);
      CHECK(h.started <= h.arrived + laxity);
      CHECK(h.postpones == h.started - h.arrived);
      CHECK(h.fails == 0);
      if (h.completes == 1) {
        CHECK(h.completed == h.started + arrivals[id].execution_time);
      } else {
        CHECK(h.started + arrivals[id].execution_time >= scenario.cycles);
      }
    } else if (h.fails == 1) {
      // Without preemption a task fails exactly at its deadline a + L.
      CHECK(h.failed == h.arrived + laxity);
      CHECK(h.postpones == laxity);
      CHECK(h.completes == 0);
    } else {
      // Still queued at the end: postponed in every cycle since it arrived,
      // and its deadline is not yet past.
      CHECK(h.completes == 0);
      CHECK(h.postpones == scenario.cycles - h.arrived);
      CHECK(h.arrived + laxity >= scenario.cycles);
    }
  }
  CHECK(pending == s.pending_at_end);

  // Per-cycle records agree with the log, and loads are percentages.
  const auto& records = run.result.cycles;
  REQUIRE(records.size() == static_cast<std::size_t>(scenario.cycles));
  std::uint64_t arrived_sum = 0;
  std::array<std::uint64_t, 3> window_c{};
  std::array<std::uint64_t, 3> window_f{};
  for (std::size_t t = 0; t < records.size(); ++t) {
    CAPTURE(t);
    const CycleRecord& rec = records[t];
    CHECK(rec.cycle == static_cast<Time>(t));
    CHECK(rec.arrived == trace.arrivals[t].size());
    arrived_sum += rec.arrived;
    CHECK(rec.completed == completed_at[t]);
    CHECK(rec.failed == failed_at[t]);
    for (const double load : {rec.cpu_payload, rec.mem_payload}) {
      CHECK(load >= 0.0);
      CHECK(load <= 100.0 + 1e-9);
    }
    CHECK(rec.cpu_overhead == 0);
    CHECK(rec.mem_overhead == 0);
    CHECK(rec.cpu_payload == doctest::Approx(cpu_payload[t]));
    CHECK(rec.mem_payload == doctest::Approx(mem_payload[t]));
    CHECK(rec.messages == 0);
    CHECK(rec.reserved == 0);
    if (static_cast<Time>(t) >= scenario.warmup) {
      for (std::size_t p = 0; p < 3; ++p) {
        window_c[p] += completed_at[t][p];
        window_f[p] += failed_at[t][p];
      }
    }
  }
  CHECK(arrived_sum == s.arrived);
  // The window counts the events of cycles [warmup, T) (model 10).
  CHECK(s.window_completed == window_c);
  CHECK(s.window_failed == window_f);
  CHECK(s.cpu_payload >= 0.0);
  CHECK(s.cpu_payload <= 100.0);
  CHECK(s.mem_payload >= 0.0);
  CHECK(s.mem_payload <= 100.0);
  const auto& last = records.back();
  CHECK(last.queued + last.reserved + last.running == s.pending_at_end);

  Coverage coverage;
  coverage.completed = s.completed;
  coverage.failed = s.failed;
  coverage.pending = s.pending_at_end;
  for (const auto& [id, h] : tasks) {
    coverage.postponed += static_cast<std::uint64_t>(h.postpones);
  }
  for (const auto& moves : trace.moves) {
    coverage.moved_cycles += moves.empty() ? 0 : 1;
  }
  return coverage;
}

}  // namespace

TEST_CASE("properties: laws of the model hold for random small scenarios under local") {
  std::mt19937_64 gen(20240611);
  Coverage total;
  for (int i = 0; i < kScenarios; ++i) {
    const std::string text = random_scenario(gen);
    CAPTURE(i);
    CAPTURE(text);
    const Scenario scenario = test::scenario_from(text);
    const Coverage c = check_properties(scenario);
    total.completed += c.completed;
    total.failed += c.failed;
    total.pending += c.pending;
    total.postponed += c.postponed;
    total.moved_cycles += c.moved_cycles;
  }
  // The random scenarios reach every outcome, so no law above held vacuously.
  CHECK(total.completed > 1000);
  CHECK(total.failed > 100);
  CHECK(total.pending > 100);
  CHECK(total.postponed > 1000);
  CHECK(total.moved_cycles > 100);
}

TEST_CASE("properties: the same scenario and seed give the identical run") {
  // Model 7: same scenario + same seed => identical outputs.
  std::mt19937_64 gen(777);
  for (int i = 0; i < 10; ++i) {
    const std::string text = random_scenario(gen);
    CAPTURE(text);
    const Scenario scenario = test::scenario_from(text);
    const Trace trace = generate_trace(scenario, scenario.seed);
    const Run a = run_local(scenario, trace);
    const Run b = run_local(scenario, trace);
    CHECK(a.log == b.log);
    CHECK(a.result.summary.completed == b.result.summary.completed);
    CHECK(a.result.summary.failed == b.result.summary.failed);
    CHECK(a.result.summary.cpu_payload == b.result.summary.cpu_payload);
  }
}

TEST_CASE("properties: a run without per-cycle records has the same summary, bit for bit") {
  // The summary's window is summed as the cycles close (Metrics), not from
  // the kept records: a sweep keeps none (RunOptions::keep_cycles).
  std::mt19937_64 gen(4242);
  for (int i = 0; i < 20; ++i) {
    const std::string text = random_scenario(gen);
    CAPTURE(text);
    const Scenario scenario = test::scenario_from(text);
    const Trace trace = generate_trace(scenario, scenario.seed);
    RunOptions options;
    options.check_invariants = true;
    options.timing = false;
    const AllocatorResult kept = simulate(scenario, trace, local_plugin(), scenario.seed, options);
    options.keep_cycles = false;
    const AllocatorResult not_kept =
        simulate(scenario, trace, local_plugin(), scenario.seed, options);
    CHECK(kept.cycles.size() == static_cast<std::size_t>(scenario.cycles));
    CHECK(not_kept.cycles.empty());
    const std::vector<double> a = metric_values(kept.summary);
    const std::vector<double> b = metric_values(not_kept.summary);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
    CHECK(kept.summary.decision_calls == not_kept.summary.decision_calls);
  }
}

TEST_CASE("properties: a saturated baseline-sized run keeps the laws") {
  // One larger run near the published load (7 robots, 2..12 tasks per
  // cycle), where queues, postponements and failures are all common.
  const Scenario scenario = test::scenario_from("cycles = 120\nwarmup = 30\nseed = 5\n");
  check_properties(scenario);
  const Trace trace = generate_trace(scenario, scenario.seed);
  const Run run = run_local(scenario, trace);
  // The scenario is busy enough for every outcome to happen.
  CHECK(run.result.summary.completed > 0);
  CHECK(run.result.summary.pending_at_end > 0);
}
