// The bid function of model 6.2 (plugins/common/bid.hpp), branch by branch,
// with the boundary values where the strict comparisons matter.
#include <doctest/doctest.h>

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "../../plugins/common/bid.hpp"

using mrta::bid::Branch;
using mrta::bid::Load;
using mrta::bid::Need;

namespace {

// Running load by priority: {p1 cpu, p1 mem, p2 cpu, p2 mem, p3 cpu, p3 mem}.
Load load(double c1, double m1, double c2, double m2, double c3, double m3) {
  Load l;
  l.cpu = {c1, c2, c3};
  l.mem = {m1, m2, m3};
  return l;
}

struct Row {
  const char* what;
  double free_cpu, free_mem;
  Load active;
  Need task;
  bool preemptive;
  Branch branch;
  double value;
};

}  // namespace

TEST_CASE("bid function: every branch and the strict boundaries") {
  const Load none = load(0, 0, 0, 0, 0, 0);
  const std::vector<Row> rows = {
      // First branch: Rc > cpu and Rm > mem, bid = Rc + Rm.
      {"fits strictly", 50, 60, none, {40, 40, 3}, false, Branch::free, 110},
      {"fits strictly, preemptive flag changes nothing",
       50,
       60,
       load(30, 30, 0, 0, 10, 10),
       {40, 40, 1},
       true,
       Branch::free,
       110},
      {"cpu exactly equal: no bid (strict)", 40, 60, none, {40, 40, 3}, false, Branch::none, -2},
      {"mem exactly equal: no bid (strict)", 60, 40, none, {40, 40, 2}, false, Branch::none, -2},
      {"just above on both", 40.5, 40.5, none, {40, 40, 1}, false, Branch::free, 81},
      // Non-preemptive auction never uses the other branches.
      {"priority 1 without the preemptive flag",
       20,
       20,
       load(0, 0, 50, 50, 30, 30),
       {60, 60, 1},
       false,
       Branch::none,
       -2},
      {"priority 2 without the preemptive flag",
       10,
       10,
       load(0, 0, 0, 0, 80, 80),
       {45, 45, 2},
       false,
       Branch::none,
       -2},
      // Second branch: priority 1 displacing priorities 2 and 3.
      // Rc + (A2 + A3) cpu = 20 + 50 = 70 > 60; same for mem;
      // bid = 20 + 20 - (A1 cpu + mem = 30 + 30) = -20.
      {"priority 1 displaces 2 and 3",
       20,
       20,
       load(30, 30, 20, 20, 30, 30),
       {60, 60, 1},
       true,
       Branch::preempt_high,
       -20},
      {"priority 1, no priority-1 load: bid = Rc + Rm",
       10,
       30,
       load(0, 0, 40, 0, 40, 40),
       {60, 50, 1},
       true,
       Branch::preempt_high,
       40},
      {"priority 1, cpu sum exactly equal: no bid",
       10,
       20,
       load(0, 0, 50, 40, 0, 0),
       {60, 50, 1},
       true,
       Branch::none,
       -2},
      {"priority 1, mem sum exactly equal: no bid",
       20,
       10,
       load(0, 0, 40, 40, 10, 0),
       {60, 50, 1},
       true,
       Branch::none,
       -2},
      {"priority 1, only cpu would fit: no bid",
       20,
       20,
       load(0, 0, 50, 10, 0, 0),
       {60, 40, 1},
       true,
       Branch::none,
       -2},
      {"priority 1 never displaces priority 1",
       10,
       10,
       load(80, 80, 0, 0, 0, 0),
       {30, 30, 1},
       true,
       Branch::none,
       -2},
      // Third branch: priority 2 displacing priority 3 only.
      // Rc + A3 cpu = 10 + 40 = 50 > 45; bid = 20 - (A1 + A2 = 40 + 60) = -80.
      {"priority 2 displaces 3",
       10,
       10,
       load(20, 20, 30, 30, 40, 40),
       {45, 45, 2},
       true,
       Branch::preempt_medium,
       -80},
      {"priority 2, A3 exactly enough: no bid",
       10,
       10,
       load(0, 0, 0, 0, 35, 35),
       {45, 45, 2},
       true,
       Branch::none,
       -2},
      {"priority 2 never displaces priority 2",
       10,
       10,
       load(0, 0, 50, 50, 0, 0),
       {20, 20, 2},
       true,
       Branch::none,
       -2},
      {"priority 2 never displaces priority 1",
       10,
       10,
       load(50, 50, 0, 0, 0, 0),
       {20, 20, 2},
       true,
       Branch::none,
       -2},
      // Priority 3 has no preemptive branch.
      {"priority 3 never displaces",
       10,
       10,
       load(0, 0, 0, 0, 80, 80),
       {20, 20, 3},
       true,
       Branch::none,
       -2},
  };
  for (const Row& row : rows) {
    CAPTURE(std::string(row.what));
    const mrta::bid::Bid bid =
        mrta::bid::evaluate(row.free_cpu, row.free_mem, row.active, row.task, row.preemptive);
    CHECK(bid.branch == row.branch);
    CHECK(bid.value == doctest::Approx(row.value));
    CHECK(bid.from_branch() == (row.branch != Branch::none));
    CHECK(bid.preemptive() ==
          (row.branch == Branch::preempt_high || row.branch == Branch::preempt_medium));
    // The lazy form gives the same bid, and sums the running tasks only
    // when the task does not fit in the free resources and a preemptive
    // branch of its priority exists.
    int asked = 0;
    const mrta::bid::Bid lazy = mrta::bid::evaluate_with(
        row.free_cpu, row.free_mem,
        [&] {
          ++asked;
          return row.active;
        },
        row.task, row.preemptive);
    CHECK(lazy.branch == bid.branch);
    CHECK(lazy.value == bid.value);
    const bool fits = row.free_cpu > row.task.cpu && row.free_mem > row.task.mem;
    const bool needs_load = !fits && row.preemptive && row.task.priority <= 2;
    CHECK(asked == (needs_load ? 1 : 0));
  }
}

