// The discrete-event kernel (model section 1): a queue ordered by
// (time, phase, sequence) with cancellation.
#include <doctest/doctest.h>

#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernel.hpp"

using mrta::EventId;
using mrta::EventQueue;
using mrta::Time;

namespace {

// Records "time/phase/label" for every handler that runs.
struct Recorder {
  EventQueue& queue;
  std::vector<std::string> runs;

  EventId add(Time time, int phase, const std::string& label) {
    return queue.schedule(time, phase, [this, label] {
      runs.push_back(std::to_string(queue.now()) + "/" + std::to_string(queue.phase()) + "/" +
                     label);
    });
  }
};

}  // namespace

TEST_CASE("kernel: events run in (time, phase, sequence) order, not insertion order") {
  EventQueue queue;
  Recorder rec{queue, {}};
  // Scheduled deliberately out of order: the key decides, time first, then
  // phase, then the order of scheduling.
  rec.add(2, 0, "c");
  rec.add(1, 5, "b");
  rec.add(1, 0, "a");
  rec.add(0, 3, "x");
  rec.add(2, 0, "d");  // same key as "c", scheduled later: runs after it
  rec.add(1, 2, "m");
  CHECK(queue.pending() == 6);
  queue.run_until(100);
  const std::vector<std::string> expected = {"0/3/x", "1/0/a", "1/2/m", "1/5/b", "2/0/c", "2/0/d"};
  CHECK(rec.runs == expected);
  CHECK(queue.empty());
  CHECK(queue.pending() == 0);
  // The clock stays at the last event run.
  CHECK(queue.now() == 2);
  CHECK(queue.phase() == 0);
}

TEST_CASE("kernel: same (time, phase) runs FIFO, also for events added by a handler") {
  EventQueue queue;
  std::vector<int> order;
  for (int i = 0; i < 50; ++i) {
    queue.schedule(3, 1, [&order, i] { order.push_back(i); });
  }
  // A handler scheduling into its own (time, phase) gets a later sequence, so
  // it runs after everything already queued there (SimPy-like semantics).
  queue.schedule(3, 1, [&] { queue.schedule(3, 1, [&order] { order.push_back(1000); }); });
  queue.run_until(4);
  REQUIRE(order.size() == 51);
  for (int i = 0; i < 50; ++i) {
    CHECK(order[static_cast<std::size_t>(i)] == i);
  }
  CHECK(order.back() == 1000);
}

TEST_CASE("kernel: a handler may schedule a later phase of the current time") {
  EventQueue queue;
  std::vector<std::string> order;
  queue.schedule(5, 1, [&] {
    order.emplace_back("land");
    queue.schedule(5, 4, [&] { order.emplace_back("decide"); });
    queue.schedule(6, 0, [&] { order.emplace_back("finish@6"); });
  });
  queue.schedule(5, 3, [&] { order.emplace_back("arrive"); });
  queue.run_until(10);
  const std::vector<std::string> expected = {"land", "arrive", "decide", "finish@6"};
  CHECK(order == expected);
}

TEST_CASE("kernel: step runs exactly one live event and reports an empty queue") {
  EventQueue queue;
  int runs = 0;
  CHECK_FALSE(queue.step());
  queue.schedule(0, 0, [&] { ++runs; });
  queue.schedule(1, 0, [&] { ++runs; });
  CHECK(queue.step());
  CHECK(runs == 1);
  CHECK(queue.now() == 0);
  CHECK(queue.step());
  CHECK(runs == 2);
  CHECK(queue.now() == 1);
  CHECK_FALSE(queue.step());
  CHECK(runs == 2);
}

TEST_CASE("kernel: cancel removes the event, a second cancel returns false") {
  EventQueue queue;
  bool ran_a = false;
  bool ran_b = false;
  const EventId a = queue.schedule(1, 0, [&] { ran_a = true; });
  queue.schedule(1, 0, [&] { ran_b = true; });
  CHECK(a != 0);  // 0 never names an event
  CHECK(queue.pending() == 2);
  CHECK(queue.cancel(a));
  CHECK(queue.pending() == 1);
  CHECK_FALSE(queue.cancel(a));
  CHECK(queue.pending() == 1);
  queue.run_until(10);
  CHECK_FALSE(ran_a);  // a cancelled handler never runs
  CHECK(ran_b);
  // Still false after the tombstone was popped and its slot released.
  CHECK_FALSE(queue.cancel(a));
}

