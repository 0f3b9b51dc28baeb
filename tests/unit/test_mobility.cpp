// Movement (docs/model.md, "Movement"): random-waypoint motion worked by
// hand, the neighbour grid against a scan, two robots drifting out of range
// (world and host), the landing check of mobility.hold_range, and the keys.
#include <doctest/doctest.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "kernel.hpp"
#include "mobility.hpp"
#include "support.hpp"
#include "world.hpp"
#include "world_bench.hpp"

using namespace mrta;

namespace {

MobilitySpec spec(double width, double height, double range, int pause = 0) {
  MobilitySpec m;
  m.enabled = true;
  m.width = width;
  m.height = height;
  m.speed_min = 1;
  m.speed_max = 2;
  m.pause = pause;
  m.range = range;
  return m;
}

MobileRobot at(double x, double y, double wx, double wy, double speed, int pause_left = 0) {
  MobileRobot r;
  r.x = x;
  r.y = y;
  r.wx = wx;
  r.wy = wy;
  r.speed = speed;
  r.pause_left = pause_left;
  return r;
}

// Records the landings of mobility.hold_range (and the rest, as lines).
class Landings final : public WorldObserver {
 public:
  void on_transfer_landed(const Task& t, int from, bool in_range) override {
    lines.push_back("landed task=" + std::to_string(t.id) + " from=" + std::to_string(from) +
                    " robot=" + std::to_string(t.robot) + (in_range ? " in" : " out"));
  }
  void on_start(const Task& t) override {
    lines.push_back("start task=" + std::to_string(t.id) + " robot=" + std::to_string(t.robot));
  }
  void on_fail(const Task& t) override { lines.push_back("fail task=" + std::to_string(t.id)); }
  void on_postpone(const Task& t) override {
    lines.push_back("postpone task=" + std::to_string(t.id) + " robot=" + std::to_string(t.robot));
  }
  std::vector<std::string> lines;
};

// A world of two robots with mobility on, placed by hand; `at` runs a body
// as an event at (time, phase) after everything due before it.
struct TwoRobots : test::WorldBench {
  explicit TwoRobots(const std::string& extra)
      : WorldBench(
            "cycles = 20\nwarmup = 0\nrobots = 2\n"
            "[mobility]\nenabled = true\nwidth = 200\nheight = 100\n"
            "area_grid = [2, 1]\n" +
                extra + "[transfer]\nrange = 30\n[tasks]\nlaxity = 3\n",
            1) {
    world->add_observer(&log);
  }
  void place(const MobileRobot& r0, const MobileRobot& r1) {
    world->mobility()->set_robot(0, r0);
    world->mobility()->set_robot(1, r1);
    world->sync_mobility();
  }
  Landings log;
};

}  // namespace

TEST_CASE(
    "mobility: a robot goes speed metres a cycle in a straight line, pauses, then a new leg") {
  Mobility m(spec(100, 100, 10, 2), 1, 7);
  // From (0, 0) toward (10, 0) at 3 m per cycle: 3, 6, 9, then the
  // waypoint itself (1 m left < 3), then 2 cycles of pause there.
  m.set_robot(0, at(0, 0, 10, 0, 3));
  const double xs[] = {3, 6, 9, 10, 10, 10};
  for (int k = 1; k <= 6; ++k) {
    CAPTURE(k);
    m.advance_to(k);
    CHECK(m.cycle() == k);
    CHECK(m.robot(0).x == doctest::Approx(xs[k - 1]));
    CHECK(m.robot(0).y == doctest::Approx(0));
  }
  // The next leg was drawn on arrival (cycle 4): a waypoint in the
  // rectangle and a speed in [1, 2]; cycle 7 goes that speed toward it.
  const MobileRobot leg = m.robot(0);
  CHECK(leg.pause_left == 0);
  CHECK(leg.wx >= 0);
  CHECK(leg.wx < 100);
  CHECK(leg.wy >= 0);
  CHECK(leg.wy < 100);
  CHECK(leg.speed >= 1);
  CHECK(leg.speed <= 2);
  m.advance_to(7);
  CHECK(m.distance(0, 0) == 0);
  const double dx = m.robot(0).x - 10;
  const double dy = m.robot(0).y;
  CHECK(std::hypot(dx, dy) ==
        doctest::Approx(std::min(leg.speed, std::hypot(leg.wx - 10, leg.wy))));
  // A diagonal: (0, 0) toward (30, 40) at 5 m per cycle is (3, 4) per cycle.
  m.set_robot(0, at(0, 0, 30, 40, 5));
  m.advance_to(9);
  CHECK(m.robot(0).x == doctest::Approx(6));
  CHECK(m.robot(0).y == doctest::Approx(8));
}

