// Properties every in-tree allocator keeps, over ~100 random small
// scenarios: conservation of tasks (model 8), transfers only within range
// (model 3), a task never running twice at once, preemption only in favour
// of strictly higher priority (model 5.4), and the allocators' own promises
// (local and central never send a message, auction never preempts).
#include <doctest/doctest.h>

#include <cstdint>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support.hpp"

using namespace mrta;

namespace {

// One line of the event log, "t=3 start task=5 robot=2 prio=1" or
// "t=3 transfer task=5 from=0 robot=2 prio=1".
struct Event {
  std::int64_t t = -1;
  std::string what;
  std::uint64_t task = 0;
  int from = -1;
  int robot = -1;
  int prio = 0;
};

Event parse(const std::string& line) {
  Event e;
  std::istringstream in(line);
  std::string token;
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq == std::string::npos) {
      e.what = token;
      continue;
    }
    const std::string key = token.substr(0, eq);
    const std::string value = token.substr(eq + 1);
    if (key == "t") {
      e.t = std::stoll(value);
    } else if (key == "task") {
      e.task = std::stoull(value);
    } else if (key == "from") {
      e.from = std::stoi(value);
    } else if (key == "robot") {
      e.robot = std::stoi(value);
    } else if (key == "prio") {
      e.prio = std::stoi(value);
    }
  }
  return e;
}

struct Case {
  std::string toml;
  bool range_all = false;
};

Case random_case(std::mt19937_64& rng, int index) {
  const auto pick = [&rng](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };
  Case c;
  c.range_all = pick(0, 3) == 0;
  const int min_per_cycle = pick(0, 4);
  std::ostringstream toml;
  toml << "seed = " << (index + 1) << "\n"
       << "cycles = 40\nwarmup = 0\n"
       << "robots = " << pick(2, 5) << "\n"
       << "allocators = [\"local\"]\n"
       << "[areas]\ncount = " << pick(1, 3) << "\nmove_period = " << pick(0, 6) << "\n"
       << "[transfer]\nrange = \"" << (c.range_all ? "all" : "area") << "\"\n"
       << "at_deadline = " << (pick(0, 1) == 1 ? "true" : "false") << "\n"
       << "[tasks]\nset = \"" << (pick(0, 1) == 1 ? "balanced" : "cpu_heavy") << "\"\n"
       << "min_per_cycle = " << min_per_cycle << "\n"
       << "max_per_cycle = " << min_per_cycle + pick(0, 10) << "\n"
       << "execution_time = " << pick(1, 5) << "\n"
       << "laxity = " << pick(0, 4) << "\n";
  c.toml = toml.str();
  return c;
}

// Area of `robot` during the decide phase of cycle t (moves come first).
int area_at(const Scenario& scenario, const Trace& trace, std::int64_t t, int robot) {
  int area = scenario.start_area;
  for (std::int64_t s = 0; s <= t; ++s) {
    const auto& moves = trace.moves[static_cast<std::size_t>(s)];
    if (!moves.empty()) {
      area = moves[static_cast<std::size_t>(robot)];
    }
  }
  return area;
}

