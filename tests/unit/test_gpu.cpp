// Heterogeneous processors (docs/model.md, "Heterogeneous processors"): the
// scenario keys, the world's device rule, execution times on a GPU, the fit
// test, transfers and eviction on the GPU, the host services and the
// mrta::Turn wrappers (also against an older host), and the GPU rule of the
// bid. Hand-worked outcomes.
#include <doctest/doctest.h>
#include <mrta/policy.hpp>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/common/bid.hpp"
#include "kernel.hpp"
#include "support.hpp"
#include "trace.hpp"
#include "world.hpp"
#include "world_bench.hpp"

using namespace mrta;

namespace {

// Robot 0 has a GPU (100 share, 100 memory by default), robot 1 none. One
// area, laxity 3. Type G (index 0) may use a GPU with speed-up 2, type O
// (index 1) needs one, type C (index 2) never uses one.
const char* kFleet = R"(
cycles = 40
warmup = 0
[robots]
count = 2
gpu = [100, 0]
[areas]
count = 1
move_period = 0
[tasks]
laxity = 3
set = [
  {id = "G", cpu = 10, mem = 10, gpu = 50, gpu_mem = 20, gpu_speedup = 2},
  {id = "O", cpu = 10, mem = 10, gpu = 60, gpu_mem = 30, gpu_only = true},
  {id = "C", cpu = 10, mem = 10},
]
)";

Arrival typed(std::uint32_t type, int robot, double cpu, int priority, int time = 4) {
  Arrival a = test::task(robot, cpu, cpu, priority, time);
  a.type = type;
  return a;
}

// The world bench (world_bench.hpp); its invariants include the GPU ones.
using Bench = test::WorldBench;

}  // namespace

// ------------------------------------------------------------- scenario --

TEST_CASE("gpu keys: defaults, one value or one per robot, and a type's GPU fields") {
  const Scenario plain = test::scenario_from("robots = 3\n");
  for (const RobotSpec& r : plain.robots) {
    CHECK(r.gpu_capacity == 0);
    CHECK(r.gpu_mem_capacity == 0);
  }
  for (const TaskType& t : plain.task_types) {
    CHECK(t.gpu == 0);
    CHECK(t.gpu_speedup == 1);
    CHECK_FALSE(t.gpu_only);
  }
  const Scenario s = test::scenario_from(kFleet);
  CHECK(s.robots[0].gpu_capacity == 100);
  CHECK(s.robots[0].gpu_mem_capacity == 100);  // the default of a GPU robot
  CHECK(s.robots[1].gpu_capacity == 0);
  CHECK(s.robots[1].gpu_mem_capacity == 0);
  CHECK(s.task_types[0].gpu == 50);
  CHECK(s.task_types[0].gpu_mem == 20);
  CHECK(s.task_types[0].gpu_speedup == 2);
  CHECK(s.task_types[1].gpu_only);
  const Scenario all = test::scenario_from("[robots]\ncount = 3\ngpu = 50\ngpu_mem = 40\n");
  for (const RobotSpec& r : all.robots) {
    CHECK(r.gpu_capacity == 50);
    CHECK(r.gpu_mem_capacity == 40);
  }
}

