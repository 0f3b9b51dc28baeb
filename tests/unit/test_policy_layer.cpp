// The header-only C++ layer (mrta/policy.hpp) over the C table.
#include <doctest/doctest.h>
#include <mrta/policy.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "plugin.hpp"
#include "support.hpp"
#include "trace.hpp"

using namespace mrta;

TEST_CASE("policy.hpp: an offer answered by more robots than the first buffer holds") {
  // 70 robots in one area, transfers reach all of them: robot 0's auction of
  // task 1 gets 69 answers, more than the 16 Turn::offer first asks for.
  // Robot 69 has twice the capacity, so its bid (200 + 200 free) is the one
  // highest bid; it must win, which it can only if all 69 answers are read.
  std::string cpu = "[";
  for (int r = 0; r < 70; ++r) {
    cpu += r == 0 ? "" : ", ";
    cpu += r == 69 ? "200" : "100";
  }
  cpu += "]";
  const Scenario scenario = test::scenario_from(
      "cycles = 3\nwarmup = 0\nallocators = [\"auction\"]\n"
      "robots = {count = 70, cpu = " +
      cpu + ", mem = " + cpu +
      "}\n"
      "[areas]\ncount = 1\nmove_period = 0\n[transfer]\nrange = \"all\"\n");
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {test::task(0, 90, 90, 1), test::task(0, 50, 50, 2)};
  const auto outcome = test::run_allocator(scenario, trace, "auction");
  CHECK(outcome.logged("t=0 transfer task=1 from=0 robot=69 prio=2"));
  // One broadcast, 69 answers and one award.
  CHECK(outcome.result.cycles[0].messages == 71);
  CHECK(outcome.result.summary.invalid_actions == 0);
}

namespace {

// Declares its parameters with mrta::Parameter (never registered: the test
// builds its table directly).
class Declared {
 public:
  static constexpr mrta::PluginInfo info{"declared", "parameters with limits", "1.0"};
  static constexpr const char* kModes[] = {"fast", "slow"};
  static constexpr mrta::Parameter params[] = {
      mrta::Parameter::integer("batch", "24", "batch size").in(1, 1 << 16),
      mrta::Parameter::real("rate", "0.001", "step").above(0).at_most(1.5),
      mrta::Parameter::real("shift", "0", "any number").allow_nonfinite(),
      mrta::Parameter::text("mode", "fast", "speed").one_of(kModes),
      mrta::Parameter::boolean("learn", "true", "learn"),
      mrta::Parameter::integer("steps", "1", "steps").below(INT64_MAX),
  };
  explicit Declared(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& /*turn*/) {}
};

// The plain C form, with a parallel array of limits.
class PlainDeclared {
 public:
  static constexpr mrta::PluginInfo info{"plain", "C-style parameters", "1.0"};
  static constexpr mrta_param_spec params[] = {{"n", MRTA_PARAM_INT, "1", "a count"}};
  static constexpr mrta_param_limits param_limits[] = {
      {MRTA_LIMIT_MIN, 0, 1, 0, 0.0, 0.0, nullptr, 0}};
  explicit PlainDeclared(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& /*turn*/) {}
};

// Parameters without limits (the form before limits existed).
class Undeclared {
 public:
  static constexpr mrta::PluginInfo info{"undeclared", "no limits", "1.0"};
  static constexpr mrta_param_spec params[] = {{"n", MRTA_PARAM_INT, "1", "a count"}};
  explicit Undeclared(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& /*turn*/) {}
};

// Whether the lambda type Build returns a constant expression: a misuse of
// the builder throws, so it is none and cannot initialise a constexpr table.
template <class Build>
concept Builds = requires {
  typename std::integral_constant<int, (Build{}(), 0)>;
};

// Throws from both event hooks; counts its robot turns.
class ThrowsInHooks {
 public:
  static constexpr mrta::PluginInfo info{"hooks", "throws from on_event and end_cycle", "0"};
  explicit ThrowsInHooks(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& /*turn*/) { ++turns; }
  void on_event(const mrta_event& event) {
    throw std::runtime_error("on_event of task " + std::to_string(event.task.id));
  }
  void end_cycle(std::int64_t time) {
    throw std::runtime_error("end_cycle at " + std::to_string(time));
  }
  int turns = 0;
};

struct LayerInstance {
  mrta_policy table = mrta::detail::make_table<ThrowsInHooks>();
  void* self = nullptr;
  LayerInstance() {
    const mrta_run_info info{};
    std::array<char, 64> err{};
    self = table.create(nullptr, nullptr, &info, err.data(), err.size());
    REQUIRE(self != nullptr);
  }
  LayerInstance(const LayerInstance&) = delete;
  LayerInstance& operator=(const LayerInstance&) = delete;
  ~LayerInstance() { table.destroy(self); }
  [[nodiscard]] std::string error() const { return table.last_error(self); }
};

}  // namespace

