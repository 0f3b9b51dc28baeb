// The world's mechanics (model sections 2-5 and 10), driven directly: a
// Scenario, an EventQueue and a World, with actions run as kernel events at
// the phase the host would run them in.
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kernel.hpp"
#include "support.hpp"
#include "world.hpp"
#include "world_bench.hpp"

using namespace mrta;

namespace {

// Records what the world reports, as event-log lines.
class LogObserver final : public WorldObserver {
 public:
  explicit LogObserver(const World& world) : world_(world) {}
  void on_arrival(const Task& t) override { add("arrive", t); }
  void on_start(const Task& t) override { add("start", t); }
  void on_complete(const Task& t) override {
    add("complete", t);
    finished.insert_or_assign(t.id, t);
  }
  void on_fail(const Task& t) override {
    add("fail", t);
    finished.insert_or_assign(t.id, t);
  }
  void on_postpone(const Task& t) override { add("postpone", t); }
  void on_preempt(const Task& t) override { add("preempt", t); }
  void on_transfer(const Task& t, int from) override {
    lines.push_back("t=" + std::to_string(world_.now()) + " transfer task=" + std::to_string(t.id) +
                    " from=" + std::to_string(from) + " robot=" + std::to_string(t.robot));
  }
  [[nodiscard]] bool has(const std::string& line) const {
    return std::find(lines.begin(), lines.end(), line) != lines.end();
  }
  [[nodiscard]] std::size_t count(const std::string& fragment) const {
    return static_cast<std::size_t>(std::count_if(lines.begin(), lines.end(), [&](const auto& l) {
      return l.find(fragment) != std::string::npos;
    }));
  }
  std::vector<std::string> lines;
  // The world folds a finished task away: its last state is kept here.
  std::map<TaskId, Task> finished;

 private:
  void add(const char* what, const Task& t) {
    lines.push_back("t=" + std::to_string(world_.now()) + " " + what +
                    " task=" + std::to_string(t.id) + " robot=" + std::to_string(t.robot));
  }
  const World& world_;
};

// A scenario, a kernel and a world. `at` runs a body as an event at
// (time, phase), after every event due before it (completions, landings),
// then checks the invariants.
struct Bench : test::WorldBench {
  explicit Bench(const std::string& toml) : WorldBench(toml), log(*world) {
    world->add_observer(&log);
  }
  // The task alive, or how it finished.
  const Task& task(TaskId id) const {
    return world->has_task(id) ? world->task(id) : log.finished.at(id);
  }
  const Robot& robot(int id) const { return world->robot(id); }

  LogObserver log;
};

// Three robots of 100/100 in one area, laxity 2.
const char* kOneArea = R"(
cycles = 50
warmup = 0
robots = 3
[areas]
count = 1
move_period = 0
[tasks]
laxity = 2
)";

std::string with_laxity(int laxity, bool at_deadline = true) {
  return "cycles = 50\nwarmup = 0\nrobots = 3\n[areas]\ncount = 1\nmove_period = 0\n"
         "[tasks]\nlaxity = " +
         std::to_string(laxity) +
         "\n[transfer]\nat_deadline = " + (at_deadline ? "true" : "false") + "\n";
}

}  // namespace

TEST_CASE("world: an arrival of a priority outside 1..3 is refused and takes no slot") {
  Bench b(kOneArea);
  const TaskId a = b.arrive(0, test::task(0, 10, 10, 2));
  b.at(0, kArrive, [&] {
    for (const int priority : {0, 4, -1}) {
      CAPTURE(priority);
      CHECK_THROWS_AS(b.world->arrive(test::task(0, 10, 10, priority)), std::invalid_argument);
    }
    CHECK(b.world->tasks_alive() == 1);
    CHECK(b.world->counts().arrived == 1);
    b.world->check_invariants();
  });
  CHECK(b.robot(0).queue == std::vector<TaskId>{a});
}

// ---------------------------------------------------------------- fit (2) --

TEST_CASE("world: a task fits when running + reserved + task <= capacity, both resources") {
  Bench b(kOneArea);
  const TaskId a = b.arrive(0, test::task(0, 60, 10, 1));
  const TaskId c = b.arrive(0, test::task(0, 40, 90, 1));
  const TaskId d = b.arrive(0, test::task(0, 1, 1, 3));
  b.at(0, kDecide, [&] {
    CHECK(b.world->fits(b.task(a), 0));
    CHECK(b.world->run(a, 0, false) == MRTA_OK);
    // 60 + 40 = 100 and 10 + 90 = 100: exactly at capacity still fits.
    CHECK(b.world->fits(b.task(c), 0));
    CHECK(b.world->run(c, 0, false) == MRTA_OK);
    // Robot 0 is now full: even a 1/1 task does not fit and run refuses it.
    CHECK_FALSE(b.world->fits(b.task(d), 0));
    CHECK(b.world->run(d, 0, false) == MRTA_E_NO_FIT);
    CHECK(b.task(d).state == TaskState::Queued);
  });
  CHECK(b.robot(0).cpu_running == 100);
  CHECK(b.robot(0).mem_running == 100);
  CHECK(b.robot(0).running == std::vector<TaskId>{a, c});
}

TEST_CASE("world: only one resource exceeding capacity is enough to not fit") {
  Bench b(kOneArea);
  const TaskId a = b.arrive(0, test::task(0, 10, 70, 1));
  const TaskId m = b.arrive(0, test::task(0, 10, 31, 1));  // memory 101
  const TaskId p = b.arrive(0, test::task(0, 91, 5, 1));   // CPU 101
  const TaskId q = b.arrive(0, test::task(0, 90, 30, 1));  // 100 / 100
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(a, 0, false) == MRTA_OK);
    CHECK_FALSE(b.world->fits(b.task(m), 0));
    CHECK_FALSE(b.world->fits(b.task(p), 0));
    CHECK(b.world->fits(b.task(q), 0));
  });
}