TEST_CASE("gpu keys: bad values are refused with the key and its place") {
  const auto refused = [](const std::string& toml, const std::string& fragment) {
    CAPTURE(toml);
    try {
      (void)test::scenario_from(toml);
      FAIL("accepted");
    } catch (const std::exception& e) {
      CAPTURE(e.what());
      CHECK(std::string(e.what()).find(fragment) != std::string::npos);
    }
  };
  refused("[robots]\ncount = 2\ngpu_mem = 50\n", "robots.gpu_mem: needs robots.gpu");
  refused("[robots]\ncount = 2\ngpu = [100]\n", "robots.gpu: has 1 entries but robots.count is 2");
  refused("[robots]\ncount = 2\ngpu = -1\n", "robots.gpu: GPU capacities must be >= 0");
  refused("[robots]\ncount = 2\ngpu = [100, 0]\ngpu_mem = [50, 10]\n",
          "robot 1 has GPU memory but no GPU");
  refused("[robots]\ncount = 2\ngpu = \"big\"\n", "robots.gpu: expected a number");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu = 1, gpu_speedup = 0.5}]\n",
          "tasks.set.gpu_speedup: task type a: the speed-up must be >= 1");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu_mem = 5}]\n",
          "tasks.set.gpu_mem: task type a: needs gpu > 0");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu = 5, gpu_only = 1}]\n",
          "tasks.set.gpu_only: expected true or false");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu = -5}]\n",
          "gpu and gpu_mem must be >= 0");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu = 5, gpu_only = true}]\n",
          "task type a runs on a GPU only");
  refused(
      "[robots]\ncount = 2\ngpu = 40\n[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpu = "
      "50, gpu_only = true}]\n",
      "fits no robot's GPU");
  refused("[tasks]\nset = [{id = \"a\", cpu = 1, mem = 1, gpus = 5}]\n",
          "tasks.set.gpus: unknown key");
  // The file, line and column of the value.
  refused("[robots]\ncount = 2\ngpu = -1\n", ":3:7: robots.gpu");
}

TEST_CASE("gpu keys: check_scenario refuses a changed scenario's GPU values") {
  Scenario s = test::scenario_from(kFleet);
  s.robots[1].gpu_mem_capacity = 5;  // memory without a GPU
  CHECK_THROWS_WITH_AS(check_scenario(s), doctest::Contains("robots.gpu_mem[1]"), ScenarioError);
  s = test::scenario_from(kFleet);
  s.task_types[0].gpu_speedup = 0.5;
  CHECK_THROWS_WITH_AS(check_scenario(s), doctest::Contains("tasks.set[0].gpu_speedup"),
                       ScenarioError);
  s = test::scenario_from(kFleet);
  s.robots[0].gpu_capacity = 0;  // O fits no GPU any more
  s.robots[0].gpu_mem_capacity = 0;
  CHECK_THROWS_WITH_AS(check_scenario(s), doctest::Contains("runs on a GPU only"), ScenarioError);
  CHECK_NOTHROW(check_scenario(test::scenario_from(kFleet)));
}

// ---------------------------------------------------------------- world --

TEST_CASE("gpu: a task of time 8 and speed-up 2 runs 4 cycles on a GPU robot, 8 on a CPU one") {
  Bench b(kFleet);
  REQUIRE(b.world->gpu_on());
  const TaskId on_gpu = b.arrive(0, typed(0, 0, 10, 1, 8));
  const TaskId on_cpu = b.arrive(0, typed(0, 1, 10, 1, 8));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(on_gpu, 0, false) == MRTA_OK);
    REQUIRE(b.world->run(on_cpu, 1, false) == MRTA_OK);
    CHECK(b.world->task(on_gpu).on_gpu == 1);
    CHECK(b.world->task(on_cpu).on_gpu == 0);
    // The GPU share and memory are held as the CPU's are, the CPU's too.
    CHECK(b.world->gpu(0).running == 50);
    CHECK(b.world->gpu(0).mem_running == 20);
    CHECK(b.world->robot(0).cpu_running == 10);
    CHECK(b.world->gpu(1).running == 0);
  });
  b.at(3, kSample, [&] { CHECK(b.world->has_task(on_gpu)); });
  b.at(4, kSample, [&] {
    CHECK(b.world->finished(on_gpu));  // 0 + ceil(8 / 2) = 4
    CHECK(b.world->has_task(on_cpu));
    CHECK(b.world->gpu(0).running == 0);
    CHECK(b.world->gpu(0).mem_running == 0);
  });
  b.at(7, kSample, [&] { CHECK(b.world->has_task(on_cpu)); });
  b.at(8, kSample, [&] { CHECK(b.world->finished(on_cpu)); });  // 0 + 8
  CHECK(b.world->counts().completed == 2);
}