void check_run(const Scenario& scenario, const Trace& trace, bool range_all,
               const std::string& allocator, const test::Outcome& outcome) {
  const Summary& s = outcome.result.summary;
  std::uint64_t trace_arrivals = 0;
  for (const auto& cycle : trace.arrivals) {
    trace_arrivals += cycle.size();
  }
  // Conservation (model 8).
  CHECK(s.arrived == trace_arrivals);
  CHECK(s.completed + s.failed + s.pending_at_end == s.arrived);
  // The allocator never asked for something the host refused.
  CHECK(s.invalid_actions == 0);

  std::vector<Event> events;
  events.reserve(outcome.log.size());
  for (const std::string& line : outcome.log) {
    events.push_back(parse(line));
  }

  enum class State { Queued, Reserved, Running, Done };
  std::map<std::uint64_t, State> state;
  std::map<std::uint64_t, int> transfers;
  std::uint64_t completed = 0, failed = 0, preempted = 0, moved = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    CAPTURE(outcome.log[i]);
    if (e.what == "arrive") {
      CHECK(state.count(e.task) == 0);
      state[e.task] = State::Queued;
      continue;
    }
    REQUIRE(state.count(e.task) == 1);
    State& st = state[e.task];
    if (e.what == "start") {
      // Never twice at once: it starts only from the queue or a reservation.
      CHECK((st == State::Queued || st == State::Reserved));
      st = State::Running;
    } else if (e.what == "complete") {
      CHECK(st == State::Running);
      st = State::Done;
      ++completed;
    } else if (e.what == "preempt") {
      CHECK(st == State::Running);
      st = State::Queued;
      ++preempted;
      // The eviction is for a strictly higher-priority task that starts
      // (or is reserved) on the same robot right after the evictions.
      std::size_t j = i + 1;
      while (j < events.size() && events[j].t == e.t &&
             (events[j].what == "preempt" || events[j].what == "fail")) {
        ++j;
      }
      REQUIRE(j < events.size());
      const Event& cause = events[j];
      CHECK(cause.t == e.t);
      CHECK((cause.what == "start" || cause.what == "transfer"));
      CHECK(cause.robot == e.robot);
      CHECK(cause.prio < e.prio);
    } else if (e.what == "transfer") {
      CHECK(st == State::Queued);
      st = State::Reserved;
      ++moved;
      CHECK(++transfers[e.task] == 1);  // never transferred twice
      CHECK(e.from != e.robot);
      if (!range_all) {
        CHECK(area_at(scenario, trace, e.t, e.from) == area_at(scenario, trace, e.t, e.robot));
      }
    } else if (e.what == "fail") {
      CHECK(st == State::Queued);
      st = State::Done;
      ++failed;
    } else if (e.what == "postpone") {
      CHECK(st == State::Queued);
    } else {
      FAIL("unknown event kind: " << e.what);
    }
  }
  CHECK(completed == s.completed);
  CHECK(failed == s.failed);
  CHECK(moved == s.transfers_succeeded);
  CHECK(preempted == s.preemptions);
  std::uint64_t open = 0;
  for (const auto& [id, st] : state) {
    open += st == State::Done ? 0 : 1;
  }
  CHECK(open == s.pending_at_end);

  if (allocator == "local") {
    CHECK(s.messages == 0);
    CHECK(s.transfers_succeeded + s.transfers_failed == 0);
    CHECK(s.preemptions == 0);
  } else if (allocator == "central") {
    CHECK(s.messages == 0);
    CHECK(s.transfers_succeeded + s.transfers_failed == 0);
    CHECK(s.cpu_overhead == 0.0);
  } else if (allocator == "auction") {
    CHECK(s.preemptions == 0);
    CHECK(s.own_wins == 0);
  }
  if (allocator == "auction" || allocator == "pauction") {
    // Every auction is one broadcast plus its answers, and every success
    // adds an award: at least one message per transfer request.
    CHECK(s.messages >= 2 * s.transfers_succeeded + s.transfers_failed);
  }
}

}  // namespace

TEST_CASE("allocator properties over random small scenarios") {
  std::mt19937_64 rng(20240601);
  const std::vector<std::string> allocators = {"local", "auction", "pauction", "central"};
  std::map<std::string, std::uint64_t> transfers, preemptions, own_wins;
  for (int index = 0; index < 100; ++index) {
    const Case c = random_case(rng, index);
    CAPTURE(c.toml);
    const Scenario scenario = test::scenario_from(c.toml);
    const Trace trace = generate_trace(scenario, scenario.seed);
    for (const std::string& allocator : allocators) {
      CAPTURE(allocator);
      const auto outcome = test::run_allocator(scenario, trace, allocator);
      check_run(scenario, trace, c.range_all, allocator, outcome);
      transfers[allocator] += outcome.result.summary.transfers_succeeded;
      preemptions[allocator] += outcome.result.summary.preemptions;
      own_wins[allocator] += outcome.result.summary.own_wins;
    }
  }
  // The scenarios are busy enough to exercise every mechanism.
  CHECK(transfers["auction"] > 0);
  CHECK(transfers["pauction"] > 0);
  CHECK(preemptions["pauction"] > 0);
  CHECK(own_wins["pauction"] > 0);
  CHECK(preemptions["central"] > 0);
}