TEST_CASE("kernel: cancel after the event ran returns false") {
  EventQueue queue;
  int runs = 0;
  const EventId id = queue.schedule(0, 0, [&] { ++runs; });
  CHECK(queue.step());
  CHECK(runs == 1);
  CHECK_FALSE(queue.cancel(id));
  CHECK(queue.empty());
}

TEST_CASE("kernel: cancel of id 0 or of an unknown slot returns false") {
  EventQueue queue;
  queue.schedule(0, 0, [] {});
  CHECK_FALSE(queue.cancel(0));
  CHECK_FALSE(queue.cancel((EventId{1} << 32U) | 12345U));  // slot never allocated
  CHECK(queue.pending() == 1);
}

TEST_CASE("kernel: a stale id never cancels the event that reuses its slot") {
  EventQueue queue;
  int old_runs = 0;
  int new_runs = 0;
  SUBCASE("slot released after running") {
    const EventId old_id = queue.schedule(0, 0, [&] { ++old_runs; });
    queue.run_until(1);
    // The slot is free again: the next event takes it, with a new generation.
    const EventId new_id = queue.schedule(2, 0, [&] { ++new_runs; });
    CHECK((new_id & 0xffffffffU) == (old_id & 0xffffffffU));  // same slot reused
    CHECK(new_id != old_id);
    CHECK_FALSE(queue.cancel(old_id));
    CHECK(queue.pending() == 1);
    queue.run_until(3);
    CHECK(old_runs == 1);
    CHECK(new_runs == 1);
  }
  SUBCASE("slot released after cancellation") {
    const EventId old_id = queue.schedule(1, 0, [&] { ++old_runs; });
    CHECK(queue.cancel(old_id));
    // Popping the tombstone releases the slot.
    queue.schedule(0, 0, [] {});
    queue.run_until(2);
    const EventId new_id = queue.schedule(3, 0, [&] { ++new_runs; });
    CHECK(new_id != old_id);
    CHECK_FALSE(queue.cancel(old_id));
    queue.run_until(4);
    CHECK(old_runs == 0);
    CHECK(new_runs == 1);
  }
}

TEST_CASE("kernel: a handler can cancel a later event of the same cycle") {
  EventQueue queue;
  bool victim_ran = false;
  EventId victim = 0;
  queue.schedule(1, 0, [&] { CHECK(queue.cancel(victim)); });
  victim = queue.schedule(1, 4, [&] { victim_ran = true; });
  queue.run_until(2);
  CHECK_FALSE(victim_ran);
  CHECK(queue.empty());
}

TEST_CASE("kernel: scheduling in the past throws") {
  EventQueue queue;
  queue.schedule(5, 2, [] {});
  queue.run_until(6);
  REQUIRE(queue.now() == 5);
  REQUIRE(queue.phase() == 2);
  // Earlier time, or the same time at an earlier phase than the one just run.
  CHECK_THROWS_AS(queue.schedule(4, 9, [] {}), std::logic_error);
  CHECK_THROWS_AS(queue.schedule(5, 1, [] {}), std::logic_error);
  // The same (time, phase) and anything later are fine.
  CHECK_NOTHROW(queue.schedule(5, 2, [] {}));
  CHECK_NOTHROW(queue.schedule(5, 3, [] {}));
  CHECK_NOTHROW(queue.schedule(6, 0, [] {}));
  CHECK(queue.pending() == 3);
}

TEST_CASE("kernel: scheduling in the past from inside a handler throws out of step") {
  EventQueue queue;
  queue.schedule(3, 4, [&] { queue.schedule(3, 0, [] {}); });
  CHECK_THROWS_AS(queue.step(), std::logic_error);
}

TEST_CASE("kernel: run_until runs every event before end and none at or after it") {
  EventQueue queue;
  Recorder rec{queue, {}};
  rec.add(0, 5, "a");
  rec.add(4, 5, "b");
  rec.add(5, 0, "c");  // time == end: must not run
  rec.add(7, 0, "d");
  queue.run_until(5);
  const std::vector<std::string> first = {"0/5/a", "4/5/b"};
  CHECK(rec.runs == first);
  CHECK(queue.now() == 4);
  CHECK(queue.pending() == 2);
  // Calling again with the same end is a no-op.
  queue.run_until(5);
  CHECK(rec.runs == first);
  // Continuing later picks the rest up in order.
  queue.run_until(8);
  const std::vector<std::string> all = {"0/5/a", "4/5/b", "5/0/c", "7/0/d"};
  CHECK(rec.runs == all);
  CHECK(queue.empty());
}