TEST_CASE("gpu: the time on a GPU is rounded up, at least one cycle") {
  Bench b(R"(
[robots]
count = 1
gpu = 100
[tasks]
set = [{id = "a", cpu = 1, mem = 1, gpu = 1, gpu_speedup = 2.5},
       {id = "b", cpu = 1, mem = 1, gpu = 1, gpu_speedup = 3}]
)");
  const TaskId a = b.arrive(0, typed(0, 0, 1, 1, 8));
  const TaskId one = b.arrive(0, typed(1, 0, 1, 1, 1));
  const TaskId seven = b.arrive(0, typed(1, 0, 1, 1, 7));
  const Task& ta = b.world->task(a);
  CHECK(b.world->execution_time_on(ta, true) == 4);  // ceil(3.2)
  CHECK(b.world->execution_time_on(ta, false) == 8);
  CHECK(b.world->execution_time_on(b.world->task(one), true) == 1);    // ceil(1/3) = 1
  CHECK(b.world->execution_time_on(b.world->task(seven), true) == 3);  // ceil(7/3)
}

TEST_CASE("gpu: fits checks every typed resource, and where a GPU task runs") {
  Bench b(kFleet);
  const TaskId only0 = b.arrive(0, typed(1, 0, 10, 1));
  const TaskId only1 = b.arrive(0, typed(1, 1, 10, 1));
  const TaskId only0b = b.arrive(0, typed(1, 0, 10, 1));
  const TaskId may = b.arrive(0, typed(0, 0, 10, 1));
  const TaskId cpu = b.arrive(0, typed(2, 0, 10, 1));
  b.at(0, kDecide, [&] {
    // A gpu_only task does not fit a robot without a GPU; run refuses it.
    CHECK_FALSE(b.world->fits(b.world->task(only1), 1));
    CHECK(b.world->run(only1, 1, false) == MRTA_E_NO_FIT);
    CHECK(b.world->fits(b.world->task(only0), 0));
    REQUIRE(b.world->run(only0, 0, false) == MRTA_OK);  // GPU 60/100, memory 30/100
    // A second one needs 60 + 60 > 100 GPU: no fit although the CPU has room.
    CHECK(b.world->device(b.world->task(only0b), 0) == World::Device::none);
    CHECK_FALSE(b.world->fits(b.world->task(only0b), 0));
    // A GPU-capable task finds the GPU full (60 + 50 > 100) but the CPU
    // free: it runs on the CPU, at its CPU time.
    CHECK(b.world->device(b.world->task(may), 0) == World::Device::cpu);
    REQUIRE(b.world->run(may, 0, false) == MRTA_OK);
    CHECK(b.world->task(may).on_gpu == 0);
    CHECK(b.world->gpu(0).running == 60);
    // A task without GPU needs is never placed on a GPU.
    CHECK(b.world->device(b.world->task(cpu), 0) == World::Device::cpu);
    REQUIRE(b.world->run(cpu, 0, false) == MRTA_OK);
    CHECK(b.world->task(cpu).on_gpu == 0);
  });
}

TEST_CASE("gpu: a transfer reserves the GPU share on the receiver, and it lands on the GPU") {
  Bench b(kFleet);
  const TaskId moved = b.arrive(0, typed(0, 1, 10, 1, 8));
  const TaskId blocked = b.arrive(0, typed(1, 0, 10, 1));
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->reserve(moved, 0, false) == MRTA_OK);
    CHECK(b.world->task(moved).on_gpu == 1);
    CHECK(b.world->gpu(0).reserved == 50);
    CHECK(b.world->gpu(0).mem_reserved == 20);
    CHECK(b.world->gpu(0).running == 0);
    // The reservation counts as used: 50 + 60 > 100 for the gpu_only task.
    CHECK_FALSE(b.world->fits(b.world->task(blocked), 0));
  });
  b.at(1, kDecide, [&] {
    CHECK(b.world->task(moved).state == TaskState::Running);
    CHECK(b.world->gpu(0).reserved == 0);
    CHECK(b.world->gpu(0).running == 50);
  });
  // Landed and started at cycle 1: ceil(8 / 2) = 4 cycles, done at 5.
  b.at(4, kSample, [&] { CHECK(b.world->has_task(moved)); });
  b.at(5, kSample, [&] { CHECK(b.world->finished(moved)); });
}