TEST_CASE("mobility: the start positions, waypoints and speeds come from the run's own stream") {
  const MobilitySpec s = spec(50, 80, 10);
  Mobility a(s, 5, 3);
  Mobility b(s, 5, 3);
  Mobility c(s, 5, 4);
  a.advance_to(100);
  b.advance_to(100);
  c.advance_to(100);
  bool differs = false;
  for (int r = 0; r < 5; ++r) {
    CHECK(a.robot(r).x == b.robot(r).x);
    CHECK(a.robot(r).y == b.robot(r).y);
    CHECK(a.robot(r).x >= 0);
    CHECK(a.robot(r).x <= 50);
    CHECK(a.robot(r).y >= 0);
    CHECK(a.robot(r).y <= 80);
    differs = differs || a.robot(r).x != c.robot(r).x;
  }
  CHECK(differs);
  // The environment trace does not see the mobility stream: the same as
  // the trace of the scenario without mobility and without area moves.
  const Scenario on = test::scenario_from(
      "cycles = 60\nrobots = 5\nwarmup = 0\n[mobility]\nenabled = true\n[transfer]\nrange = 10\n");
  const Scenario off = test::scenario_from(
      "cycles = 60\nrobots = 5\nwarmup = 0\n[areas]\ncount = 1\nmove_period = 0\n");
  const Trace x = generate_trace(on, 9);
  const Trace y = generate_trace(off, 9);
  CHECK(x.order == y.order);
  CHECK(x.moves == y.moves);
  REQUIRE(x.arrivals.size() == y.arrivals.size());
  for (std::size_t t = 0; t < x.arrivals.size(); ++t) {
    REQUIRE(x.arrivals[t].size() == y.arrivals[t].size());
    for (std::size_t i = 0; i < x.arrivals[t].size(); ++i) {
      CHECK(x.arrivals[t][i].robot == y.arrivals[t][i].robot);
      CHECK(x.arrivals[t][i].cpu == y.arrivals[t][i].cpu);
      CHECK(x.arrivals[t][i].priority == y.arrivals[t][i].priority);
    }
  }
}

TEST_CASE("mobility: the grid's neighbour query equals a scan of every robot") {
  std::mt19937_64 gen(42);
  std::size_t total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double width = std::uniform_real_distribution<double>(1, 500)(gen);
    const double height = std::uniform_real_distribution<double>(1, 500)(gen);
    const double range = std::uniform_real_distribution<double>(0.5, 300)(gen);
    const int robots = std::uniform_int_distribution<int>(1, 300)(gen);
    CAPTURE(width);
    CAPTURE(height);
    CAPTURE(range);
    CAPTURE(robots);
    MobilitySpec s = spec(width, height, range);
    s.speed_max = 30;
    Mobility m(s, robots, gen());
    // Some robots exactly on the rectangle's edges and corners, and pairs
    // exactly at the range apart.
    if (robots >= 3) {
      m.set_robot(0, at(width, height, 0, 0, 1));
      m.set_robot(1, at(0, 0, 0, 0, 1));
      m.set_robot(2, at(std::min(range, width), 0, 0, 0, 1));
    }
    for (int t = 0; t < 5; ++t) {
      m.advance_to(t);
      m.rebuild();
      std::vector<int> grid;
      std::vector<int> scan;
      for (int r = 0; r < robots; ++r) {
        m.robots_in_range(r, grid);
        m.robots_in_range_brute(r, scan);
        CHECK(grid == scan);
        total += scan.size();
      }
    }
  }
  CHECK(total > 1000);  // the scans found neighbours: the comparison was not of empty lists
}