namespace {

mrta_answer answer_of(int robot, int kind, double value) {
  mrta_answer answer{};
  answer.robot = robot;
  answer.kind = kind;
  answer.value = value;
  return answer;
}

}  // namespace

TEST_CASE("the highest valid bid wins, and ties are drawn once in answer order") {
  using mrta::bid::Validity;
  const std::vector<mrta_answer> answers = {
      answer_of(0, MRTA_ANSWER_BID, 5),    answer_of(1, MRTA_ANSWER_NO_BID, 99),
      answer_of(2, MRTA_ANSWER_BID, 7),    answer_of(3, MRTA_ANSWER_BID, -3),
      answer_of(4, MRTA_ANSWER_BID, 7),    answer_of(5, MRTA_ANSWER_BID, 7),
      answer_of(6, MRTA_ANSWER_DECLINE, 7)};
  std::vector<std::size_t> draws;
  for (std::size_t pick = 0; pick < 3; ++pick) {
    const mrta_answer* winner =
        mrta::bid::highest_valid(answers, Validity::any_branch, [&](std::size_t n) {
          draws.push_back(n);
          return pick;
        });
    REQUIRE(winner != nullptr);
    // The three tied bids of 7, robots 2, 4 and 5, in answer order.
    CHECK(winner->robot == std::vector<int>{2, 4, 5}[pick]);
  }
  CHECK(draws == std::vector<std::size_t>{3, 3, 3});

  // A single best bid draws nothing.
  const std::vector<mrta_answer> one = {answer_of(0, MRTA_ANSWER_BID, 1),
                                        answer_of(1, MRTA_ANSWER_BID, 2)};
  const auto never = [](std::size_t) -> std::size_t {
    FAIL("no draw without a tie");
    return 0;
  };
  const mrta_answer* single = mrta::bid::highest_valid(one, Validity::any_branch, never);
  REQUIRE(single != nullptr);
  CHECK(single->robot == 1);

  // Bids of -2 and below count under any_branch only.
  const std::vector<mrta_answer> low = {answer_of(0, MRTA_ANSWER_BID, -2),
                                        answer_of(1, MRTA_ANSWER_BID, -5)};
  const mrta_answer* any = mrta::bid::highest_valid(low, Validity::any_branch, never);
  REQUIRE(any != nullptr);
  CHECK(any->robot == 0);
  CHECK(mrta::bid::highest_valid(low, Validity::above_sentinel, never) == nullptr);
  CHECK(mrta::bid::highest_valid(std::span<const mrta_answer>{}, Validity::any_branch, never) ==
        nullptr);
}