TEST_CASE("policy.hpp: mrta::Parameter fills params and param_limits") {
  static constexpr mrta_policy table = mrta::detail::make_table<Declared>();
  REQUIRE(table.n_params == 6);
  REQUIRE((table.param_limits != nullptr));
  CHECK(std::string(table.params[0].name) == "batch");
  CHECK(table.params[0].type == MRTA_PARAM_INT);
  CHECK(std::string(table.params[0].default_value) == "24");
  CHECK(std::string(table.params[0].description) == "batch size");
  CHECK(table.param_limits[0].flags == (MRTA_LIMIT_MIN | MRTA_LIMIT_MAX));
  CHECK(table.param_limits[0].int_min == 1);
  CHECK(table.param_limits[0].int_max == 65536);
  CHECK(table.params[1].type == MRTA_PARAM_DOUBLE);
  CHECK(table.param_limits[1].flags ==
        (MRTA_LIMIT_MIN | MRTA_LIMIT_MIN_EXCLUSIVE | MRTA_LIMIT_MAX));
  CHECK(table.param_limits[1].min == 0.0);
  CHECK(table.param_limits[1].max == 1.5);
  CHECK(table.param_limits[2].flags == MRTA_LIMIT_NONFINITE);
  CHECK(table.params[3].type == MRTA_PARAM_STRING);
  REQUIRE(table.param_limits[3].n_choices == 2);
  CHECK(std::string(table.param_limits[3].choices[1]) == "slow");
  CHECK(table.params[4].type == MRTA_PARAM_BOOL);
  CHECK(table.param_limits[4].flags == 0);
  CHECK(table.param_limits[5].flags == (MRTA_LIMIT_MAX | MRTA_LIMIT_MAX_EXCLUSIVE));
  CHECK(table.param_limits[5].int_max == INT64_MAX);

  static constexpr mrta_policy plain = mrta::detail::make_table<PlainDeclared>();
  CHECK((plain.param_limits == PlainDeclared::param_limits));
  static constexpr mrta_policy undeclared = mrta::detail::make_table<Undeclared>();
  CHECK((undeclared.param_limits == nullptr));
  CHECK(undeclared.n_params == 1);
}

TEST_CASE("policy.hpp: a misused mrta::Parameter does not compile into a table") {
  using P = mrta::Parameter;
  static_assert(Builds<decltype([] { return P::integer("n", "1", "").in(1, 10); })>);
  static_assert(Builds<decltype([] { return P::real("x", "1", "").in(0, 0.5); })>);
  static_assert(!Builds<decltype([] { return P::integer("n", "1", "").at_least(0.5); })>);
  static_assert(!Builds<decltype([] { return P::text("s", "a", "").at_least(1); })>);
  static_assert(!Builds<decltype([] { return P::boolean("b", "true", "").at_most(1); })>);
  static_assert(!Builds<decltype([] { return P::integer("n", "1", "").allow_nonfinite(); })>);
  static constexpr const char* kChoices[] = {"a"};
  static_assert(!Builds<decltype([] { return P::real("x", "1", "").one_of(kChoices); })>);
  CHECK(true);  // the checks above are compile-time
}