TEST_CASE("world: transfer reservations count as used resources") {
  Bench b(kOneArea);
  const TaskId moved = b.arrive(0, test::task(0, 30, 40, 2));
  const TaskId big = b.arrive(0, test::task(1, 71, 10, 1));
  const TaskId exact = b.arrive(0, test::task(1, 70, 60, 1));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->reserve(moved, 1, false) == MRTA_OK);
    // Robot 1 holds 30/40 for the incoming task: 30 + 71 > 100.
    CHECK(b.robot(1).cpu_reserved == 30);
    CHECK(b.robot(1).mem_reserved == 40);
    CHECK(b.robot(1).cpu_running == 0);
    CHECK_FALSE(b.world->fits(b.task(big), 1));
    CHECK(b.world->run(big, 1, false) == MRTA_E_NO_FIT);
    // 30 + 70 = 100 and 40 + 60 = 100 fits.
    CHECK(b.world->fits(b.task(exact), 1));
    CHECK(b.world->run(exact, 1, false) == MRTA_OK);
  });
}

TEST_CASE("world: heterogeneous capacities are the robot's own") {
  Bench b(R"(
cycles = 20
warmup = 0
[robots]
count = 2
cpu = [50, 200]
mem = [100, 30]
[areas]
count = 1
move_period = 0
)");
  const TaskId t = b.arrive(0, test::task(0, 40, 40, 1));
  // 40 <= 50 CPU and 40 <= 100 memory on robot 0; 40 > 30 memory on robot 1.
  CHECK(b.world->fits(b.task(t), 0));
  CHECK_FALSE(b.world->fits(b.task(t), 1));
}

// ----------------------------------------------------------- postpone (4) --

TEST_CASE("world: postpone increments j each cycle and fails the task at j = L") {
  Bench b(kOneArea);  // L = 2
  const TaskId id = b.arrive(0, test::task(0, 10, 10, 2));
  CHECK(b.task(id).deadline == 2);  // a + L
  CHECK(b.task(id).arrival == 0);
  b.at(0, kDecide, [&] {
    CHECK(b.world->is_pending(id, 0));
    CHECK(b.world->postpone(id) == MRTA_OK);
    CHECK(b.task(id).postponements == 1);
    // One decision per cycle: no longer pending this cycle.
    CHECK_FALSE(b.world->is_pending(id, 0));
  });
  b.at(1, kDecide, [&] {
    CHECK(b.world->is_pending(id, 0));
    CHECK(b.world->postpone(id) == MRTA_OK);
    CHECK(b.task(id).postponements == 2);
    CHECK(b.task(id).state == TaskState::Queued);
  });
  b.at(2, kDecide, [&] {
    // j = t - a = 2 = L: postponing now fails it instead.
    CHECK(b.task(id).postponements == 2);
    CHECK(b.world->postpone(id) == MRTA_OK);
    CHECK(b.task(id).state == TaskState::Failed);
    CHECK(b.task(id).postponements == 2);
    CHECK(b.robot(0).queue.empty());
    // A failed task is no longer pending: no second decision.
    CHECK(b.world->postpone(id) == MRTA_E_NOT_PENDING);
    CHECK(b.world->run(id, 0, false) == MRTA_E_NOT_PENDING);
  });
  CHECK(b.log.has("t=0 postpone task=0 robot=0"));
  CHECK(b.log.has("t=1 postpone task=0 robot=0"));
  CHECK(b.log.has("t=2 fail task=0 robot=0"));
  CHECK(b.log.count("postpone") == 2);
  CHECK(b.world->counts().failed == 1);
}

TEST_CASE("world: a task may still start at its deadline a + L") {
  Bench b(kOneArea);
  const TaskId id = b.arrive(0, test::task(0, 10, 10, 2));
  b.at(0, kDecide, [&] { b.world->postpone(id); });
  b.at(1, kDecide, [&] { b.world->postpone(id); });
  b.at(2, kDecide, [&] { CHECK(b.world->run(id, 0, false) == MRTA_OK); });
  CHECK(b.task(id).state == TaskState::Running);
  CHECK(b.task(id).started == 2);
}

TEST_CASE("world: with laxity 0 the first postponement fails the task") {
  Bench b(with_laxity(0));
  const TaskId id = b.arrive(3, test::task(1, 10, 10, 1));
  CHECK(b.task(id).deadline == 3);
  b.at(3, kDecide, [&] { CHECK(b.world->postpone(id) == MRTA_OK); });
  CHECK(b.task(id).state == TaskState::Failed);
  CHECK(b.task(id).postponements == 0);
}

TEST_CASE("world: postpone_undecided postpones exactly the tasks not decided this cycle") {
  Bench b(kOneArea);
  const TaskId ran = b.arrive(0, test::task(0, 10, 10, 1));
  const TaskId left = b.arrive(0, test::task(0, 10, 10, 2));
  const TaskId other = b.arrive(0, test::task(2, 10, 10, 3));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(ran, 0, false) == MRTA_OK);
    b.world->postpone_undecided();
  });
  CHECK(b.task(ran).state == TaskState::Running);
  CHECK(b.task(left).postponements == 1);
  CHECK(b.task(other).postponements == 1);
  // A second call in the same cycle must not postpone them again.
  b.at(0, kSample, [&] { b.world->postpone_undecided(); });
  CHECK(b.task(left).postponements == 1);
  CHECK(b.task(other).postponements == 1);
}