TEST_CASE("mobility: a robot's area is the grid cell it is in, updated as it moves") {
  TwoRobots b("");
  // Width 200 in 2 columns: x < 100 is area 0, x >= 100 area 1.
  b.place(at(90, 50, 190, 50, 5), at(150, 50, 150, 50, 1, 1000));
  CHECK(b.world->robot(0).area == 0);
  CHECK(b.world->robot(1).area == 1);
  CHECK(b.world->robots_in_area(0) == std::vector<int>{0});
  b.at(1, kMove, [&] { b.world->move_mobile(); });  // x = 95
  CHECK(b.world->robot(0).area == 0);
  b.at(2, kMove, [&] { b.world->move_mobile(); });  // x = 100
  CHECK(b.world->robot(0).area == 1);
  CHECK(b.world->robots_in_area(1) == std::vector<int>{0, 1});
  CHECK(b.world->robots_in_area(0).empty());
}

TEST_CASE("mobility: two robots drifting apart are in range, then not, and the award is refused") {
  TwoRobots b("");
  // Robot 0 waits at (0, 50); robot 1 starts 20 m away and leaves at 6 m a
  // cycle: 20, 26, 32 m: in range (30 m) at cycles 0 and 1, not at 2.
  b.place(at(0, 50, 0, 50, 1, 1000), at(20, 50, 200, 50, 6));
  TaskId task = 0;
  b.at(0, kArrive, [&] { task = b.world->arrive(test::task(0, 10, 10, 1)); });
  for (Time t = 0; t <= 2; ++t) {
    CAPTURE(t);
    if (t > 0) {
      b.at(t, kMove, [&] { b.world->move_mobile(); });
    }
    b.at(t, kDecide, [&] {
      const bool near = t < 2;
      CHECK(b.world->in_range(0, 1) == near);
      CHECK(b.world->in_range(1, 0) == near);
      CHECK(b.world->robots_in_range(0) == (near ? std::vector<int>{1} : std::vector<int>{}));
      CHECK(b.world->mobility()->distance(0, 1) == doctest::Approx(20 + 6 * t));
      if (t == 2) {
        CHECK(b.world->reserve(task, 1, false) == MRTA_E_OUT_OF_RANGE);
      } else {
        CHECK(b.world->postpone(task) == MRTA_OK);
      }
    });
  }
}

TEST_CASE("mobility: without hold_range a transfer lands however far the robots drift") {
  TwoRobots b("");
  b.place(at(0, 50, 0, 50, 1, 1000), at(20, 50, 200, 50, 15));
  TaskId task = 0;
  b.at(0, kArrive, [&] { task = b.world->arrive(test::task(0, 10, 10, 1)); });
  b.at(0, kDecide, [&] { REQUIRE(b.world->reserve(task, 1, false) == MRTA_OK); });
  b.at(1, kMove, [&] { b.world->move_mobile(); });  // 35 m apart now
  CHECK_FALSE(b.world->in_range(0, 1));
  CHECK(b.world->task(task).state == TaskState::Running);
  CHECK(b.world->task(task).robot == 1);
  CHECK(b.log.lines == std::vector<std::string>{"start task=0 robot=1"});
}

