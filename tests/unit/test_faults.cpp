// Robot failures and lossy messages (docs/model.md "Robot failures" and
// "Lossy messages"): the scenario keys, the fault clock, the world's
// mechanics with hand-worked outcomes, lost and late messages of an auction
// through simulate(), and the laws of the model over random scenarios with
// both on.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "faults.hpp"
#include "kernel.hpp"
#include "random.hpp"
#include "support.hpp"
#include "world.hpp"
#include "world_bench.hpp"

using namespace mrta;

namespace {

std::string error_of(const std::string& text) {
  try {
    test::scenario_from(text);
  } catch (const ScenarioError& error) {
    return error.what();
  }
  return "";
}

// A kernel and a world, with bodies run as events at (time, phase) after
// everything due before them, invariants checked after each.
struct Bench : test::WorldBench {
  explicit Bench(const std::string& toml) : WorldBench(toml) { world->add_observer(&log); }
  struct Log final : WorldObserver {
    void on_complete(const Task& t) override { completed.insert(t.id); }
    void on_fail(const Task& t) override { (t.lost ? lost : failed).insert(t.id); }
    void on_return(const Task& t, int from) override { returned[t.id] = from; }
    std::set<TaskId> completed, failed, lost;
    std::map<TaskId, int> returned;
  };
  Log log;
};

// Two robots of 100/100 in one area, laxity 3.
const char* kTwoRobots = R"(
cycles = 50
warmup = 0
robots = 2
[areas]
count = 1
move_period = 0
[tasks]
laxity = 3
)";

}  // namespace

// ------------------------------------------------------------ scenario keys --

TEST_CASE("faults: the [faults] and [messages] keys, their defaults and their errors") {
  const Scenario plain = test::scenario_from("robots = 3\n");
  CHECK_FALSE(plain.faults.enabled());
  CHECK_FALSE(plain.messages.enabled());
  CHECK(active_extensions(plain) == 0);

  const Scenario s = test::scenario_from(
      "robots = 3\n[faults]\nmtbf = [100, 0, 50]\nmttr = 4\ntime_to_failure = \"fixed\"\n"
      "running = \"return\"\nqueue = \"lost\"\n[messages]\nloss = 0.25\ndelay_probability = 0.5\n"
      "delay = 3\n");
  CHECK(s.faults.mtbf == std::vector<double>{100, 0, 50});
  CHECK(s.faults.mttr == std::vector<double>{4, 4, 4});
  CHECK(s.faults.time_to_failure == FaultSpec::Times::Fixed);
  CHECK(s.faults.time_to_repair == FaultSpec::Times::Exponential);
  CHECK(s.faults.running == FaultSpec::Running::Return);
  CHECK(s.faults.queue == FaultSpec::Queue::Lost);
  CHECK(s.messages.loss == 0.25);
  CHECK(s.messages.delay_probability == 0.5);
  CHECK(s.messages.delay == 3);
  CHECK(active_extensions(s) == (kExtensionFaults | kExtensionMessages));
  // A table without mtbf (or with every robot at 0) turns nothing on.
  CHECK(active_extensions(test::scenario_from("[faults]\nmttr = 5\n")) == 0);
  CHECK(active_extensions(test::scenario_from("robots = 2\n[faults]\nmtbf = [0, 0]\n")) == 0);
  CHECK(test::scenario_from("[faults]\nmtbf = 10\n").faults.mttr == std::vector<double>(7, 20.0));

  CHECK(error_of("[faults]\nmtbf = -1\n") == "test.toml:2:8: faults.mtbf: -1 must be >= 0");
  CHECK(error_of("robots = 2\n[faults]\nmtbf = [1, 2, 3]\n") ==
        "test.toml:3:8: faults.mtbf: has 3 entries but robots.count is 2");
  CHECK(error_of("[faults]\nmtbf = 5\nmttr = 0\n") == "test.toml:3:8: faults.mttr: 0 must be > 0");
  CHECK(error_of("[faults]\nrunning = \"restart\"\n") ==
        "test.toml:2:11: faults.running: 'restart' is not \"fail\" or \"return\"");
  CHECK(error_of("[faults]\nqueue = 1\n") ==
        "test.toml:2:9: faults.queue: expected a string, got an integer");
  CHECK(error_of("[faults]\nmtfb = 5\n") == "test.toml:2:8: faults.mtfb: unknown key");
  CHECK(error_of("[messages]\nloss = 1.5\n") ==
        "test.toml:2:8: messages.loss: 1.5 is not a probability (0..1)");
  CHECK(error_of("[messages]\nloss = 0.6\ndelay_probability = 0.6\n") ==
        "test.toml:3:21: messages.delay_probability: messages.loss + "
        "messages.delay_probability is 1.2, above 1");
  CHECK(error_of("[messages]\ndelay = 0\n") ==
        "test.toml:2:9: messages.delay: 0 is out of range (must be 1..1048576)");
}