TEST_CASE("world: the queue is sorted by priority, then deadline, then arrival") {
  Bench b(kOneArea);
  const TaskId a = b.arrive(0, test::task(0, 10, 10, 2));
  const TaskId c = b.arrive(0, test::task(0, 10, 10, 3));
  b.at(0, kDecide, [&] { b.world->postpone_undecided(); });
  const TaskId d = b.arrive(1, test::task(0, 10, 10, 2));  // same priority as a, later deadline
  const TaskId e = b.arrive(1, test::task(0, 10, 10, 1));
  const TaskId f = b.arrive(1, test::task(0, 10, 10, 2));  // same deadline as d, arrives later
  const std::vector<TaskId> expected = {e, a, d, f, c};
  CHECK(b.robot(0).queue == expected);
}

TEST_CASE("world: enqueue moves a queued task to another robot and postpones it there") {
  Bench b(kOneArea);
  const TaskId id = b.arrive(0, test::task(0, 10, 10, 2));
  b.at(0, kDecide, [&] { CHECK(b.world->enqueue(id, 2) == MRTA_OK); });
  CHECK(b.task(id).robot == 2);
  CHECK(b.task(id).postponements == 1);
  CHECK(b.robot(0).queue.empty());
  CHECK(b.robot(2).queue == std::vector<TaskId>{id});
}

// ----------------------------------------------------------- transfer (5.3) --

TEST_CASE("world: a transfer reserves on the receiver for the rest of the cycle, then lands") {
  Bench b(kOneArea);
  const TaskId id = b.arrive(0, test::task(0, 30, 20, 2, 3));
  b.at(0, kDecide, [&] {
    CHECK(b.world->reserve(id, 1, false) == MRTA_OK);
    CHECK(b.task(id).state == TaskState::Reserved);
    CHECK(b.task(id).robot == 1);
    CHECK(b.task(id).transferred);
    CHECK(b.robot(0).queue.empty());
    CHECK(b.robot(1).cpu_reserved == 30);
    CHECK(b.robot(1).mem_reserved == 20);
  });
  // Held through the sample phase of this cycle (overhead in the load)...
  b.at(0, kSample, [&] {
    CHECK(b.task(id).state == TaskState::Reserved);
    CHECK(b.robot(1).cpu_reserved == 30);
  });
  // ...and the next cycle's finish phase, which runs before land.
  b.at(1, kFinish, [&] {
    CHECK(b.task(id).state == TaskState::Reserved);
    CHECK(b.robot(1).cpu_running == 0);
  });
  // After land: running on the receiver, the reservation turned into payload.
  b.at(1, kMove, [&] {
    CHECK(b.task(id).state == TaskState::Running);
    CHECK(b.task(id).started == 1);
    CHECK(b.robot(1).cpu_reserved == 0);
    CHECK(b.robot(1).mem_reserved == 0);
    CHECK(b.robot(1).cpu_running == 30);
    CHECK(b.robot(1).mem_running == 20);
    CHECK(b.robot(1).running == std::vector<TaskId>{id});
  });
  // Full execution time (3) on the receiver: still running at t = 3, done at
  // t = 1 + 3 = 4 in the finish phase.
  b.at(3, kSample, [&] { CHECK(b.task(id).state == TaskState::Running); });
  b.at(4, kLand, [&] { CHECK(b.task(id).state == TaskState::Completed); });
  CHECK(b.robot(1).cpu_running == 0);
  CHECK(b.log.has("t=0 transfer task=0 from=0 robot=1"));
  CHECK(b.log.has("t=1 start task=0 robot=1"));
  CHECK(b.log.has("t=4 complete task=0 robot=1"));
  CHECK(b.log.count("start") == 1);
}

TEST_CASE("world: a receiver's own decision in the same cycle sees the reservation") {
  Bench b(kOneArea);
  const TaskId moved = b.arrive(0, test::task(0, 50, 50, 2));
  const TaskId own = b.arrive(0, test::task(1, 60, 10, 1));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->reserve(moved, 1, false) == MRTA_OK);
    CHECK(b.world->run(own, 1, false) == MRTA_E_NO_FIT);
  });
}

TEST_CASE("world: transfer at the deadline follows transfer.at_deadline") {
  SUBCASE("allowed (default): it starts on the receiver at a + L + 1") {
    Bench b(with_laxity(1, true));
    const TaskId id = b.arrive(0, test::task(0, 10, 10, 3));
    b.at(0, kDecide, [&] { b.world->postpone(id); });
    b.at(1, kDecide, [&] { CHECK(b.world->reserve(id, 2, false) == MRTA_OK); });
    b.at(2, kMove, [&] {
      CHECK(b.task(id).state == TaskState::Running);
      CHECK(b.task(id).started == 2);
    });
  }
  SUBCASE("refused: MRTA_E_AT_DEADLINE and nothing changes") {
    Bench b(with_laxity(1, false));
    const TaskId id = b.arrive(0, test::task(0, 10, 10, 3));
    b.at(0, kDecide, [&] { b.world->postpone(id); });
    b.at(1, kDecide, [&] {
      CHECK(b.world->reserve(id, 2, false) == MRTA_E_AT_DEADLINE);
      CHECK(b.task(id).state == TaskState::Queued);
      CHECK(b.task(id).robot == 0);
      CHECK_FALSE(b.task(id).transferred);
      CHECK(b.robot(2).cpu_reserved == 0);
      CHECK(b.world->is_pending(id, 0));
      // The allocator then postpones it, which fails it at its deadline.
      CHECK(b.world->postpone(id) == MRTA_OK);
      CHECK(b.task(id).state == TaskState::Failed);
    });
  }
  SUBCASE("refused at the deadline only: before it the transfer works") {
    Bench b(with_laxity(1, false));
    const TaskId id = b.arrive(0, test::task(0, 10, 10, 3));
    b.at(0, kDecide, [&] { CHECK(b.world->reserve(id, 2, false) == MRTA_OK); });
  }
}