TEST_CASE(
    "mobility: with hold_range a transfer whose robots drift apart fails, the task goes back") {
  TwoRobots b("hold_range = true\n");
  // 20 m at the award (cycle 0), 35 m at the landing (cycle 1): out of range.
  b.place(at(0, 50, 0, 50, 1, 1000), at(20, 50, 200, 50, 15));
  TaskId task = 0;
  b.at(0, kArrive, [&] { task = b.world->arrive(test::task(0, 10, 20, 1)); });
  b.at(0, kDecide, [&] { REQUIRE(b.world->reserve(task, 1, false) == MRTA_OK); });
  CHECK(b.world->robot(1).cpu_reserved == 10);
  // The landing computes cycle 1's positions before the move phase.
  b.at(1, kLand, [] {});
  CHECK(b.log.lines ==
        std::vector<std::string>{"landed task=0 from=0 robot=1 out", "postpone task=0 robot=0"});
  const Task& back = b.world->task(task);
  CHECK(back.state == TaskState::Queued);
  CHECK(back.robot == 0);
  CHECK(back.postponements == 1);
  CHECK_FALSE(back.transferred);
  CHECK(b.world->robot(1).cpu_reserved == 0);
  CHECK(b.world->robot(1).mem_reserved == 0);
  CHECK(b.world->robot(0).queue == std::vector<TaskId>{task});
  CHECK(b.world->undecided(0) == 1);
  // The move phase commits the same positions (35 m); the task is decided
  // again in this cycle, here run at its sender.
  b.at(1, kMove, [&] { b.world->move_mobile(); });
  CHECK(b.world->mobility()->distance(0, 1) == doctest::Approx(35));
  b.at(1, kDecide, [&] { CHECK(b.world->run(task, 0, false) == MRTA_OK); });
  CHECK(b.world->task(task).robot == 0);
}

TEST_CASE("mobility: with hold_range a transfer still in range at its landing starts") {
  TwoRobots b("hold_range = true\n");
  b.place(at(0, 50, 0, 50, 1, 1000), at(20, 50, 200, 50, 10));  // 20 m, then 30 m
  TaskId task = 0;
  b.at(0, kArrive, [&] { task = b.world->arrive(test::task(0, 10, 20, 1)); });
  b.at(0, kDecide, [&] { REQUIRE(b.world->reserve(task, 1, false) == MRTA_OK); });
  b.at(1, kLand, [] {});
  CHECK(b.log.lines ==
        std::vector<std::string>{"landed task=0 from=0 robot=1 in", "start task=0 robot=1"});
  CHECK(b.world->task(task).state == TaskState::Running);
}

TEST_CASE("mobility: with hold_range a transfer awarded at its deadline that drifts apart fails") {
  TwoRobots b("hold_range = true\n");
  b.place(at(0, 50, 0, 50, 1, 1000), at(20, 50, 200, 50, 15));
  TaskId task = 0;
  b.at(0, kArrive, [&] { task = b.world->arrive(test::task(0, 10, 20, 1)); });
  // Laxity 3: the deadline is cycle 3. Postponed at 0, 1 and 2, awarded at
  // 3. No move phase runs here: the positions stay cycle 0's (20 m) until
  // the landing computes cycle 4's (80 m).
  for (Time t = 0; t <= 2; ++t) {
    b.at(t, kDecide, [&] { CHECK(b.world->postpone(task) == MRTA_OK); });
  }
  b.at(3, kDecide, [&] { REQUIRE(b.world->reserve(task, 1, false) == MRTA_OK); });
  b.at(4, kLand, [] {});
  CHECK(b.log.lines.back() == "fail task=0");
  CHECK_FALSE(b.world->has_task(task));
  CHECK(b.world->counts().failed == 1);
  CHECK(b.world->robot(1).cpu_reserved == 0);
}