TEST_CASE("policy.hpp: the checked event hooks return the exception as MRTA_ERROR") {
  LayerInstance layer;
  mrta_event event{};
  event.task.id = 7;
  CHECK(layer.table.on_event_checked(layer.self, &event) == MRTA_ERROR);
  CHECK(layer.error() == "on_event of task 7");
  LayerInstance other;
  CHECK(other.table.end_cycle_checked(other.self, 3) == MRTA_ERROR);
  CHECK(other.error() == "end_cycle at 3");
}

TEST_CASE("policy.hpp: a void hook's exception (for an older host) fails the next call") {
  // A host that predates the checked hooks calls the void ones: the error
  // cannot be returned there, so the next call that returns a status does.
  LayerInstance layer;
  mrta_event event{};
  event.task.id = 9;
  layer.table.on_event(layer.self, &event);
  CHECK(layer.table.robot_turn(layer.self, nullptr) == MRTA_ERROR);
  CHECK(layer.error() == "on_event of task 9");
  // Not run: the instance stopped at the failure.
  CHECK(static_cast<mrta::detail::Instance<ThrowsInHooks>*>(layer.self)->impl->turns == 0);

  LayerInstance cycle;
  cycle.table.end_cycle(cycle.self, 4);
  CHECK(cycle.table.robot_turn(cycle.self, nullptr) == MRTA_ERROR);
  CHECK(cycle.error() == "end_cycle at 4");
}

namespace {

// Checks mrta::Turn::running_load against its definition, the per-priority
// sums over running() in start order, at every robot turn and answer.
class LoadProbe {
 public:
  static constexpr mrta::PluginInfo info{"load-probe", "running_load against running()", "0"};
  explicit LoadProbe(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& turn) {
    compare(turn);
    for (const mrta_task& task : turn.pending()) {
      if (turn.fits(task)) {
        turn.run(task);
      } else {
        (void)turn.offer(task);  // the answers compare the receivers' loads
        turn.postpone(task);
      }
    }
  }
  mrta_answer answer(const mrta::Turn& turn, const mrta_task& /*task*/, int /*from*/) {
    compare(turn);
    mrta_answer answer{};
    answer.kind = MRTA_ANSWER_DECLINE;
    return answer;
  }
  static inline int compared = 0;
  static inline int differed = 0;
  static inline int with_several_priorities = 0;

 private:
  static void compare(const mrta::Turn& turn) {
    std::array<double, 3> cpu{};
    std::array<double, 3> mem{};
    int priorities = 0;
    for (const mrta_task& task : turn.running()) {
      const auto i = static_cast<std::size_t>(task.priority - 1);
      priorities += cpu[i] == 0 ? 1 : 0;
      cpu[i] += task.cpu;
      mem[i] += task.mem;
    }
    const mrta::Turn::RunningLoad load = turn.running_load();
    ++compared;
    differed += load.cpu == cpu && load.mem == mem ? 0 : 1;  // bit for bit
    with_several_priorities += priorities > 1 ? 1 : 0;
    // The fill-in forms write every field over what was there.
    mrta::Turn::RunningLoad kept;
    kept.cpu.fill(-7.0);
    kept.mem.fill(-7.0);
    turn.running_load(kept);
    differed += kept.cpu == cpu && kept.mem == mem ? 0 : 1;
    mrta_robot_state state;
    std::memset(&state, 0xa5, sizeof state);
    turn.state(state);
    const mrta_robot_state fresh = turn.state();
    const bool same =
        state.robot == fresh.robot && state.area == fresh.area &&
        state.cpu_capacity == fresh.cpu_capacity && state.mem_capacity == fresh.mem_capacity &&
        state.cpu_running == fresh.cpu_running && state.mem_running == fresh.mem_running &&
        state.cpu_reserved == fresh.cpu_reserved && state.mem_reserved == fresh.mem_reserved &&
        state.queued == fresh.queued && state.undecided == fresh.undecided;
    differed += same ? 0 : 1;
    // The turn's robot, asked once and kept, is the host's.
    differed += turn.robot() == fresh.robot && turn.robot() == fresh.robot ? 0 : 1;
  }
};

}  // namespace