TEST_CASE("world: a transferred task is never transferred again") {
  Bench b(kOneArea);
  const TaskId id = b.arrive(0, test::task(0, 50, 50, 3));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->reserve(id, 1, false) == MRTA_OK);
    // While reserved it is not pending anywhere.
    CHECK(b.world->reserve(id, 2, false) == MRTA_E_NOT_PENDING);
  });
  // It lands on robot 1 at t = 1; a high-priority task there evicts it, so it
  // is queued again on robot 1 with transferred still set.
  const TaskId boss = b.arrive(1, test::task(1, 60, 60, 1));
  b.at(1, kDecide, [&] {
    REQUIRE(b.world->run(boss, 1, true) == MRTA_OK);
    REQUIRE(b.task(id).state == TaskState::Queued);
    CHECK(b.task(id).transferred);
    CHECK(b.task(id).robot == 1);
    CHECK(b.world->reserve(id, 2, false) == MRTA_E_ALREADY_MOVED);
    CHECK(b.robot(2).cpu_reserved == 0);
    // It may still run locally where it is.
    CHECK(b.world->run(id, 2, false) == MRTA_OK);
  });
}

TEST_CASE("world: transfers out of range are refused") {
  Bench b(R"(
cycles = 20
warmup = 0
robots = 3
[areas]
count = 2
move_period = 0
edges = [[0, 1]]
[transfer]
range = "area"
)");
  b.at(0, kMove, [&] { b.world->move(2, 1); });
  const TaskId id = b.arrive(0, test::task(0, 10, 10, 2));
  b.at(0, kDecide, [&] {
    // Robot 2 is one hop away, the range is 0 hops.
    CHECK(b.world->reserve(id, 2, false) == MRTA_E_OUT_OF_RANGE);
    // A robot does not transfer to itself.
    CHECK(b.world->reserve(id, 0, false) == MRTA_E_OUT_OF_RANGE);
    // Robots that do not exist are never in range.
    CHECK(b.world->reserve(id, 3, false) == MRTA_E_OUT_OF_RANGE);
    CHECK(b.world->reserve(id, -1, false) == MRTA_E_OUT_OF_RANGE);
    CHECK(b.task(id).state == TaskState::Queued);
    CHECK_FALSE(b.task(id).transferred);
    // Robot 1 shares area 0.
    CHECK(b.world->reserve(id, 1, false) == MRTA_OK);
  });
}

TEST_CASE("world: a transfer to a full receiver is refused without preemption") {
  Bench b(kOneArea);
  const TaskId filler = b.arrive(0, test::task(1, 90, 90, 3));
  const TaskId id = b.arrive(0, test::task(0, 20, 20, 1));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(filler, 1, false) == MRTA_OK);
    CHECK(b.world->reserve(id, 1, false) == MRTA_E_NO_FIT);
    CHECK(b.task(id).state == TaskState::Queued);
    // With preemption the receiver evicts its low-priority task first.
    CHECK(b.world->reserve(id, 1, true) == MRTA_OK);
    CHECK(b.task(filler).state == TaskState::Queued);
    CHECK(b.robot(1).cpu_reserved == 20);
    CHECK(b.robot(1).cpu_running == 0);
  });
}

// --------------------------------------------------------- preemption (5.4) --

TEST_CASE("world: preemption evicts only strictly lower priorities") {
  Bench b(kOneArea);
  const TaskId mid = b.arrive(0, test::task(0, 50, 50, 2));
  const TaskId low = b.arrive(0, test::task(0, 40, 40, 3));
  const TaskId same = b.arrive(0, test::task(0, 60, 60, 2));
  const TaskId lowest = b.arrive(0, test::task(0, 20, 20, 3));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(mid, 0, false) == MRTA_OK);
    REQUIRE(b.world->run(low, 0, false) == MRTA_OK);
    // `same` (priority 2, 60/60) would need `mid` (also priority 2) gone:
    // evicting `low` alone leaves 50 + 60 > 100. Refused, nothing evicted.
    CHECK_FALSE(b.world->eviction_plan(b.task(same), 0).possible);
    CHECK(b.world->run(same, 0, true) == MRTA_E_NO_FIT);
    CHECK(b.task(low).state == TaskState::Running);
    CHECK(b.task(mid).state == TaskState::Running);
    // A priority-3 task may evict nobody (nothing is strictly lower).
    CHECK(b.world->run(lowest, 0, true) == MRTA_E_NO_FIT);
    CHECK(b.task(low).state == TaskState::Running);
  });
  CHECK(b.log.count("preempt") == 0);
}