namespace {

// Two robots that both wander (2 m a cycle in 100 x 100 m, range 30 m):
// robot 0 gets three 40-CPU tasks a cycle, robot 1 none, so an auction
// runs two and offers the third every cycle, and robot 1 can always take it.
Scenario drifting(bool hold_range) {
  return test::scenario_from(std::string("seed = 5\ncycles = 300\nwarmup = 0\nrobots = 2\n"
                                         "[mobility]\nenabled = true\nwidth = 100\nheight = 100\n"
                                         "speed = 2\npause = 0\nhold_range = ") +
                             (hold_range ? "true" : "false") +
                             "\n[transfer]\nrange = \"30m\"\n[tasks]\nlaxity = 0\n"
                             "execution_time = 1\n");
}

Trace overloaded_robot_0(const Scenario& scenario) {
  Trace trace = test::empty_trace(scenario);
  for (auto& arrivals : trace.arrivals) {
    arrivals.assign(3, test::task(0, 40, 10, 1, 1));
  }
  return trace;
}

// Whether robots a and b are in range at each cycle, from a mobility model
// of the run's seed: the positions every allocator meets.
std::vector<bool> in_range_by_cycle(const Scenario& scenario, int a, int b) {
  Mobility oracle(scenario.mobility, static_cast<int>(scenario.robots.size()), scenario.seed);
  std::vector<bool> near;
  for (Time t = 0; t <= scenario.cycles; ++t) {
    oracle.advance_to(t);
    near.push_back(oracle.in_range(a, b));
  }
  return near;
}

}  // namespace

TEST_CASE("mobility: an auction's offer reaches the other robot while in range, not after") {
  const Scenario scenario = drifting(false);
  const test::Outcome run = test::run_allocator(scenario, overloaded_robot_0(scenario), "auction");
  const std::vector<bool> near = in_range_by_cycle(scenario, 0, 1);
  std::size_t near_cycles = 0;
  std::size_t far_cycles = 0;
  for (Time t = 0; t < scenario.cycles; ++t) {
    CAPTURE(t);
    const CycleRecord& r = run.result.cycles[static_cast<std::size_t>(t)];
    const std::string transfer = "t=" + std::to_string(t) + " transfer task=";
    if (near[static_cast<std::size_t>(t)]) {
      // The offer (1 message), robot 1's bid (1) and the award (1).
      ++near_cycles;
      CHECK(r.transfers_succeeded == 1);
      CHECK(r.transfers_failed == 0);
      CHECK(r.messages == 3);
      CHECK(run.count(transfer) == 1);
    } else {
      // Only the broadcast, which nobody hears: a failed transfer.
      ++far_cycles;
      CHECK(r.transfers_succeeded == 0);
      CHECK(r.transfers_failed == 1);
      CHECK(r.messages == 1);
      CHECK(run.count(transfer) == 0);
    }
  }
  // The robots were both near and apart for a good part of the run.
  CHECK(near_cycles > 20);
  CHECK(far_cycles > 20);
}

TEST_CASE("mobility: with hold_range a transfer whose robots part before it lands fails") {
  const Scenario scenario = drifting(true);
  const test::Outcome run = test::run_allocator(scenario, overloaded_robot_0(scenario), "auction");
  const std::vector<bool> near = in_range_by_cycle(scenario, 0, 1);
  std::size_t parted = 0;
  for (Time t = 1; t < scenario.cycles; ++t) {
    CAPTURE(t);
    const auto i = static_cast<std::size_t>(t);
    const CycleRecord& r = run.result.cycles[i];
    // Awarded at t - 1 when near then; counted when it lands at t.
    const bool awarded = near[i - 1];
    const std::string lost = "t=" + std::to_string(t) + " out_of_range task=";
    CHECK(run.count(lost) == (awarded && !near[i] ? 1 : 0));
    // This cycle's own offer fails when apart; the landing adds its outcome.
    CHECK(r.transfers_succeeded == (awarded && near[i] ? 1 : 0));
    CHECK(r.transfers_failed == (near[i] ? 0U : 1U) + (awarded && !near[i] ? 1U : 0U));
    parted += awarded && !near[i] ? 1 : 0;
  }
  CHECK(parted > 0);
  // The task that came back is at its deadline (laxity 0): it fails.
  CHECK(run.result.summary.arrived == run.result.summary.completed + run.result.summary.failed +
                                          run.result.summary.pending_at_end);
}

