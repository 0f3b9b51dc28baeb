// The header-only C++ layer (mrta/policy.hpp) over the C table.
#include <doctest/doctest.h>
#include <mrta/policy.hpp>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "support.hpp"

using namespace mrta;

TEST_CASE("policy.hpp: an offer answered by more robots than the stack buffer holds") {
  // 70 robots in one area, transfers reach all of them: robot 0's auction of
  // task 1 gets 69 answers, more than Turn::offer's 64-answer stack buffer.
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