TEST_CASE("faults: check_scenario refuses a changed Scenario with bad fault keys") {
  Scenario s = test::scenario_from("robots = 2\n[faults]\nmtbf = 10\n");
  s.faults.mttr = {1.0};
  CHECK_THROWS_WITH_AS(check_scenario(s),
                       doctest::Contains("faults.mttr: has 1 entries but robots.count is 2"),
                       ScenarioError);
  s.faults.mttr = {1.0, NAN};
  CHECK_THROWS_WITH_AS(check_scenario(s), doctest::Contains("faults.mttr[1]"), ScenarioError);
  Scenario m = test::scenario_from("");
  m.messages.loss = -0.1;
  CHECK_THROWS_WITH_AS(check_scenario(m), doctest::Contains("messages.loss"), ScenarioError);
}

// ---------------------------------------------------------------- the clock --

TEST_CASE("faults: fixed times fail and repair each robot on a period of its own") {
  const Scenario s = test::scenario_from(
      "robots = 3\n[faults]\nmtbf = [10, 0, 4.5]\nmttr = [3, 1, 2]\n"
      "time_to_failure = \"fixed\"\ntime_to_repair = \"fixed\"\n");
  FaultClock clock(s.faults, 1);
  std::vector<std::string> seen;
  for (Time t = 0; t <= 30; ++t) {
    while (clock.due(t)) {
      const auto change = clock.take(t);
      seen.push_back(std::to_string(t) + (change.fails ? " fail " : " repair ") +
                     std::to_string(change.robot));
    }
  }
  // Robot 0: up 10, down 3, ...; robot 2: up ceil(4.5) = 5, down 2; robot 1
  // never fails. The same cycle lists robots in id order.
  CHECK(seen == std::vector<std::string>{"5 fail 2", "7 repair 2", "10 fail 0", "12 fail 2",
                                         "13 repair 0", "14 repair 2", "19 fail 2", "21 repair 2",
                                         "23 fail 0", "26 repair 0", "26 fail 2", "28 repair 2"});
  CHECK(FaultClock::cycles_of(0.2) == 1);
  CHECK(FaultClock::cycles_of(3.0) == 3);
  CHECK(FaultClock::cycles_of(3.0000001) == 4);
  CHECK(FaultClock::cycles_of(1e300) == Time{1} << 62);
}

TEST_CASE("faults: exponential times have the mean asked for, per robot, from the seed alone") {
  const Scenario s = test::scenario_from("robots = 2\n[faults]\nmtbf = 40\nmttr = 10\n");
  const auto sample = [&](std::uint64_t seed) {
    FaultClock clock(s.faults, seed);
    std::vector<std::pair<Time, int>> changes;
    for (Time t = 0; t < 400000; ++t) {
      while (clock.due(t)) {
        const auto change = clock.take(t);
        changes.emplace_back(t, change.robot * 2 + (change.fails ? 0 : 1));
      }
    }
    return changes;
  };
  const auto a = sample(7);
  CHECK(a == sample(7));
  CHECK(a != sample(8));
  // Mean up and down times of robot 0: ceil of an exponential of mean m has
  // mean 1 / (1 - exp(-1 / m)), about m + 0.5.
  double up = 0, down = 0;
  std::size_t ups = 0, downs = 0;
  Time last = 0;
  for (const auto& [t, what] : a) {
    if (what / 2 != 0) {
      continue;
    }
    if (what % 2 == 0) {
      up += static_cast<double>(t - last);
      ++ups;
    } else {
      down += static_cast<double>(t - last);
      ++downs;
    }
    last = t;
  }
  REQUIRE(ups > 5000);
  CHECK(up / static_cast<double>(ups) ==
        doctest::Approx(1 / (1 - std::exp(-1.0 / 40))).epsilon(0.03));
  CHECK(down / static_cast<double>(downs) ==
        doctest::Approx(1 / (1 - std::exp(-1.0 / 10))).epsilon(0.03));
}

// --------------------------------------------------------------- the world --