namespace {

std::string random_mobile_scenario(std::mt19937_64& gen) {
  const auto pick = [&gen](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(gen);
  };
  const int robots = pick(1, 10);
  const int cycles = pick(5, 60);
  std::string out =
      "seed = " + std::to_string(pick(0, 100000)) + "\ncycles = " + std::to_string(cycles) +
      "\nwarmup = " + std::to_string(pick(0, cycles - 1)) +
      "\n[robots]\ncount = " + std::to_string(robots) + "\ncpu = " + std::to_string(pick(40, 150)) +
      "\n[mobility]\nenabled = true\nwidth = " + std::to_string(pick(5, 200)) +
      "\nheight = " + std::to_string(pick(5, 200)) + "\nspeed = [" + std::to_string(pick(1, 3)) +
      ", " + std::to_string(pick(3, 20)) + "]\npause = " + std::to_string(pick(0, 4)) +
      "\narea_grid = [" + std::to_string(pick(1, 3)) + ", " + std::to_string(pick(1, 3)) +
      "]\nhold_range = " + (pick(0, 1) == 1 ? "true" : "false") + "\n[transfer]\nrange = " +
      (pick(0, 5) == 0 ? std::string("\"all\"") : std::to_string(pick(1, 120))) +
      "\nat_deadline = " + (pick(0, 1) == 1 ? "true" : "false") +
      "\n[tasks]\nmin_per_cycle = " + std::to_string(pick(0, 3));
  out += "\nmax_per_cycle = " + std::to_string(pick(4, 12)) +
         "\nlaxity = " + std::to_string(pick(0, 4)) +
         "\nexecution_time = " + std::to_string(pick(1, 5)) + "\n";
  return out;
}

// The log's lines of one kind, as (t, task, from, to) for transfers.
struct Move {
  Time t;
  int from, to;
};
std::vector<Move> moves(const std::vector<std::string>& log, const std::string& kind) {
  std::vector<Move> out;
  for (const std::string& line : log) {
    Move m{};
    unsigned long long task = 0;
    int prio = 0;
    long long t = 0;
    const std::string format = "t=%lld " + kind + " task=%llu from=%d robot=%d prio=%d";
    if (std::sscanf(line.c_str(), format.c_str(), &t, &task, &m.from, &m.to, &prio) == 5) {
      m.t = t;
      out.push_back(m);
    }
  }
  return out;
}

}  // namespace

TEST_CASE("mobility: properties hold for random moving fleets under every allocator") {
  std::mt19937_64 gen(1405);
  std::uint64_t transfers = 0;
  std::uint64_t lost = 0;
  std::uint64_t completed = 0;
  for (int i = 0; i < 40; ++i) {
    const std::string text = random_mobile_scenario(gen);
    CAPTURE(text);
    const Scenario scenario = test::scenario_from(text);
    const Trace trace = generate_trace(scenario, scenario.seed);
    for (const char* allocator : {"local", "auction", "pauction", "central", "dqn"}) {
      CAPTURE(allocator);
      // Invariants (capacity, bookkeeping, one state per task) every cycle.
      const test::Outcome run = test::run_allocator(scenario, trace, allocator);
      const Summary& s = run.result.summary;
      CHECK(s.arrived == s.completed + s.failed + s.pending_at_end);
      completed += s.completed;
      for (const CycleRecord& r : run.result.cycles) {
        CHECK(r.cpu_payload + r.cpu_overhead <= 100.0 + 1e-9);
        CHECK(r.mem_payload + r.mem_overhead <= 100.0 + 1e-9);
      }
      // No transfer to a robot out of range at its award; with hold_range,
      // a landing out of range is one at which they are apart.
      Mobility oracle(scenario.mobility, static_cast<int>(scenario.robots.size()), scenario.seed);
      const bool all = scenario.range_hops == kUnboundedRange;
      for (const Move& m : moves(run.log, "transfer")) {
        oracle.advance_to(m.t);
        CHECK((all || oracle.in_range(m.from, m.to)));
        ++transfers;
      }
      Mobility later(scenario.mobility, static_cast<int>(scenario.robots.size()), scenario.seed);
      for (const Move& m : moves(run.log, "out_of_range")) {
        CHECK(scenario.mobility.hold_range);
        later.advance_to(m.t);
        CHECK_FALSE(later.in_range(m.from, m.to));
        ++lost;
      }
    }
  }
  CHECK(transfers > 100);
  CHECK(lost > 0);
  CHECK(completed > 1000);
}