TEST_CASE("gpu: eviction frees GPU resources too, and evicts until the GPU fits") {
  Bench b(kFleet);
  // Two priority-3 tasks on robot 0: G on the GPU (50 share), then C.
  const TaskId low_gpu = b.arrive(0, typed(0, 0, 10, 3, 8));
  const TaskId low_cpu = b.arrive(0, typed(2, 0, 10, 3, 8));
  const TaskId boss = b.arrive(0, typed(1, 0, 10, 1));  // gpu_only, 60 share
  b.at(0, kDecide, [&] {
    REQUIRE(b.world->run(low_gpu, 0, false) == MRTA_OK);
    REQUIRE(b.world->run(low_cpu, 0, false) == MRTA_OK);
    // CPU fits (20 + 10 <= 100) but the GPU does not (50 + 60 > 100). The
    // order is the published one (lowest priority, most recently started
    // first): C goes first and frees no GPU, then G frees 50.
    const World::EvictionPlan plan = b.world->eviction_plan(b.world->task(boss), 0);
    CHECK(plan.possible);
    CHECK(plan.victims == std::vector<TaskId>{low_cpu, low_gpu});
    CHECK(plan.freed == 40);  // CPU + memory of the victims (the GPU not counted)
    REQUIRE(b.world->run(boss, 0, true) == MRTA_OK);
    CHECK(b.world->task(low_gpu).state == TaskState::Queued);
    CHECK(b.world->task(low_gpu).on_gpu == 0);
    CHECK(b.world->task(boss).on_gpu == 1);
    CHECK(b.world->gpu(0).running == 60);
    CHECK(b.world->gpu(0).mem_running == 30);
    CHECK(b.world->robot(0).cpu_running == 10);
  });
}

TEST_CASE("gpu: with GPUs but no GPU-capable type (or the reverse) nothing of it is on") {
  const Trace trace = [] {
    const Scenario s = test::scenario_from("robots = 4\nseed = 3\ncycles = 120\nwarmup = 20\n");
    return generate_trace(s, s.seed);
  }();
  const Scenario plain = test::scenario_from("robots = 4\nseed = 3\ncycles = 120\nwarmup = 20\n");
  const Scenario gpus = test::scenario_from(
      "seed = 3\ncycles = 120\nwarmup = 20\n[robots]\ncount = 4\ngpu = [100, 0, 50, 0]\n");
  EventQueue kernel;
  CHECK_FALSE(World(gpus, kernel).gpu_on());
  for (const char* allocator : {"local", "pauction", "central"}) {
    CAPTURE(allocator);
    const auto a = test::run_allocator(plain, trace, allocator);
    const auto b = test::run_allocator(gpus, trace, allocator);
    CHECK(a.log == b.log);
    CHECK(a.result.summary.completed == b.result.summary.completed);
  }
}

// ------------------------------------------------------- host and Turn --

namespace {

// Records what the Turn wrappers say of every pending task.
class GpuProbe {
 public:
  static constexpr mrta::PluginInfo info{"gpu-probe", "reads the GPU services", "0"};
  explicit GpuProbe(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& turn) {
    for (const mrta_task& task : turn.pending()) {
      const mrta_robot_gpu gpu = turn.gpu_state();
      const mrta_task_gpu need = turn.task_gpu(task);
      seen.push_back(Seen{turn.robot(), mrta::Turn::has_gpu_needs(task), gpu.capacity, need.flags,
                          need.gpu_time, turn.fits(task), turn.device(task)});
      if (turn.fits(task)) {
        turn.run(task);
      }
    }
  }
  struct Seen {
    int robot;
    bool flagged;
    double capacity;
    std::uint32_t flags;
    int gpu_time;
    bool fits;
    mrta::Turn::Device device;
  };
  static inline std::vector<Seen> seen;
};

}  // namespace