TEST_CASE("faults: a failure mid-task loses the task and frees the robot (running = fail)") {
  Bench b(kTwoRobots);
  const TaskId id = b.arrive(0, test::task(0, 30, 20, 2, 4));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(id, 0, false) == MRTA_OK); });
  const std::size_t pending = b.kernel.pending();  // its completion at t = 4
  b.at(2, kMove, [&] {
    b.world->fail_robot(0);
    CHECK_FALSE(b.world->is_up(0));
    CHECK(b.world->robots_up() == 1);
    CHECK(b.world->robot(0).cpu_running == 0);
    CHECK(b.world->robot(0).running.empty());
    CHECK(b.world->robots_in_area(0) == std::vector<int>{1});
    CHECK(b.world->robots_in_range(1).empty());
  });
  CHECK(b.kernel.pending() == pending - 1);  // the completion is cancelled
  CHECK(b.log.lost == std::set<TaskId>{id});
  CHECK(b.log.completed.empty());
  CHECK(b.world->counts().failed == 1);
  CHECK(b.world->counts().running == 0);
  // Nothing can be transferred to a failed robot.
  const TaskId other = b.arrive(3, test::task(1, 10, 10, 1, 2));
  b.at(3, kDecide, [&] {
    CHECK(b.world->can_reserve(other, 0, false) == MRTA_E_OUT_OF_RANGE);
    CHECK(b.world->reserve(other, 0, false) == MRTA_E_OUT_OF_RANGE);
  });
  // Repaired: back in its area, empty, and reachable again.
  b.at(5, kMove, [&] {
    b.world->repair_robot(0);
    CHECK(b.world->robots_in_area(0) == std::vector<int>{0, 1});
    CHECK(b.world->robots_in_range(1) == std::vector<int>{0});
  });
}

TEST_CASE("faults: running = return sends running and incoming tasks back to their origin") {
  Bench b(std::string(kTwoRobots) + "[faults]\nmtbf = 1\nrunning = \"return\"\n");
  b.world->set_failure_policy({true, true});
  // Task a arrives at robot 1 and runs there; task t arrives at robot 0 and
  // is transferred to robot 1 (reserved, landing at t = 1).
  const TaskId a = b.arrive(0, test::task(1, 20, 20, 3, 5));
  const TaskId t = b.arrive(0, test::task(0, 30, 30, 1, 2));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(a, 1, false) == MRTA_OK);
    REQUIRE(b.world->reserve(t, 1, false) == MRTA_OK);
  });
  // Robot 1 fails before the landing (the move phase of t = 0 is past, so at
  // the end of cycle 0, as an event in its sample phase).
  b.at(0, kSample, [&] { b.world->fail_robot(1); });
  // t goes back to robot 0 (its origin), restarts, keeps its deadline 3 and
  // its transferred mark; a's origin is robot 1 itself, whose queue is held.
  CHECK(b.log.returned == std::map<TaskId, int>{{a, 1}, {t, 1}});
  CHECK(b.world->task(t).state == TaskState::Queued);
  CHECK(b.world->task(t).robot == 0);
  CHECK(b.world->task(t).deadline == 3);
  CHECK(b.world->task(t).transferred);
  CHECK(b.world->robot(0).queue == std::vector<TaskId>{t});
  CHECK(b.world->task(a).robot == 1);
  CHECK(b.world->robot(1).queue == std::vector<TaskId>{a});
  CHECK(b.world->robot(1).cpu_reserved == 0);
  CHECK(b.log.lost.empty());
  // No landing happens at t = 1: the event was cancelled.
  b.at(1, kDecide, [&] {
    CHECK(b.world->task(t).state == TaskState::Queued);
    CHECK(b.world->run(t, 0, false) == MRTA_OK);
  });
  b.at(3, kLand, [&] { CHECK(b.log.completed == std::set<TaskId>{t}); });
}

TEST_CASE("faults: queue = lost loses the queue and what arrives while down, held keeps it") {
  SUBCASE("lost") {
    Bench b(kTwoRobots);
    b.world->set_failure_policy({false, false});
    const TaskId q = b.arrive(0, test::task(0, 10, 10, 2, 2));
    b.at(0, kSample, [&] {});
    b.at(1, kMove, [&] { b.world->fail_robot(0); });
    CHECK(b.log.lost == std::set<TaskId>{q});
    const TaskId late = b.arrive(1, test::task(0, 10, 10, 1, 2));
    CHECK(b.log.lost == std::set<TaskId>{q, late});
    CHECK(b.world->counts().arrived == 2);
    CHECK(b.world->counts().failed == 2);
  }
  SUBCASE("held: postponed each cycle while down, failing at its deadline, not lost") {
    Bench b(kTwoRobots);
    const TaskId q = b.arrive(0, test::task(0, 10, 10, 2, 2));
    b.at(0, kSample, [&] {});
    b.at(1, kMove, [&] { b.world->fail_robot(0); });
    for (Time t = 1; t <= 3; ++t) {
      b.at(t, kDecide, [&] { b.world->postpone_undecided(); });
    }
    CHECK(b.log.failed == std::set<TaskId>{q});  // j = L = 3 at t = 3
    CHECK(b.log.lost.empty());
  }
}

