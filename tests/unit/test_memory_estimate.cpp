// The memory estimate of a run (core/src/engine/memory_estimate.hpp): it grows
// with what the commands hold, names the key that drives it, and the
// --max-memory sizes parse.
#include <doctest/doctest.h>

#include <cstdint>
#include <limits>
#include <string>

#include "memory_estimate.hpp"
#include "metrics.hpp"
#include "support.hpp"

using namespace mrta;

namespace {

MemoryPlan run(std::uint64_t replications, std::uint64_t allocators = 1,
               std::uint64_t threads = 1) {
  MemoryPlan plan;
  plan.replications = replications;
  plan.allocators = allocators;
  plan.concurrent = threads;
  return plan;
}

}  // namespace

TEST_CASE("memory: the baseline needs megabytes, a billion cycles terabytes") {
  const Scenario baseline = test::scenario_from("");
  const std::uint64_t small = estimate_memory(baseline, run(30, 5, 8));
  CHECK(small > std::uint64_t{1} << 20);
  CHECK(small < std::uint64_t{1} << 30);
  // Each run holds its per-cycle records: at least that much.
  const Scenario huge = test::scenario_from("cycles = 1000000000\n");
  CHECK(estimate_memory(huge, run(1)) > std::uint64_t{1000000000} * sizeof(CycleRecord));
  CHECK(memory_key(huge, run(1)) == "cycles");
}

TEST_CASE("memory: the estimate grows with every size the run holds") {
  const Scenario baseline = test::scenario_from("");
  const std::uint64_t base = estimate_memory(baseline, run(2, 2, 1));
  CHECK(estimate_memory(baseline, run(20, 2, 1)) > base);
  CHECK(estimate_memory(baseline, run(2, 4, 1)) > base);
  CHECK(estimate_memory(baseline, run(2, 2, 2)) > base);
  CHECK(estimate_memory(test::scenario_from("cycles = 8000\n"), run(2, 2, 1)) > base);
  CHECK(estimate_memory(test::scenario_from("robots = 70\n"), run(2, 2, 1)) > base);
  CHECK(estimate_memory(test::scenario_from("[tasks]\nmax_per_cycle = 120\n"), run(2, 2, 1)) >
        base);
  CHECK(estimate_memory(test::scenario_from("[areas]\ncount = 1000\n"), run(2, 2, 1)) > base);
  // Replications of a run are held; a sweep's are not.
  MemoryPlan sweep = run(1000, 2, 1);
  sweep.command = MemoryPlan::Command::Sweep;
  CHECK(estimate_memory(baseline, sweep) < estimate_memory(baseline, run(1000, 2, 1)));
  // A trace file's size bounds its arrivals.
  const Scenario traced = test::scenario_from("trace = \"t.csv\"\n");
  MemoryPlan from_file = run(1);
  from_file.trace_file_bytes = 1 << 30;
  CHECK(estimate_memory(traced, from_file) > estimate_memory(traced, run(1)));
}

TEST_CASE("memory: the key named is the one whose default lowers the estimate most") {
  CHECK(memory_key(test::scenario_from(""), run(1000000000000)) == "replications");
  CHECK(memory_key(test::scenario_from("cycles = 100000000\n"), run(2)) == "cycles");
  CHECK(memory_key(test::scenario_from("[tasks]\nmax_per_cycle = 1000000\n"), run(1)) ==
        "tasks.max_per_cycle");
  CHECK(memory_key(test::scenario_from("robots = 100000\n"), run(1)) == "robots");
  // Nothing bigger than its default: cycles.
  CHECK(memory_key(test::scenario_from(""), run(1)) == "cycles");
}

TEST_CASE("memory: an estimate too large to count saturates") {
  const Scenario huge = test::scenario_from("cycles = 1099511627776\nwarmup = 0\n");
  CHECK(estimate_memory(huge, run(std::uint64_t{1} << 40, 1000, 1000)) ==
        std::numeric_limits<std::uint64_t>::max());
}

TEST_CASE("memory: --max-memory sizes in bytes and binary units") {
  CHECK(parse_memory_size("1048576") == 1048576);
  CHECK(parse_memory_size("64k") == 65536);
  CHECK(parse_memory_size("512M") == std::uint64_t{512} << 20);
  CHECK(parse_memory_size("8G") == std::uint64_t{8} << 30);
  CHECK(parse_memory_size("8GiB") == std::uint64_t{8} << 30);
  CHECK(parse_memory_size("8Gi") == std::uint64_t{8} << 30);
  CHECK(parse_memory_size("1.5GB") == std::uint64_t{3} << 29);
  CHECK(parse_memory_size("2T") == std::uint64_t{2} << 40);
  CHECK(parse_memory_size("100B") == 100);
  for (const char* bad : {"", "G", "0", "0.1", "-1G", "8X", "8 G", "1.2.3", "9999999999T"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_memory_size(bad));
  }
  const auto limit = physical_memory_half();
  REQUIRE(limit.has_value());
  CHECK(*limit > 0);
}