TEST_CASE("world: eviction order is lowest priority first, then most recently started") {
  Bench b(kOneArea);
  // Start order: a (p2), b (p3), c (p3), d (p2); 20/20 each, 80/80 in all.
  const TaskId a = b.arrive(0, test::task(0, 20, 20, 2));
  const TaskId bb = b.arrive(0, test::task(0, 20, 20, 3));
  const TaskId c = b.arrive(0, test::task(0, 20, 20, 3));
  const TaskId d = b.arrive(0, test::task(0, 20, 20, 2));
  const TaskId need20 = b.arrive(0, test::task(1, 40, 40, 1));
  const TaskId need40 = b.arrive(0, test::task(1, 60, 60, 1));
  const TaskId need60 = b.arrive(0, test::task(1, 80, 80, 1));
  const TaskId need80 = b.arrive(0, test::task(1, 100, 100, 1));
  const TaskId p2need40 = b.arrive(0, test::task(1, 60, 60, 2));
  const TaskId p2need60 = b.arrive(0, test::task(1, 80, 80, 2));
  b.at(0, kDecide, [&] {
    for (const TaskId id : {a, bb, c, d}) {
      REQUIRE(b.world->run(id, 0, false) == MRTA_OK);
    }
    using V = std::vector<TaskId>;
    // 80 used: a 40/40 task needs 20 freed: the latest-started p3 (c) only.
    CHECK(b.world->eviction_plan(b.task(need20), 0).victims == V{c});
    // 40 freed: both p3, latest first.
    CHECK(b.world->eviction_plan(b.task(need40), 0).victims == V{c, bb});
    // 60: then the latest p2 (d) before the older a.
    CHECK(b.world->eviction_plan(b.task(need60), 0).victims == V{c, bb, d});
    CHECK(b.world->eviction_plan(b.task(need80), 0).victims == V{c, bb, d, a});
    // A p2 task may only take p3 tasks.
    const World::EvictionPlan p2 = b.world->eviction_plan(b.task(p2need40), 0);
    CHECK(p2.possible);
    CHECK(p2.victims == V{c, bb});
    CHECK(p2.freed == 80);  // (20 + 20) * 2
    CHECK_FALSE(b.world->eviction_plan(b.task(p2need60), 0).possible);
  });
}

TEST_CASE("world: run with preemption evicts the plan until it fits, and nothing more") {
  Bench b(kOneArea);
  const TaskId a = b.arrive(0, test::task(0, 20, 20, 3));
  const TaskId c = b.arrive(0, test::task(0, 20, 20, 3));
  const TaskId d = b.arrive(0, test::task(0, 20, 20, 3));
  const TaskId e = b.arrive(0, test::task(0, 40, 40, 2));
  const TaskId boss = b.arrive(0, test::task(0, 25, 25, 1));
  b.at(0, kDecide, [&] {
    for (const TaskId id : {a, c, d, e}) {
      REQUIRE(b.world->run(id, 0, false) == MRTA_OK);
    }
    // 100/100 used; boss (25/25) needs 25 freed: two p3 tasks, the latest
    // started first (d, then c). The oldest p3 (a) and the p2 (e) stay.
    CHECK(b.world->run(boss, 0, true) == MRTA_OK);
    CHECK(b.task(d).state == TaskState::Queued);
    CHECK(b.task(c).state == TaskState::Queued);
    CHECK(b.task(a).state == TaskState::Running);
    CHECK(b.task(e).state == TaskState::Running);
    CHECK(b.robot(0).cpu_running == 85);
    CHECK(b.robot(0).mem_running == 85);
  });
  CHECK(b.log.count("preempt") == 2);
  CHECK_FALSE(b.log.has("t=0 preempt task=3 robot=0"));  // e is task 3, kept
  CHECK(b.log.has("t=0 preempt task=2 robot=0"));
  CHECK(b.log.has("t=0 preempt task=1 robot=0"));
}

TEST_CASE("world: an evicted task restarts from scratch, its old completion is cancelled") {
  Bench b(with_laxity(3));
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3, 4));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const std::size_t events_before = b.kernel.pending();  // its completion at t = 4
  const TaskId boss = b.arrive(1, test::task(0, 50, 50, 1, 3));
  b.at(1, kDecide, [&] {
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    CHECK(b.task(victim).state == TaskState::Queued);
    CHECK(b.task(victim).started == -1);
    CHECK(b.task(victim).robot == 0);
    // Keeps its original deadline a + L = 3.
    CHECK(b.task(victim).deadline == 3);
    CHECK(b.task(victim).arrival == 0);
    // Back in the queue and undecided: it gets a decision this cycle.
    CHECK(b.world->is_pending(victim, 0));
    CHECK(b.robot(0).queue == std::vector<TaskId>{victim});
    CHECK(b.world->postpone(victim) == MRTA_OK);
  });
  // One completion cancelled, one scheduled (the boss's, at t = 4).
  CHECK(b.kernel.pending() == events_before);
  // The boss finishes at 1 + 3 = 4; the victim restarts at t = 2 and runs
  // its full 4 cycles: done at t = 6, not at its old finish time 4.
  // (Robot 0 still holds the boss, 50 + 60 > 100, so it restarts on robot 1.)
  b.at(2, kDecide, [&] {
    CHECK(b.world->run(victim, 0, false) == MRTA_E_NO_FIT);
    CHECK(b.world->run(victim, 1, false) == MRTA_OK);
  });
  b.at(4, kSample, [&] {
    CHECK(b.task(boss).state == TaskState::Completed);
    CHECK(b.task(victim).state == TaskState::Running);
  });
  b.at(6, kLand, [&] { CHECK(b.task(victim).state == TaskState::Completed); });
  CHECK(b.log.has("t=4 complete task=1 robot=0"));
  CHECK(b.log.has("t=6 complete task=0 robot=1"));
  CHECK(b.log.count("complete task=0") == 1);
  CHECK(b.log.count("start task=0") == 2);
  CHECK(b.robot(0).cpu_running == 0);
}

TEST_CASE("world: an evicted task whose deadline has passed fails at once") {
  Bench b(with_laxity(1));
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const TaskId boss = b.arrive(2, test::task(0, 50, 50, 1));
  b.at(2, kDecide, [&] {
    // Deadline 0 + 1 = 1 < now = 2: evicted and failed in one go.
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    CHECK(b.task(victim).state == TaskState::Failed);
    CHECK(b.robot(0).queue.empty());
    CHECK(b.robot(0).running == std::vector<TaskId>{boss});
    CHECK(b.robot(0).cpu_running == 50);
  });
  CHECK(b.log.has("t=2 preempt task=0 robot=0"));
  CHECK(b.log.has("t=2 fail task=0 robot=0"));
  // The cancelled completion (t = 4) never fires.
  b.at(5, kSample, [] {});
  CHECK(b.log.count("complete task=0") == 0);
  CHECK(b.world->counts().failed == 1);
}