TEST_CASE("faults: a failed robot keeps following the area moves and rejoins where it is") {
  Bench b("cycles = 20\nwarmup = 0\nrobots = 2\n[areas]\ncount = 2\nmove_period = 0\n");
  b.at(1, kMove, [&] {
    b.world->fail_robot(1);
    b.world->move(1, 1);
    CHECK(b.world->robot(1).area == 1);
    CHECK(b.world->robots_in_area(1).empty());
    CHECK(b.world->robots_in_area(0) == std::vector<int>{0});
  });
  b.at(2, kMove, [&] {
    b.world->repair_robot(1);
    CHECK(b.world->robots_in_area(1) == std::vector<int>{1});
  });
}

// ----------------------------------------------------- messages, simulated --

namespace {

// The seed whose message stream starts with the given deliveries, each
// drawn as the host draws it: lost below p, late below p + q, else on time.
std::uint64_t seed_with(const std::vector<char>& wanted, double p, double q) {
  for (std::uint64_t seed = 1;; ++seed) {
    Random stream(derive_seed(seed, "messages"));
    bool match = true;
    for (const char w : wanted) {
      const double u = stream.unit();
      const char got = u < p ? 'x' : u < p + q ? 'l' : 'o';
      match = match && got == w;
    }
    if (match) {
      return seed;
    }
  }
}

// Robot 0 is too small for the task, robot 1 takes it: one auction.
Scenario auction_pair(std::uint64_t seed, double loss, double late, int delay) {
  std::ostringstream toml;
  toml << "seed = " << seed << "\ncycles = 8\nwarmup = 0\n"
       << "[robots]\ncount = 2\ncpu = [10, 100]\nmem = [10, 100]\n"
       << "[areas]\ncount = 1\nmove_period = 0\n[tasks]\nlaxity = 0\n"
       << "[messages]\nloss = " << loss << "\ndelay_probability = " << late << "\ndelay = " << delay
       << "\n";
  return test::scenario_from(toml.str());
}

}  // namespace

TEST_CASE("messages: a lost award leaves the task with the auctioneer, nothing reserved") {
  // Offer on time, bid on time, award lost.
  const std::uint64_t seed = seed_with({'o', 'o', 'x'}, 0.5, 0.0);
  const Scenario s = auction_pair(seed, 0.5, 0.0, 1);
  Trace trace = test::empty_trace(s);
  trace.arrivals[0].push_back(test::task(0, 30, 30, 1, 2));
  const auto out = test::run_allocator(s, trace, "auction");
  const Summary& m = out.result.summary;
  CHECK(out.logged("t=0 postpone task=0 robot=0 prio=1") == false);  // laxity 0: it fails
  CHECK(out.logged("t=0 fail task=0 robot=0 prio=1"));
  CHECK(out.count("transfer") == 0);
  CHECK(m.transfers_succeeded == 0);
  CHECK(m.transfers_failed == 1);
  CHECK(m.messages == 3);
  CHECK(m.messages_delivered == 2);
  CHECK(m.messages_late == 0);
  CHECK(m.cpu_overhead == 0.0);
}

TEST_CASE("messages: a late award lands `delay` cycles later, its reservation held") {
  const std::uint64_t seed = seed_with({'o', 'o', 'l'}, 0.0, 0.5);
  const Scenario s = auction_pair(seed, 0.0, 0.5, 2);
  Trace trace = test::empty_trace(s);
  trace.arrivals[0].push_back(test::task(0, 30, 30, 1, 2));
  const auto out = test::run_allocator(s, trace, "auction");
  CHECK(out.logged("t=0 transfer task=0 from=0 robot=1 prio=1"));
  // Landing at 1 + 2 = 3, not 1; completing at 3 + 2 = 5.
  CHECK(out.logged("t=3 start task=0 robot=1 prio=1"));
  CHECK(out.logged("t=5 complete task=0 robot=1 prio=1"));
  const auto& cycles = out.result.cycles;
  for (std::size_t t = 0; t < 3; ++t) {
    CHECK(cycles[t].reserved == 1);
    CHECK(cycles[t].cpu_overhead == doctest::Approx(100.0 * 30 / 100 / 2));
  }
  CHECK(cycles[3].reserved == 0);
  CHECK(out.result.summary.messages_late == 1);
  CHECK(out.result.summary.messages_delivered == 3);
}