TEST_CASE("bid validity: any_branch keeps bids of -2 and below, above_sentinel drops them") {
  using mrta::bid::Validity;
  // A preemptive bid of exactly -2: Rc + Rm = 2, A1 holds 2 + 2.
  const mrta::bid::Bid at_sentinel =
      mrta::bid::evaluate(1, 1, load(2, 2, 0, 0, 30, 30), {20, 20, 1}, true);
  REQUIRE(at_sentinel.branch == Branch::preempt_high);
  REQUIRE(at_sentinel.value == doctest::Approx(-2.0));
  CHECK(mrta::bid::is_valid(at_sentinel, Validity::any_branch));
  CHECK_FALSE(mrta::bid::is_valid(at_sentinel, Validity::above_sentinel));

  const mrta::bid::Bid below =
      mrta::bid::evaluate(10, 10, load(20, 20, 30, 30, 40, 40), {45, 45, 2}, true);
  REQUIRE(below.value == doctest::Approx(-80.0));
  CHECK(mrta::bid::is_valid(below, Validity::any_branch));
  CHECK_FALSE(mrta::bid::is_valid(below, Validity::above_sentinel));

  const mrta::bid::Bid just_above =
      mrta::bid::evaluate(1, 1, load(1.5, 1.5, 0, 0, 30, 30), {20, 20, 1}, true);
  REQUIRE(just_above.value == doctest::Approx(-1.0));
  CHECK(mrta::bid::is_valid(just_above, Validity::above_sentinel));

  // The last branch is never valid, under either rule.
  const mrta::bid::Bid no_bid = mrta::bid::evaluate(5, 5, Load{}, {20, 20, 3}, true);
  CHECK_FALSE(mrta::bid::is_valid(no_bid, Validity::any_branch));
  CHECK_FALSE(mrta::bid::is_valid(no_bid, Validity::above_sentinel));

  CHECK(mrta::bid::parse_validity("any_branch") == Validity::any_branch);
  CHECK(mrta::bid::parse_validity("above_sentinel") == Validity::above_sentinel);
  CHECK_THROWS_AS((void)mrta::bid::parse_validity("highest"), std::invalid_argument);
}

TEST_CASE("bid answers carry the kind, the value and the preemptive flag") {
  const mrta_answer free = mrta::bid::to_answer({150, Branch::free});
  CHECK(free.kind == MRTA_ANSWER_BID);
  CHECK(free.value == 150);
  CHECK(free.flags == 0u);
  const mrta_answer high = mrta::bid::to_answer({-20, Branch::preempt_high});
  CHECK(high.kind == MRTA_ANSWER_BID);
  CHECK(high.value == -20);
  CHECK(high.flags == MRTA_ANSWER_PREEMPTIVE);
  const mrta_answer medium = mrta::bid::to_answer({-80, Branch::preempt_medium});
  CHECK(medium.flags == MRTA_ANSWER_PREEMPTIVE);
  const mrta_answer none = mrta::bid::to_answer({});
  CHECK(none.kind == MRTA_ANSWER_NO_BID);
  CHECK(none.value == -2);
}

TEST_CASE("running load is summed per priority") {
  const auto running_task = [](double cpu, double mem, int priority) {
    mrta_task task{};
    task.cpu = cpu;
    task.mem = mem;
    task.priority = priority;
    return task;
  };
  std::vector<mrta_task> running = {running_task(10, 15, 1), running_task(20, 5, 3),
                                    running_task(5, 5, 3), running_task(30, 35, 2)};
  const Load l = mrta::bid::load_of(running);
  CHECK(l.cpu[0] == 10);
  CHECK(l.mem[0] == 15);
  CHECK(l.cpu[1] == 30);
  CHECK(l.mem[1] == 35);
  CHECK(l.cpu[2] == 25);
  CHECK(l.mem[2] == 10);
  running[3].priority = 4;
  CHECK_THROWS_AS((void)mrta::bid::load_of(running), std::invalid_argument);
}