TEST_CASE("policy.hpp: running_load is the per-priority sum over running(), bit for bit") {
  static const mrta_policy table = mrta::detail::make_table<LoadProbe>();
  const Scenario scenario = test::scenario_from(
      "cycles = 200\nwarmup = 0\nrobots = 4\nseed = 5\nallocators = [\"local\"]\n");
  const Trace trace = generate_trace(scenario, scenario.seed);
  PreparedAllocator prepared;
  prepared.spec.name = "load-probe";
  prepared.spec.plugin = "load-probe";
  prepared.library = PluginLibrary::in_process(table, nullptr);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  const AllocatorResult result = simulate(scenario, trace, prepared, scenario.seed, options);
  CHECK(result.summary.invalid_actions == 0);
  CHECK(LoadProbe::compared > 500);
  CHECK(LoadProbe::with_several_priorities > 100);
  CHECK(LoadProbe::differed == 0);
}

namespace {

// A host from before running_load (its struct_size ends before it): the
// sums come from running(), into a load kept with other numbers in it.
std::size_t old_host_running(const mrta_turn* /*turn*/, std::int32_t /*robot*/, mrta_task* buf,
                             std::size_t cap) {
  constexpr std::array<int, 4> kPriorities = {3, 1, 3, 2};
  for (std::size_t i = 0; i < kPriorities.size() && i < cap; ++i) {
    buf[i] = mrta_task{};
    buf[i].priority = kPriorities[i];
    buf[i].cpu = 10.0 + static_cast<double>(i);
    buf[i].mem = 0.5 * static_cast<double>(i);
  }
  return kPriorities.size();
}
std::int32_t old_host_turn_robot(const mrta_turn* /*turn*/) {
  return 2;
}

}  // namespace

TEST_CASE("policy.hpp: running_load into a kept load, from an older host without the service") {
  mrta_host host{};
  host.abi_version = MRTA_ABI_VERSION;
  host.struct_size = offsetof(mrta_host, running_load);
  host.running = old_host_running;
  host.turn_robot = old_host_turn_robot;
  const mrta::Turn turn(&host, nullptr);
  mrta::Turn::RunningLoad kept;
  kept.cpu.fill(99.0);
  kept.mem.fill(99.0);
  turn.running_load(kept);
  CHECK(kept.cpu == std::array<double, 3>{11.0, 13.0, 10.0 + 12.0});
  CHECK(kept.mem == std::array<double, 3>{0.5, 1.5, 0.0 + 1.0});
  const mrta::Turn::RunningLoad fresh = turn.running_load();
  CHECK(fresh.cpu == kept.cpu);
  CHECK(fresh.mem == kept.mem);
}

namespace {

// A host from before offer_answers (its struct_size ends before it): offer
// writes at most `cap` answers and returns how many there are.
std::size_t g_old_host_answers = 0;
std::int64_t old_host_offer(mrta_turn* /*turn*/, std::uint64_t /*task*/, mrta_answer* buf,
                            std::size_t cap) {
  for (std::size_t i = 0; i < g_old_host_answers && i < cap; ++i) {
    buf[i] = mrta_answer{};
    buf[i].robot = static_cast<std::int32_t>(i);
    buf[i].kind = MRTA_ANSWER_BID;
  }
  return static_cast<std::int64_t>(g_old_host_answers);
}

}  // namespace

TEST_CASE("policy.hpp: an older host without offer_answers gives its first 64 answers, always") {
  mrta_host host{};
  host.abi_version = MRTA_ABI_VERSION;
  host.struct_size = offsetof(mrta_host, offer_answers);
  host.offer = old_host_offer;
  mrta::Turn turn(&host, nullptr);
  const mrta_task task{};
  std::vector<mrta_answer> buffer;
  for (const std::size_t answers : {40, 100, 40, 10}) {
    CAPTURE(answers);
    g_old_host_answers = answers;
    const std::size_t expected = std::min<std::size_t>(answers, 64);
    CHECK(turn.offer(task).size() == expected);
    // The kept buffer has grown or not: the same answers either way.
    const std::span<const mrta_answer> kept = turn.offer(task, buffer);
    REQUIRE(kept.size() == expected);
    CHECK(kept.back().robot == static_cast<std::int32_t>(expected - 1));
  }
}