TEST_CASE("kernel: run_until skips tombstones at the head without running past end") {
  EventQueue queue;
  bool late_ran = false;
  const EventId early = queue.schedule(1, 0, [] { FAIL("cancelled event ran"); });
  queue.schedule(9, 0, [&] { late_ran = true; });
  CHECK(queue.cancel(early));
  queue.run_until(5);
  CHECK_FALSE(late_ran);
  CHECK(queue.pending() == 1);
  // Nothing ran, so the clock has not moved.
  CHECK(queue.now() == 0);
  queue.run_until(10);
  CHECK(late_ran);
}

TEST_CASE("kernel: handlers chaining events one cycle ahead run until end exactly") {
  // The host schedules cycle t+1 from cycle t's last phase; run_until(T)
  // must run cycles 0..T-1 and stop.
  EventQueue queue;
  std::vector<Time> cycles;
  std::function<void(Time)> cycle = [&](Time t) {
    queue.schedule(t, 5, [&, t] {
      cycles.push_back(t);
      cycle(t + 1);
    });
  };
  cycle(0);
  queue.run_until(10);
  REQUIRE(cycles.size() == 10);
  CHECK(cycles.front() == 0);
  CHECK(cycles.back() == 9);
  CHECK(queue.pending() == 1);  // cycle 10 scheduled, not run
}

TEST_CASE("kernel: the calendar runs in exactly a heap's (time, phase, sequence) order") {
  // Random schedules from inside handlers, near (in the window) and far
  // (beyond it, up to several growths and the far heap), same-time later
  // phases, typed and std::function events, and cancellations, checked
  // event by event against a plain list ordered by the full key.
  struct Expected {
    mrta::EventKey key;
    EventId id;
    bool live;
  };
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    EventQueue queue;
    std::mt19937_64 random(seed);
    std::vector<Expected> expected;
    std::uint64_t sequence = 0;
    std::size_t runs = 0;
    bool in_order = true;
    const auto draw = [&](std::uint64_t n) { return random() % n; };
    std::function<void(std::uint64_t)> ran;
    struct Typed {
      std::function<void(std::uint64_t)>* ran;
      static void call(void* self, std::uint64_t index) {
        (*static_cast<Typed*>(self)->ran)(index);
      }
    } typed{&ran};
    const auto add = [&](Time time, int phase) {
      const std::uint64_t index = expected.size();
      const EventId id = draw(2) == 0 ? queue.schedule(time, phase, &Typed::call, &typed, index)
                                      : queue.schedule(time, phase, [&ran, index] { ran(index); });
      expected.push_back(Expected{mrta::EventKey{time, phase, sequence++}, id, true});
    };
    ran = [&](std::uint64_t index) {
      ++runs;
      // The event run must be the first live one by the full key.
      const Expected* first = nullptr;
      for (const Expected& e : expected) {
        if (e.live && (first == nullptr || e.key < first->key)) {
          first = &e;
        }
      }
      in_order = in_order && first == &expected[index] && queue.now() == first->key.time &&
                 queue.phase() == first->key.phase;
      expected[index].live = false;
      if (expected.size() > 3000) {
        return;  // let the queue drain
      }
      for (std::uint64_t k = draw(4); k > 0; --k) {
        const std::uint64_t kind = draw(10);
        const Time ahead = kind < 2   ? 0
                           : kind < 7 ? static_cast<Time>(draw(8))
                           : kind < 9 ? static_cast<Time>(draw(40))
                                      : static_cast<Time>(500 + draw(3000));
        const int phase =
            ahead == 0 ? queue.phase() + static_cast<int>(draw(3)) : static_cast<int>(draw(6));
        add(queue.now() + ahead, phase);
      }
      if (draw(4) == 0) {
        Expected& victim = expected[draw(expected.size())];
        CHECK(queue.cancel(victim.id) == victim.live);
        victim.live = false;
      }
    };
    for (int i = 0; i < 10; ++i) {
      add(static_cast<Time>(draw(5)), static_cast<int>(draw(6)));
    }
    queue.run_until(1'000'000);
    CHECK(in_order);
    CHECK(queue.empty());
    CHECK(runs > 1000);
    std::size_t cancelled = 0;
    for (const Expected& e : expected) {
      cancelled += e.live ? 1 : 0;
    }
    CHECK(cancelled == 0);
  }
}