TEST_CASE("mobility: keys are read, and contradicting ones refused with their place") {
  const Scenario s = test::scenario_from(
      "robots = 3\n[mobility]\nenabled = true\nwidth = 300\nheight = 50\nspeed = [0.5, 2]\n"
      "pause = 3\narea_grid = [3, 2]\nhold_range = true\n[transfer]\nrange = \"12.5 m\"\n");
  CHECK(s.mobility.enabled);
  CHECK(s.mobility.width == 300);
  CHECK(s.mobility.height == 50);
  CHECK(s.mobility.speed_min == 0.5);
  CHECK(s.mobility.speed_max == 2);
  CHECK(s.mobility.pause == 3);
  CHECK(s.mobility.hold_range);
  CHECK(s.mobility.range == 12.5);
  CHECK(s.n_areas == 6);
  CHECK(s.move_period == 0);
  CHECK(
      test::scenario_from("[mobility]\nenabled = true\n[transfer]\nrange = 40\n").mobility.range ==
      40);
  CHECK(
      test::scenario_from("[mobility]\nenabled = true\n[transfer]\nrange = \"all\"\n").range_hops ==
      kUnboundedRange);
  // Off: the section is read but nothing changes.
  const Scenario off = test::scenario_from("[mobility]\nwidth = 10\n[transfer]\nrange = 2\n");
  CHECK_FALSE(off.mobility.enabled);
  CHECK(off.range_hops == 2);
  CHECK(off.n_areas == 3);
  const auto refused = [](const std::string& text, const std::string& message) {
    CAPTURE(text);
    try {
      (void)test::scenario_from(text);
      FAIL("accepted");
    } catch (const Error& error) {
      CHECK(std::string(error.what()) == message);
    }
  };
  const std::string on = "[mobility]\nenabled = true\n";
  refused(on + "[transfer]\nrange = \"area\"\n",
          "test.toml:4:9: transfer.range: 'area' is not a distance in metres (\"25m\", or a "
          "number) or \"all\": with mobility on, areas and hop counts are no range");
  refused(on,
          "test.toml: transfer.range: required with mobility on: a distance in metres, or "
          "\"all\"");
  refused(on + "[transfer]\nrange = 0\n",
          "test.toml:4:9: transfer.range: 0 is out of range (must be a number > 0 and <= 1e9)");
  refused(on + "speed = [3, 1]\n[transfer]\nrange = 5\n",
          "test.toml:3:9: mobility.speed: [3, 1]: the maximum is below the minimum");
  refused(on + "area_grid = [0, 2]\n[transfer]\nrange = 5\n",
          "test.toml:3:13: mobility.area_grid: [0, 2] is out of range (each >= 1, cols * rows <= "
          "100000)");
  refused(on + "colour = 1\n", "test.toml:3:10: mobility.colour: unknown key");
  refused(on + "[areas]\ncount = 2\n[transfer]\nrange = 5\n",
          "test.toml:4:9: areas.count: not used with mobility on (the areas are the cells of "
          "mobility.area_grid)");
  refused("trace = \"x.csv\"\n" + on + "[transfer]\nrange = 5\n",
          "test.toml:1:9: trace: a trace file carries no positions: it cannot be used with "
          "mobility on");
  // A Scenario changed after loading is checked again.
  Scenario changed = s;
  changed.move_period = 10;
  CHECK_THROWS_AS(check_scenario(changed), ScenarioError);
  changed = s;
  changed.mobility.speed_min = 0;
  CHECK_THROWS_AS(check_scenario(changed), ScenarioError);
  CHECK_NOTHROW(check_scenario(s));
}
