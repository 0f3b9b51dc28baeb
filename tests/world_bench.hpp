// A world on a kernel of its own, driven by hand, for the tests of the
// world's mechanics: `at` runs a body as an event at (time, phase), after
// every event due before it (completions, landings), then checks the
// invariants; `arrive` is an arrival in the arrive phase.
#ifndef MRTA_TESTS_WORLD_BENCH_HPP
#define MRTA_TESTS_WORLD_BENCH_HPP

#include <doctest/doctest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "kernel.hpp"
#include "support.hpp"
#include "world.hpp"

namespace mrta::test {

struct WorldBench {
  // `seed` is the run's, for what the world draws itself (mobility).
  explicit WorldBench(const std::string& toml, std::uint64_t seed = 0)
      : scenario(scenario_from(toml)), world(std::make_unique<World>(scenario, kernel, seed)) {}

  template <class F>
  void at(Time time, Phase phase, F body) {
    bool done = false;
    kernel.schedule(time, phase, [&] {
      body();
      done = true;
    });
    while (!done) {
      REQUIRE(kernel.step());
    }
    CHECK_NOTHROW(world->check_invariants());
  }
  TaskId arrive(Time time, const Arrival& arrival) {
    TaskId id = 0;
    at(time, kArrive, [&] { id = world->arrive(arrival); });
    return id;
  }

  Scenario scenario;
  EventQueue kernel;
  std::unique_ptr<World> world;
};

}  // namespace mrta::test

#endif  // MRTA_TESTS_WORLD_BENCH_HPP