TEST_CASE("world: a task evicted exactly at its deadline may still start that cycle") {
  Bench b(with_laxity(1));
  const TaskId victim = b.arrive(0, test::task(0, 60, 60, 3));
  b.at(0, kDecide, [&] { REQUIRE(b.world->run(victim, 0, false) == MRTA_OK); });
  const TaskId boss = b.arrive(1, test::task(0, 50, 50, 1));
  b.at(1, kDecide, [&] {
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    // now = deadline = 1: not passed, so it is queued, and may start on
    // another robot at once (a .. a + L).
    CHECK(b.task(victim).state == TaskState::Queued);
    CHECK(b.world->run(victim, 1, false) == MRTA_OK);
    CHECK(b.task(victim).started == 1);
  });
}

TEST_CASE("world: eviction_plan when it already fits, and reservations cannot be evicted") {
  Bench b(kOneArea);
  const TaskId res_small = b.arrive(0, test::task(2, 50, 50, 3));
  const TaskId res_big = b.arrive(0, test::task(2, 20, 20, 3));
  const TaskId running = b.arrive(0, test::task(1, 30, 30, 3));
  const TaskId small = b.arrive(0, test::task(0, 10, 10, 1));
  const TaskId mid = b.arrive(0, test::task(0, 40, 40, 1));
  b.at(0, kDecide, [&] {
    const World::EvictionPlan already = b.world->eviction_plan(b.task(small), 1);
    CHECK(already.possible);
    CHECK(already.victims.empty());
    CHECK(already.freed == 0);
    REQUIRE(b.world->run(running, 1, false) == MRTA_OK);
    REQUIRE(b.world->reserve(res_small, 1, false) == MRTA_OK);  // 30 running + 50 reserved
    // 80 used + 40 > 100; evicting the running p3 task leaves 50 + 40 = 90.
    const World::EvictionPlan plan = b.world->eviction_plan(b.task(mid), 1);
    CHECK(plan.possible);
    CHECK(plan.victims == std::vector<TaskId>{running});
    CHECK(plan.freed == 60);
    REQUIRE(b.world->reserve(res_big, 1, false) == MRTA_OK);  // now 30 + 70 = 100
    // Evicting every running task leaves 70 reserved: 70 + 40 > 100.
    const World::EvictionPlan none = b.world->eviction_plan(b.task(mid), 1);
    CHECK_FALSE(none.possible);
    CHECK(none.victims.empty());
    CHECK(none.freed == 0);
    CHECK(b.world->run(mid, 1, true) == MRTA_E_NO_FIT);
    CHECK(b.task(running).state == TaskState::Running);
  });
}

// ------------------------------------------------------ areas and range (3) --

namespace {
std::string four_areas(const std::string& range) {
  return "cycles = 10\nwarmup = 0\nrobots = 5\n[areas]\ncount = 4\nmove_period = 0\n"
         "edges = [[0, 1], [1, 2]]\n[transfer]\nrange = " +
         range + "\n";
}
}  // namespace

TEST_CASE("world: hop distances follow the area edges, unreachable is -1") {
  Bench b(four_areas("\"area\""));
  // Path 0 - 1 - 2, area 3 isolated. Undirected.
  CHECK(b.world->hops(0, 0) == 0);
  CHECK(b.world->hops(0, 1) == 1);
  CHECK(b.world->hops(1, 0) == 1);
  CHECK(b.world->hops(0, 2) == 2);
  CHECK(b.world->hops(2, 0) == 2);
  CHECK(b.world->hops(1, 2) == 1);
  CHECK(b.world->hops(0, 3) == -1);
  CHECK(b.world->hops(3, 2) == -1);
  CHECK(b.world->hops(3, 3) == 0);
  CHECK(b.world->area_count() == 4);
}

TEST_CASE("world: the transfer range is a hop count: area = 0, N hops, all = unbounded") {
  // Robots 0..4 placed in areas 0, 0, 1, 2, 3.
  const auto place = [](Bench& b) {
    b.at(0, kMove, [&] {
      b.world->move(1, 0);
      b.world->move(2, 1);
      b.world->move(3, 2);
      b.world->move(4, 3);
    });
    CHECK(b.robot(0).area == 0);  // everyone starts in area 0
  };
  using V = std::vector<int>;
  SUBCASE("area") {
    Bench b(four_areas("\"area\""));
    place(b);
    CHECK(b.world->robots_in_range(0) == V{1});
    CHECK(b.world->robots_in_range(2) == V{});
    CHECK(b.world->in_range(0, 1));
    CHECK_FALSE(b.world->in_range(0, 2));
  }
  SUBCASE("1 hop") {
    Bench b(four_areas("1"));
    place(b);
    CHECK(b.world->robots_in_range(0) == V{1, 2});
    CHECK(b.world->robots_in_range(2) == V{0, 1, 3});
    CHECK(b.world->robots_in_range(4) == V{});
  }
  SUBCASE("2 hops") {
    Bench b(four_areas("2"));
    place(b);
    CHECK(b.world->robots_in_range(0) == V{1, 2, 3});
    CHECK_FALSE(b.world->in_range(0, 4));  // unreachable stays out of any finite range
  }
  SUBCASE("all") {
    Bench b(four_areas("\"all\""));
    place(b);
    CHECK(b.world->robots_in_range(0) == V{1, 2, 3, 4});
    CHECK(b.world->robots_in_range(4) == V{0, 1, 2, 3});
  }
}