TEST_CASE("gpu host services: a robot's GPU, a task's needs and Turn::fits") {
  static const mrta_policy table = mrta::detail::make_table<GpuProbe>();
  const Scenario scenario = test::scenario_from(kFleet);
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {typed(0, 0, 10, 1, 8), typed(1, 1, 10, 1), typed(2, 1, 10, 1)};
  PreparedAllocator prepared;
  prepared.spec.name = "gpu-probe";
  prepared.spec.plugin = "gpu-probe";
  prepared.library = PluginLibrary::in_process(table, nullptr);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  GpuProbe::seen.clear();
  const AllocatorResult result = simulate(scenario, trace, prepared, scenario.seed, options);
  CHECK(result.summary.invalid_actions == 0);
  REQUIRE(GpuProbe::seen.size() >= 3);
  // Cycle 0 first: robot order is the test trace's, 0 then 1.
  const auto& g = GpuProbe::seen[0];
  CHECK(g.robot == 0);
  CHECK(g.flagged);
  CHECK(g.capacity == 100);
  CHECK(g.flags == MRTA_GPU_CAPABLE);
  CHECK(g.gpu_time == 4);
  CHECK(g.fits);
  CHECK(g.device == mrta::Turn::Device::gpu);
  const auto& o = GpuProbe::seen[1];  // gpu_only on robot 1 (no GPU)
  CHECK(o.robot == 1);
  CHECK(o.capacity == 0);
  CHECK(o.flags == (MRTA_GPU_CAPABLE | MRTA_GPU_ONLY));
  CHECK_FALSE(o.fits);
  CHECK(o.device == mrta::Turn::Device::none);
  const auto& c = GpuProbe::seen[2];  // no GPU needs: no flag, no host call needed
  CHECK_FALSE(c.flagged);
  CHECK(c.flags == 0);
  CHECK(c.fits);
  CHECK(c.device == mrta::Turn::Device::cpu);
}

TEST_CASE("gpu host services: the GPU structs start with struct_size, at fixed offsets") {
  // The layout a plugin of this header is built with; a caller with a
  // shorter struct (an older one) gets only the fields its struct_size covers.
  CHECK(offsetof(mrta_robot_gpu, struct_size) == 0);
  CHECK(offsetof(mrta_robot_gpu, capacity) == 8);
  CHECK(offsetof(mrta_robot_gpu, mem_reserved) == 48);
  CHECK(sizeof(mrta_robot_gpu) == 56);
  CHECK(offsetof(mrta_task_gpu, struct_size) == 0);
  CHECK(offsetof(mrta_task_gpu, flags) == 4);
  CHECK(offsetof(mrta_task_gpu, gpu_time) == 32);
  CHECK(sizeof(mrta_task_gpu) == 40);
  // The services follow running_load, the last service before them.
  CHECK(offsetof(mrta_host, robot_gpu_state) == offsetof(mrta_host, running_load) + sizeof(void*));
  CHECK(offsetof(mrta_host, task_gpu) == offsetof(mrta_host, robot_gpu_state) + sizeof(void*));
}

namespace {

// A host from before the GPU services (its struct_size ends at running_load).
mrta_status old_host_state(const mrta_turn* /*turn*/, std::int32_t robot, mrta_robot_state* out) {
  *out = mrta_robot_state{};
  out->robot = robot;
  out->cpu_capacity = 100;
  out->mem_capacity = 100;
  return MRTA_OK;
}
std::int32_t old_host_robot(const mrta_turn* /*turn*/) {
  return 0;
}

}  // namespace

TEST_CASE("policy.hpp: an older host without the GPU services: no GPU, the CPU fit test") {
  mrta_host host{};
  host.abi_version = MRTA_ABI_VERSION;
  host.struct_size = offsetof(mrta_host, robot_gpu_state);
  host.robot_state = old_host_state;
  host.turn_robot = old_host_robot;
  // Null services past its struct_size: a wrapper that called one would crash.
  const mrta::Turn turn(&host, nullptr);
  CHECK_FALSE(turn.has_gpu_services());
  mrta_task task{};
  task.cpu = 10;
  task.mem = 10;
  task.reserved_ = MRTA_TASK_GPU;  // even a (bogus) flag asks nothing of it
  const mrta_robot_gpu gpu = turn.gpu_state();
  CHECK(gpu.capacity == 0);
  CHECK(gpu.struct_size == sizeof(mrta_robot_gpu));
  const mrta_task_gpu need = turn.task_gpu(task);
  CHECK(need.flags == 0);
  CHECK(need.speedup == 1);
  CHECK(turn.device(task) == mrta::Turn::Device::cpu);
  CHECK(turn.fits(task));
  task.cpu = 101;
  CHECK_FALSE(turn.fits(task));
}