TEST_CASE("messages: a lost offer or a lost bid reaches no auction") {
  SUBCASE("offer lost: no answer, the transfer failed") {
    const std::uint64_t seed = seed_with({'x'}, 0.5, 0.0);
    const Scenario s = auction_pair(seed, 0.5, 0.0, 1);
    Trace trace = test::empty_trace(s);
    trace.arrivals[0].push_back(test::task(0, 30, 30, 1, 2));
    const auto out = test::run_allocator(s, trace, "auction");
    CHECK(out.result.summary.messages == 1);
    CHECK(out.result.summary.messages_delivered == 0);
    CHECK(out.result.summary.transfers_failed == 1);
  }
  SUBCASE("bid late: the offer ends without a bid") {
    const std::uint64_t seed = seed_with({'o', 'l'}, 0.0, 0.5);
    const Scenario s = auction_pair(seed, 0.0, 0.5, 1);
    Trace trace = test::empty_trace(s);
    trace.arrivals[0].push_back(test::task(0, 30, 30, 1, 2));
    const auto out = test::run_allocator(s, trace, "auction");
    CHECK(out.result.summary.messages == 2);
    CHECK(out.result.summary.messages_delivered == 2);
    CHECK(out.result.summary.messages_late == 1);
    CHECK(out.result.summary.transfers_failed == 1);
    CHECK(out.count("transfer") == 0);
  }
}

// ------------------------------------------------------------- properties --

namespace {

struct Line {
  Time t = -1;
  std::string what;
  TaskId task = 0;
  int robot = -1;
  int from = -1;
};

Line parse(const std::string& text) {
  Line l;
  std::istringstream in(text);
  std::string token;
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq == std::string::npos) {
      l.what = token;
      continue;
    }
    const std::string key = token.substr(0, eq);
    const std::string value = token.substr(eq + 1);
    if (key == "t") {
      l.t = std::stoll(value);
    } else if (key == "task") {
      l.task = std::stoull(value);
    } else if (key == "robot") {
      l.robot = std::stoi(value);
    } else if (key == "from") {
      l.from = std::stoi(value);
    }
  }
  return l;
}

// Failures and lossy messages over areas, over moving robots (mobility,
// hold_range or not) or over a fleet with GPUs: the extensions together.
std::string random_faulty_scenario(std::mt19937_64& gen, int index) {
  const auto pick = [&gen](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(gen);
  };
  const int robots = pick(2, 6);
  const int world = pick(0, 2);  // 0: areas, 1: mobility, 2: areas and GPUs
  std::ostringstream out;
  out << "seed = " << index + 1 << "\ncycles = 60\nwarmup = 0\n";
  if (world == 2) {
    out << "[robots]\ncount = " << robots << "\ngpu = [";
    for (int r = 0; r < robots; ++r) {
      out << (r == 0 ? "" : ", ") << (r % 2 == 0 ? 100 : 0);
    }
    out << "]\n";
  } else {
    out << "robots = " << robots << "\n";
  }
  if (world == 1) {
    out << "[mobility]\nenabled = true\nwidth = 60\nheight = 60\nspeed = [1, 8]\npause = "
        << pick(0, 3)
        << "\narea_grid = [2, 1]\nhold_range = " << (pick(0, 1) == 1 ? "true" : "false")
        << "\n[transfer]\nrange = " << pick(10, 40) << "\n";
  } else {
    out << "[areas]\ncount = " << pick(1, 3) << "\nmove_period = " << pick(0, 5) << "\n"
        << "[transfer]\nrange = \"" << (pick(0, 1) == 1 ? "all" : "area") << "\"\n";
  }
  out << "[tasks]\nmin_per_cycle = 1\nmax_per_cycle = " << pick(2, 12)
      << "\nlaxity = " << pick(0, 4) << "\nexecution_time = " << pick(1, 5) << "\n";
  if (world == 2) {
    out << "set = [{id = \"v\", cpu = 20, mem = 15, gpu = 30, gpu_mem = 25, gpu_speedup = 4},"
           " {id = \"d\", cpu = 10, mem = 20, gpu = 40, gpu_mem = 40, gpu_only = true},"
           " {id = \"c\", cpu = 30, mem = 20}]\n";
  }
  out << "[faults]\nmtbf = " << pick(3, 30) << "\nmttr = " << pick(1, 8) << "\ntime_to_failure = \""
      << (pick(0, 1) == 1 ? "fixed" : "exponential") << "\""
      << "\nrunning = \"" << (pick(0, 1) == 1 ? "return" : "fail") << "\""
      << "\nqueue = \"" << (pick(0, 1) == 1 ? "lost" : "held") << "\"\n"
      << "[messages]\nloss = " << pick(0, 4) * 0.1 << "\ndelay_probability = " << pick(0, 3) * 0.1
      << "\ndelay = " << pick(1, 3) << "\n";
  return out.str();
}

}  // namespace