TEST_CASE("world: without edges areas are disconnected, so only 'all' crosses them") {
  Bench b(
      "cycles = 10\nwarmup = 0\nrobots = 2\n[areas]\ncount = 3\nmove_period = 0\n"
      "[transfer]\nrange = 5\n");
  b.at(0, kMove, [&] { b.world->move(1, 2); });
  CHECK(b.world->hops(0, 2) == -1);
  CHECK_FALSE(b.world->in_range(0, 1));
  Bench all(
      "cycles = 10\nwarmup = 0\nrobots = 2\n[areas]\ncount = 3\nmove_period = 0\n"
      "[transfer]\nrange = \"all\"\n");
  all.at(0, kMove, [&] { all.world->move(1, 2); });
  CHECK(all.world->in_range(0, 1));
}

TEST_CASE("world: ranges and hops agree with an all-pairs reference on random area graphs") {
  // The world keeps no count x count matrix: it searches the area graph
  // within the range and lists the robots per area. The reference here is
  // the matrix it replaced (Floyd-Warshall over the same edges), and the
  // robots in range a scan of every robot.
  std::mt19937_64 rng(0xa2ea5);
  for (int trial = 0; trial < 60; ++trial) {
    const int areas = 1 + static_cast<int>(rng() % 12);
    const int robots = 1 + static_cast<int>(rng() % 15);
    std::vector<std::pair<int, int>> edges;
    const int n_edges = static_cast<int>(rng() % static_cast<unsigned>(2 * areas));
    std::string edge_text;
    for (int e = 0; e < n_edges; ++e) {
      const int a = static_cast<int>(rng() % static_cast<unsigned>(areas));
      const int b = static_cast<int>(rng() % static_cast<unsigned>(areas));
      edges.emplace_back(a, b);
      edge_text += (e > 0 ? ", [" : "[") + std::to_string(a) + ", " + std::to_string(b) + "]";
    }
    const int range = static_cast<int>(rng() % 5) - 1;  // -1 for "all"
    CAPTURE(trial);
    CAPTURE(range);
    Bench b("cycles = 10\nwarmup = 0\nrobots = " + std::to_string(robots) +
            "\n[areas]\ncount = " + std::to_string(areas) + "\nmove_period = 0\nedges = [" +
            edge_text + "]\n[transfer]\nrange = " +
            (range < 0 ? std::string("\"all\"") : std::to_string(range)) + "\n");
    constexpr int kFar = 1 << 20;
    std::vector<std::vector<int>> reference(
        static_cast<std::size_t>(areas), std::vector<int>(static_cast<std::size_t>(areas), kFar));
    const auto at = [&](int a, int c) -> int& {
      return reference[static_cast<std::size_t>(a)][static_cast<std::size_t>(c)];
    };
    for (int a = 0; a < areas; ++a) {
      at(a, a) = 0;
    }
    for (const auto& [a, c] : edges) {
      at(a, c) = std::min(at(a, c), 1);
      at(c, a) = std::min(at(c, a), 1);
    }
    for (int k = 0; k < areas; ++k) {
      for (int a = 0; a < areas; ++a) {
        for (int c = 0; c < areas; ++c) {
          at(a, c) = std::min(at(a, c), at(a, k) + at(k, c));
        }
      }
    }
    for (int a = 0; a < areas; ++a) {
      for (int c = 0; c < areas; ++c) {
        CHECK(b.world->hops(a, c) == (at(a, c) == kFar ? -1 : at(a, c)));
      }
    }
    // Several rounds of moves, some robots staying, then every query.
    for (int round = 0; round < 4; ++round) {
      for (int r = 0; r < robots; ++r) {
        if (rng() % 3 != 0) {
          b.world->move(r, static_cast<int>(rng() % static_cast<unsigned>(areas)));
        }
      }
      for (int area = 0; area < areas; ++area) {
        std::vector<int> expected;
        for (int r = 0; r < robots; ++r) {
          if (b.robot(r).area == area) {
            expected.push_back(r);
          }
        }
        CHECK(b.world->robots_in_area(area) == expected);
      }
      for (int r = 0; r < robots; ++r) {
        std::vector<int> expected;
        for (int other = 0; other < robots; ++other) {
          const int distance = at(b.robot(r).area, b.robot(other).area);
          const bool reach = range < 0 || distance <= range;
          CHECK(b.world->in_range(r, other) == reach);
          if (other != r && reach) {
            expected.push_back(other);
          }
        }
        CHECK(b.world->robots_in_range(r) == expected);
      }
    }
  }
}

TEST_CASE("world: 100,000 areas on a path, with no count x count structure") {
  // 10^10 hop entries would not fit; the search visits what is in range.
  Scenario scenario = test::scenario_from("robots = 4\n[transfer]\nrange = 3\n");
  scenario.n_areas = 100000;
  scenario.area_probabilities.assign(100000, 1.0 / 100000);
  for (int a = 0; a + 1 < scenario.n_areas; ++a) {
    scenario.area_edges.emplace_back(a, a + 1);
  }
  EventQueue kernel;
  World world(scenario, kernel);
  CHECK(world.hops(0, 99999) == 99999);
  CHECK(world.hops(70000, 69997) == 3);
  world.move(0, 50000);
  world.move(1, 50003);
  world.move(2, 49996);
  world.move(3, 50004);
  CHECK(world.robots_in_range(0) == std::vector<int>{1});
  CHECK(world.robots_in_range(1) == std::vector<int>{0, 3});
  CHECK(world.robots_in_area(50000) == std::vector<int>{0});
  CHECK(world.robots_in_area(0).empty());
  CHECK_FALSE(world.in_range(0, 2));
}