namespace {

// An allocator that knows nothing of GPUs (as one built before them):
// it runs whatever fits its CPU and memory.
class RunAll {
 public:
  static constexpr mrta::PluginInfo info{"run-all", "runs what fits CPU and memory", "0"};
  explicit RunAll(const mrta::Config& /*config*/) {}
  void robot_turn(mrta::Turn& turn) {
    for (const mrta_task& task : turn.pending()) {
      if (mrta::Turn::fits(turn.state(), task)) {  // CPU and memory only
        turn.run(task);
      }
    }
  }
};

}  // namespace

TEST_CASE(
    "gpu: an allocator that ignores the GPU (an older plugin) is refused a run that needs one") {
  static const mrta_policy table = mrta::detail::make_table<RunAll>();
  const Scenario scenario = test::scenario_from(kFleet);
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {typed(1, 1, 10, 1)};  // gpu_only on the robot without a GPU
  PreparedAllocator prepared;
  prepared.spec.name = "run-all";
  prepared.spec.plugin = "run-all";
  prepared.library = PluginLibrary::in_process(table, nullptr);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  const AllocatorResult result = simulate(scenario, trace, prepared, scenario.seed, options);
  // Refused at every cycle until its deadline (laxity 3: cycles 0..3), then failed.
  CHECK(result.summary.invalid_actions == 4);
  CHECK(result.summary.failed == 1);
  CHECK(result.summary.completed == 0);
}

// ----------------------------------------------------------------- bid --

TEST_CASE("bid: the GPU rule adds the free GPU where the task runs on it, else nothing") {
  mrta_robot_gpu gpu{};
  gpu.struct_size = sizeof(gpu);
  gpu.capacity = 100;
  gpu.mem_capacity = 80;
  gpu.running = 30;
  gpu.reserved = 10;
  gpu.mem_running = 20;
  mrta_task_gpu need{};
  need.struct_size = sizeof(need);
  need.flags = MRTA_GPU_CAPABLE;
  need.gpu = 50;
  need.mem = 40;
  const bid::Bid published{120, bid::Branch::free};
  // Free GPU 100 - 30 - 10 = 60, free GPU memory 80 - 20 = 60: 120 + 120.
  CHECK(bid::with_gpu(published, gpu, need).value == 240);
  CHECK(bid::with_gpu(published, gpu, need).branch == bid::Branch::free);
  // A preemptive bid keeps its branch (and its flag) with the GPU term.
  const bid::Bid preemptive{-30, bid::Branch::preempt_high};
  CHECK(bid::with_gpu(preemptive, gpu, need).value == 90);
  CHECK(bid::with_gpu(preemptive, gpu, need).preemptive());
  // No bid stays no bid.
  CHECK_FALSE(bid::with_gpu(bid::Bid{}, gpu, need).from_branch());
  // 60 running + 10 reserved + 50 > 100: the GPU is full, the CPU takes it.
  gpu.running = 60;
  CHECK(bid::with_gpu(published, gpu, need).value == 120);  // on the CPU: published
  need.flags |= MRTA_GPU_ONLY;
  CHECK_FALSE(bid::with_gpu(published, gpu, need).from_branch());  // nowhere: no bid
  // No GPU needs: the published bid, bit for bit.
  need.flags = 0;
  CHECK(bid::with_gpu(published, gpu, need).value == 120);
}

// ------------------------------------------------- the C services, raw --

