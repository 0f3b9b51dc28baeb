// Properties with GPUs on (docs/model.md, "Heterogeneous processors"), over
// random small scenarios and every in-tree allocator: the invariants after
// every cycle (capacity of every typed resource, the GPU bookkeeping),
// conservation (model 8), no refused request of an allocator that knows the
// GPU rules, and each task's execution time the one of where it ran.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support.hpp"

using namespace mrta;

namespace {

std::string random_gpu_case(std::mt19937_64& rng, int index) {
  const auto pick = [&rng](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };
  const int robots = pick(2, 6);
  std::ostringstream gpu;
  gpu << "[";
  for (int r = 0; r < robots; ++r) {
    // Robot 0 always has one, so that a gpu_only type fits somewhere.
    gpu << (r == 0 ? "" : ", ") << (r == 0 || pick(0, 2) == 0 ? 40 * pick(1, 3) : 0);
  }
  gpu << "]";
  const int min_per_cycle = pick(0, 4);
  std::ostringstream toml;
  toml << "seed = " << (index + 1) << "\n"
       << "cycles = 40\nwarmup = 0\n"
       << "allocators = [\"local\"]\n"
       << "[robots]\ncount = " << robots << "\ngpu = " << gpu.str() << "\n"
       << "[areas]\ncount = " << pick(1, 3) << "\nmove_period = " << pick(0, 6) << "\n"
       << "[transfer]\nrange = \"" << (pick(0, 3) == 0 ? "all" : "area") << "\"\n"
       << "at_deadline = " << (pick(0, 1) == 1 ? "true" : "false") << "\n"
       << "[tasks]\nmin_per_cycle = " << min_per_cycle << "\n"
       << "max_per_cycle = " << min_per_cycle + pick(0, 10) << "\n"
       << "execution_time = " << pick(1, 8) << "\n"
       << "laxity = " << pick(0, 4) << "\n"
       << "set = [\n"
       << "  {id = \"g\", cpu = " << pick(5, 40) << ", mem = " << pick(5, 40)
       << ", gpu = " << pick(10, 40) << ", gpu_mem = " << pick(0, 40)
       << ", gpu_speedup = " << pick(1, 4) << ".5},\n"
       << "  {id = \"o\", cpu = " << pick(5, 30) << ", mem = " << pick(5, 30)
       << ", gpu = " << pick(10, 40) << ", gpu_mem = " << pick(0, 40)
       << ", gpu_speedup = " << pick(1, 3) << ", gpu_only = true},\n"
       << "  {id = \"c\", cpu = " << pick(5, 50) << ", mem = " << pick(5, 50) << "},\n"
       << "]\n";
  return toml.str();
}

// "t=3 start task=5 robot=2 prio=1": the kind, cycle and task.
struct Line {
  std::string what;
  std::int64_t t = -1;
  std::uint64_t task = 0;
};
Line parse(const std::string& text) {
  Line line;
  std::istringstream in(text);
  std::string token;
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq == std::string::npos) {
      line.what = token;
    } else if (token.compare(0, eq, "t") == 0) {
      line.t = std::stoll(token.substr(eq + 1));
    } else if (token.compare(0, eq, "task") == 0) {
      line.task = std::stoull(token.substr(eq + 1));
    }
  }
  return line;
}

}  // namespace

TEST_CASE("gpu properties over random small scenarios, every allocator") {
  std::mt19937_64 rng(20261222);
  const std::vector<std::string> allocators = {"local", "auction", "pauction", "central", "dqn"};
  std::map<std::string, std::uint64_t> on_gpu_runs, on_cpu_runs_of_gpu_types;
  for (int index = 0; index < 60; ++index) {
    const std::string toml = random_gpu_case(rng, index);
    CAPTURE(toml);
    const Scenario scenario = test::scenario_from(toml);
    const Trace trace = generate_trace(scenario, scenario.seed);
    // The arrivals in id order (ids are the arrival order of the run).
    std::vector<const Arrival*> by_id;
    for (const auto& cycle : trace.arrivals) {
      for (const Arrival& a : cycle) {
        by_id.push_back(&a);
      }
    }
    for (const std::string& allocator : allocators) {
      CAPTURE(allocator);
      // Invariants after every cycle, the GPU's among them (run_allocator).
      const auto outcome = test::run_allocator(scenario, trace, allocator);
      const Summary& s = outcome.result.summary;
      CHECK(s.arrived == by_id.size());
      CHECK(s.completed + s.failed + s.pending_at_end == s.arrived);
      // Their fit tests, bids and placements follow the host's GPU rules.
      CHECK(s.invalid_actions == 0);
      // Every completed run took the time of a device it may run on.
      std::map<std::uint64_t, std::int64_t> started;
      for (const std::string& text : outcome.log) {
        const Line line = parse(text);
        if (line.what == "start") {
          started[line.task] = line.t;
        } else if (line.what == "complete") {
          REQUIRE(started.count(line.task) == 1);
          REQUIRE(line.task < by_id.size());
          const Arrival& a = *by_id[line.task];
          const TaskType& type = scenario.task_types[a.type];
          const std::int64_t took = line.t - started[line.task];
          const auto on_gpu = static_cast<std::int64_t>(
              std::max(1.0, std::ceil(a.execution_time / type.gpu_speedup)));
          CAPTURE(type.id);
          CAPTURE(took);
          if (type.gpu == 0) {
            CHECK(took == a.execution_time);
          } else if (type.gpu_only) {
            CHECK(took == on_gpu);
            ++on_gpu_runs[allocator];
          } else {
            CHECK((took == a.execution_time || took == on_gpu));
            if (took == on_gpu && on_gpu != a.execution_time) {
              ++on_gpu_runs[allocator];
            } else if (on_gpu != a.execution_time) {
              ++on_cpu_runs_of_gpu_types[allocator];
            }
          }
        }
      }
    }
  }
  // Busy enough that every allocator used a GPU, and a GPU type also ran
  // on a CPU (GPU full, or a robot without one).
  for (const std::string& allocator : allocators) {
    CAPTURE(allocator);
    CHECK(on_gpu_runs[allocator] > 0);
    CHECK(on_cpu_runs_of_gpu_types[allocator] > 0);
  }
}