TEST_CASE("world: robots start in robots.start_area") {
  Bench b("cycles = 10\nwarmup = 0\n[robots]\ncount = 2\nstart_area = 2\n");
  CHECK(b.robot(0).area == 2);
  CHECK(b.robot(1).area == 2);
}

// ----------------------------------------------------------- invariants --

TEST_CASE("world: check_invariants and counts agree on a sequence of valid states") {
  Bench b(kOneArea);
  CHECK_NOTHROW(b.world->check_invariants());
  std::vector<TaskId> ids;
  for (int i = 0; i < 6; ++i) {
    ids.push_back(b.arrive(0, test::task(i % 3, 30, 30, 1 + i % 3, 2)));
  }
  b.at(0, kDecide, [&] {
    b.world->run(ids[0], 0, false);
    b.world->reserve(ids[1], 0, false);
    b.world->run(ids[2], 2, false);
    b.world->postpone_undecided();
  });
  World::Counts c = b.world->counts();
  CHECK(c.arrived == 6);
  CHECK(c.running == 2);
  CHECK(c.reserved == 1);
  CHECK(c.queued == 3);
  CHECK(c.queued + c.reserved + c.running + c.completed + c.failed == c.arrived);
  // Drive a few cycles of local-like decisions and check after each.
  for (Time t = 1; t < 6; ++t) {
    b.at(t, kDecide, [&] {
      for (int r = 0; r < 3; ++r) {
        const std::vector<TaskId> queue = b.robot(r).queue;
        for (const TaskId id : queue) {
          if (b.world->is_pending(id, r)) {
            if (b.world->run(id, r, false) != MRTA_OK) {
              b.world->postpone(id);
            }
          }
        }
      }
    });
  }
  c = b.world->counts();
  CHECK(c.queued + c.reserved + c.running + c.completed + c.failed == 6);
  // Exec 2, all fit by t = 1 (see the loads above): all six completed.
  CHECK(c.completed == 6);
}

TEST_CASE("world: memory follows the tasks alive, not the run's history") {
  // Model 8 counts every finished task; the world keeps only the ones alive.
  Bench b(kOneArea);
  std::vector<TaskId> ids;
  constexpr Time kCycles = 2000;
  for (Time t = 0; t < kCycles; ++t) {
    // Two tasks per cycle: one runs for a cycle, the other fails at once
    // (laxity 2: postponed twice, then failed).
    const TaskId run = b.arrive(t, test::task(0, 10, 10, 1, 1));
    const TaskId wait = b.arrive(t, test::task(1, 200, 10, 1, 1));
    ids.push_back(run);
    ids.push_back(wait);
    b.at(t, kDecide, [&] {
      CHECK(b.world->run(run, 0, false) == MRTA_OK);
      CHECK(b.world->run(wait, 1, false) == MRTA_E_NO_FIT);
      b.world->postpone_undecided();
    });
  }
  // Ids stay the arrival order, whatever slot a task uses.
  for (std::size_t i = 0; i < ids.size(); ++i) {
    CHECK(ids[i] == i);
  }
  const World::Counts c = b.world->counts();
  CHECK(c.arrived == 2 * kCycles);
  CHECK(c.queued + c.reserved + c.running + c.completed + c.failed == c.arrived);
  // At most: the last cycle's two, its running one, and three waiting tasks.
  CHECK(b.world->tasks_alive() <= 6);
  CHECK(b.world->task_slots() <= 8);
  // A finished task is no longer known: it is no pending task anywhere.
  CHECK_FALSE(b.world->has_task(ids.front()));
  CHECK(b.world->finished(ids.front()));
  CHECK_FALSE(b.world->finished(ids.back() + 1));  // never arrived
  CHECK_FALSE(b.world->is_pending(ids.front(), 0));
  CHECK(b.world->run(ids.front(), 0, false) == MRTA_E_NOT_PENDING);
  CHECK(b.log.finished.at(ids.front()).state == TaskState::Completed);
  CHECK(b.log.finished.at(ids[1]).state == TaskState::Failed);
}

// ------------------------------------------------- through simulate() --

TEST_CASE("world via simulate: a task arriving on a full robot under local waits, then fails") {
  const Scenario scenario = test::scenario_from(R"(
cycles = 10
warmup = 0
robots = 2
[areas]
count = 1
move_period = 0
[tasks]
laxity = 3
)");
  Trace trace = test::empty_trace(scenario);
  // Robot 1: a 100/100 task running 0..7 (exec 8) blocks a 10/10 one that
  // arrives at t = 1 with deadline 4; it is postponed at 1, 2, 3 and fails at
  // 4. The robot 0 next door is empty, but local never transfers.
  trace.arrivals[0] = {test::task(1, 100, 100, 2, 8)};
  trace.arrivals[1] = {test::task(1, 10, 10, 1)};
  const auto outcome = test::run_allocator(scenario, trace, "local");
  CHECK(outcome.logged("t=0 start task=0 robot=1 prio=2"));
  for (int t = 1; t <= 3; ++t) {
    CHECK(outcome.logged("t=" + std::to_string(t) + " postpone task=1 robot=1 prio=1"));
  }
  CHECK(outcome.logged("t=4 fail task=1 robot=1 prio=1"));
  CHECK(outcome.logged("t=8 complete task=0 robot=1 prio=2"));
  CHECK(outcome.result.summary.completed == 1);
  CHECK(outcome.result.summary.failed == 1);
  CHECK(outcome.result.summary.pending_at_end == 0);
  CHECK(outcome.result.summary.transfers_succeeded == 0);
}