namespace {

// A plugin in C terms: it calls the GPU services itself, as one built
// against an older header would with its shorter structs.
struct RawSeen {
  mrta_status small_status = MRTA_ERROR;
  double small_capacity = -1;
  double guard = -1;  // the byte after the small struct: never written
  mrta_status tiny_status = MRTA_OK;
  mrta_status unknown_status = MRTA_OK;
  mrta_status need_status = MRTA_ERROR;
  std::uint32_t need_flags = 0;
  std::int32_t need_time = 0;
  std::int32_t flag_in_task = 0;
  bool done = false;
};
RawSeen g_raw;
const mrta_host* g_raw_host = nullptr;

void* raw_create(const mrta_host* host, const mrta_params* /*params*/,
                 const mrta_run_info* /*info*/, char* /*err*/, std::size_t /*cap*/) {
  g_raw_host = host;
  return &g_raw;
}

mrta_status raw_turn(void* /*self*/, mrta_turn* turn) {
  const mrta_host& h = *g_raw_host;
  if (g_raw.done || h.turn_robot(turn) != 0) {
    return MRTA_OK;
  }
  g_raw.done = true;
  // An older struct: struct_size, padding, capacity; then a guard.
  struct {
    std::uint32_t struct_size;
    std::uint32_t reserved_;
    double capacity;
    double guard;
  } small{16, 0, -1, -1};
  g_raw.small_status =
      h.robot_gpu_state(turn, 0, reinterpret_cast<mrta_robot_gpu*>(static_cast<void*>(&small)));
  g_raw.small_capacity = small.capacity;
  g_raw.guard = small.guard;
  mrta_robot_gpu tiny{};
  tiny.struct_size = 4;  // below the 8-byte header: refused
  g_raw.tiny_status = h.robot_gpu_state(turn, 0, &tiny);
  mrta_task_gpu need{};
  need.struct_size = sizeof(need);
  g_raw.unknown_status = h.task_gpu(turn, 999999, &need);  // no such task: refused
  mrta_task tasks[4];
  const std::size_t n = h.pending(turn, tasks, 4);
  if (n > 0) {
    g_raw.flag_in_task = tasks[0].reserved_;
    g_raw.need_status = h.task_gpu(turn, tasks[0].id, &need);
    g_raw.need_flags = need.flags;
    g_raw.need_time = need.gpu_time;
  }
  return MRTA_OK;
}

}  // namespace

TEST_CASE("gpu host services in C: a shorter struct gets its fields only, a bad one is refused") {
  mrta_policy table{};
  table.abi_version = MRTA_ABI_VERSION;
  table.struct_size = sizeof(mrta_policy);
  table.name = "raw-gpu";
  table.description = "calls the GPU services itself";
  table.version = "1";
  table.create = raw_create;
  table.destroy = [](void*) {};
  table.last_error = [](void*) { return ""; };
  table.robot_turn = raw_turn;
  static const mrta_policy kept = table;
  const Scenario scenario = test::scenario_from(kFleet);
  Trace trace = test::empty_trace(scenario);
  trace.arrivals[0] = {typed(0, 0, 10, 1, 8)};
  PreparedAllocator prepared;
  prepared.spec.name = "raw-gpu";
  prepared.spec.plugin = "raw-gpu";
  prepared.library = PluginLibrary::in_process(kept, nullptr);
  RunOptions options;
  options.check_invariants = true;
  options.timing = false;
  g_raw = RawSeen{};
  const AllocatorResult result = simulate(scenario, trace, prepared, scenario.seed, options);
  REQUIRE(g_raw.done);
  CHECK(g_raw.small_status == MRTA_OK);
  CHECK(g_raw.small_capacity == 100);
  CHECK(g_raw.guard == -1);
  CHECK(g_raw.tiny_status == MRTA_E_BAD_ARGUMENT);
  CHECK(g_raw.unknown_status == MRTA_E_NOT_PENDING);
  CHECK(g_raw.flag_in_task == MRTA_TASK_GPU);
  CHECK(g_raw.need_status == MRTA_OK);
  CHECK(g_raw.need_flags == MRTA_GPU_CAPABLE);
  CHECK(g_raw.need_time == 4);
  // The two refusals are counted, as every refused request is.
  CHECK(result.summary.invalid_actions == 2);
}
