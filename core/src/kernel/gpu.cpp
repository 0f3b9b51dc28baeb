// The GPU of a robot (docs/model.md, "Heterogeneous processors"): where a
// task runs, how long it takes there, what it holds, and the invariants.
// The world calls these at its mechanics (world.cpp); with no GPU in use
// (World::gpu_on() false) no task has GPU needs and none of it changes a
// thing.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gpu_keys.hpp"
#include "world.hpp"

namespace mrta {

static_assert(sizeof(Task) <= 104, "the GPU fields of a Task live in what was padding");

void World::init_gpu(const Scenario& scenario) {
  gpu_needs_.assign(1, GpuNeed{});
  gpu_type_of_.assign(scenario.task_types.size(), 0);
  type_ids_.clear();
  gpu_on_ = gpu_in_use(scenario);
  gpus_.clear();
  if (std::any_of(scenario.robots.begin(), scenario.robots.end(),
                  [](const RobotSpec& r) { return r.gpu_capacity > 0; })) {
    for (const RobotSpec& spec : scenario.robots) {
      RobotGpu gpu;
      gpu.capacity = spec.gpu_capacity;
      gpu.mem_capacity = spec.gpu_mem_capacity;
      gpus_.push_back(gpu);
    }
  }
  for (std::size_t k = 0; k < scenario.task_types.size(); ++k) {
    const TaskType& type = scenario.task_types[k];
    type_ids_.push_back(type.id);
    if (!gpu_on_ || type.gpu <= 0) {
      continue;
    }
    if (gpu_needs_.size() > 0xffffU) {
      throw std::length_error("more than 65535 GPU-capable task types");
    }
    gpu_type_of_[k] = static_cast<std::uint16_t>(gpu_needs_.size());
    gpu_needs_.push_back(GpuNeed{type.gpu, type.gpu_mem, type.gpu_speedup, type.gpu_only});
  }
}

void World::map_arrival_types(const std::vector<std::string>& names) {
  // By id, the first type of that id, as a trace file names them.
  std::vector<std::uint16_t> mapped(names.size(), 0);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto found = std::find(type_ids_.begin(), type_ids_.end(), names[i]);
    if (found != type_ids_.end()) {
      mapped[i] = gpu_type_of_[static_cast<std::size_t>(found - type_ids_.begin())];
    }
  }
  gpu_type_of_ = std::move(mapped);
}

World::Device World::device_with(const Task& task, const RobotGpu& gpu, double gpu_used,
                                 double gpu_mem_used) const {
  if (task.gpu_type == 0) {
    return Device::cpu;
  }
  const GpuNeed& need = gpu_needs_[task.gpu_type];
  // On the GPU whenever it fits there (a speed-up is >= 1: never slower),
  // with the fit test of model 2 on both GPU resources.
  if (gpu.capacity > 0 && gpu_used + need.gpu <= gpu.capacity &&
      gpu_mem_used + need.mem <= gpu.mem_capacity) {
    return Device::gpu;
  }
  return need.only ? Device::none : Device::cpu;
}

World::Device World::device(const Task& task, int robot_id) const {
  const RobotGpu& g = gpu(robot_id);
  return device_with(task, g, g.running + g.reserved, g.mem_running + g.mem_reserved);
}

int World::execution_time_on(const Task& task, bool on_gpu) const {
  if (!on_gpu) {
    return task.execution_time;
  }
  // Rounded up (a partial cycle is a cycle), at least one cycle.
  const double time =
      std::ceil(static_cast<double>(task.execution_time) / gpu_needs_[task.gpu_type].speedup);
  return std::max(1, static_cast<int>(time));
}

void World::hold_gpu(const Task& task, int robot_id, bool reserved, double sign) {
  if (task.on_gpu == 0) {
    return;  // (so gpus_ is not empty below: a task on a GPU has a robot with one)
  }
  const GpuNeed& need = gpu_needs_[task.gpu_type];
  RobotGpu& gpu = gpus_[static_cast<std::size_t>(robot_id)];
  if (reserved) {
    gpu.reserved += sign * need.gpu;
    gpu.mem_reserved += sign * need.mem;
  } else {
    gpu.running += sign * need.gpu;
    gpu.mem_running += sign * need.mem;
  }
}

void World::check_gpu_invariants() const {
  constexpr double kEpsilon = 1e-9;
  const std::size_t n = robots_.size();
  std::vector<double> run(n, 0), run_mem(n, 0), res(n, 0), res_mem(n, 0);
  for (std::size_t i = window_front_; i < window_.size(); ++i) {
    if (window_[i] == kNoSlot) {
      continue;
    }
    const Task& task = slots_[window_[i]];
    const auto fail_with = [&](std::string_view what) {
      throw std::logic_error(
          fmt::format("invariant broken at cycle {} on task {}: {}", now(), task.id, what));
    };
    if (task.gpu_type >= gpu_needs_.size()) {
      fail_with("GPU needs out of range");
    }
    const GpuNeed& need = gpu_needs_[task.gpu_type];
    if (task.on_gpu != 0) {
      if (task.gpu_type == 0 || gpu(task.robot).capacity <= 0) {
        fail_with("on a GPU without GPU needs, or on a robot without a GPU");
      }
      if (task.state == TaskState::Queued) {
        fail_with("queued but holding a GPU");
      }
    }
    const auto r = static_cast<std::size_t>(task.robot);
    const bool placed = task.state == TaskState::Running || task.state == TaskState::Reserved;
    if (placed && need.only && task.on_gpu == 0) {
      fail_with("a gpu_only task placed on a CPU");
    }
    if (task.on_gpu != 0 && task.state == TaskState::Running) {
      run[r] += need.gpu;
      run_mem[r] += need.mem;
    } else if (task.on_gpu != 0 && task.state == TaskState::Reserved) {
      res[r] += need.gpu;
      res_mem[r] += need.mem;
    }
  }
  for (std::size_t r = 0; r < n; ++r) {
    const RobotGpu& robot = gpu(static_cast<int>(r));
    const auto fail_with = [&](std::string_view what) {
      throw std::logic_error(
          fmt::format("invariant broken at cycle {} on robot {}: {}", now(), r, what));
    };
    if (robot.running + robot.reserved > robot.capacity + kEpsilon ||
        robot.mem_running + robot.mem_reserved > robot.mem_capacity + kEpsilon) {
      fail_with("above GPU capacity");
    }
    if (std::abs(robot.running - run[r]) > kEpsilon ||
        std::abs(robot.mem_running - run_mem[r]) > kEpsilon ||
        std::abs(robot.reserved - res[r]) > kEpsilon ||
        std::abs(robot.mem_reserved - res_mem[r]) > kEpsilon) {
      fail_with("GPU bookkeeping differs from its tasks");
    }
  }
}

}  // namespace mrta