TEST_CASE("faults: the laws hold with failures and lossy messages, for every allocator") {
  std::mt19937_64 gen(20261222);
  std::map<std::string, std::uint64_t> lost, returned, late;
  for (int index = 0; index < 90; ++index) {
    const std::string toml = random_faulty_scenario(gen, index);
    CAPTURE(toml);
    const Scenario scenario = test::scenario_from(toml);
    const Trace trace = generate_trace(scenario, scenario.seed);
    for (const std::string allocator : {"local", "auction", "pauction", "central", "dqn"}) {
      CAPTURE(allocator);
      const auto out = test::run_allocator(scenario, trace, allocator);  // invariants each cycle
      const Summary& s = out.result.summary;
      CHECK(s.completed + s.failed + s.pending_at_end == s.arrived);
      CHECK(s.lost <= s.failed);
      CHECK(s.messages_delivered <= s.messages);
      CHECK(s.messages_late <= s.messages_delivered);
      CHECK(s.availability <= 100.0);
      // Replay: each task ends in exactly one outcome; nothing starts on, is
      // transferred to or is lost by a robot that is up when it should not be.
      std::vector<bool> up(scenario.robots.size(), true);
      std::map<TaskId, int> outcomes;
      std::uint64_t lost_lines = 0, returned_lines = 0;
      for (const std::string& text : out.log) {
        CAPTURE(text);
        const Line l = parse(text);
        if (l.what == "robot_fail") {
          CHECK(up[static_cast<std::size_t>(l.robot)]);
          up[static_cast<std::size_t>(l.robot)] = false;
        } else if (l.what == "robot_repair") {
          CHECK_FALSE(up[static_cast<std::size_t>(l.robot)]);
          up[static_cast<std::size_t>(l.robot)] = true;
        } else if (l.what == "transfer") {
          CHECK(up[static_cast<std::size_t>(l.robot)]);
          CHECK(up[static_cast<std::size_t>(l.from)]);
        } else if (l.what == "start") {
          CHECK(up[static_cast<std::size_t>(l.robot)]);
        } else if (l.what == "lost") {
          ++outcomes[l.task];
          ++lost_lines;
        } else if (l.what == "complete" || l.what == "fail") {
          ++outcomes[l.task];
        } else if (l.what == "return") {
          ++returned_lines;
          CHECK_FALSE(up[static_cast<std::size_t>(l.from)]);
        }
      }
      for (const auto& [task, count] : outcomes) {
        CHECK(count == 1);
      }
      CHECK(outcomes.size() == s.completed + s.failed);
      CHECK(lost_lines == s.lost);
      CHECK(returned_lines == s.returned);
      lost[allocator] += s.lost;
      returned[allocator] += s.returned;
      late[allocator] += s.messages_late;
    }
  }
  // The scenarios exercise every mechanism.
  CHECK(lost["local"] > 0);
  CHECK(returned["auction"] > 0);
  CHECK(late["auction"] > 0);
  CHECK(late["dqn"] > 0);
}

TEST_CASE("faults: with the extensions off, nothing of them is drawn or shown") {
  const Scenario s = test::scenario_from("cycles = 100\nwarmup = 10\n");
  const Trace trace = generate_trace(s, s.seed);
  const auto out = test::run_allocator(s, trace, "auction");
  CHECK(out.result.summary.availability == 100.0);
  CHECK(out.result.summary.messages_delivered == out.result.summary.messages);
  CHECK(out.result.summary.lost == 0);
  CHECK(shown_metrics(0).size() + 5 == summary_metrics().size());
  for (const std::size_t k : shown_metrics(0)) {
    CHECK(summary_metrics()[k].extension == 0);
  }
}
