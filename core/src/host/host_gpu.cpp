// The GPU services of mrta_host (policy.h, "heterogeneous processors";
// docs/model.md "Heterogeneous processors"): a robot's GPU and a task's GPU
// needs, written up to the caller's struct_size.
#include <algorithm>
#include <cstring>

#include "simulation_run.hpp"

namespace mrta::host_detail {
namespace {

// The first 8 bytes are the struct_size field and the next one (flags or
// padding): a caller's struct must hold at least them.
constexpr std::uint32_t kHeader = 8;

template <class Out>
void write_up_to(const Out& full, Out* out) {
  // The caller's struct_size stays: only the bytes after it are written,
  // as many as both sides know.
  const std::size_t size = std::min<std::size_t>(out->struct_size, sizeof(Out));
  std::memcpy(reinterpret_cast<char*>(out) + sizeof(std::uint32_t),
              reinterpret_cast<const char*>(&full) + sizeof(std::uint32_t),
              size - sizeof(std::uint32_t));
}

}  // namespace

mrta_status Simulation::robot_gpu_state(const TurnState* t, int robot, mrta_robot_gpu* out) {
  if (out == nullptr || out->struct_size < kHeader || !may_see(t, robot)) {
    return refuse(t, "robot_gpu_state", MRTA_E_BAD_ARGUMENT);
  }
  const RobotGpu& r = world_.gpu(robot);
  mrta_robot_gpu full{};
  full.struct_size = sizeof(mrta_robot_gpu);
  full.capacity = r.capacity;
  full.mem_capacity = r.mem_capacity;
  full.running = r.running;
  full.mem_running = r.mem_running;
  full.reserved = r.reserved;
  full.mem_reserved = r.mem_reserved;
  write_up_to(full, out);
  return MRTA_OK;
}

mrta_status Simulation::task_gpu(const TurnState* t, std::uint64_t id, mrta_task_gpu* out) {
  if (out == nullptr || out->struct_size < kHeader) {
    return refuse(t, "task_gpu", MRTA_E_BAD_ARGUMENT);
  }
  const Task* task = world_.find_task(id);
  if (task == nullptr) {
    return refuse(t, "task_gpu", MRTA_E_NOT_PENDING);
  }
  mrta_task_gpu full{};
  full.struct_size = sizeof(mrta_task_gpu);
  full.speedup = 1;
  if (task->gpu_type != 0) {
    const World::GpuNeed& need = world_.gpu_need(*task);
    full.flags = MRTA_GPU_CAPABLE | (need.only ? MRTA_GPU_ONLY : 0U) |
                 (task->on_gpu != 0 ? MRTA_GPU_ON : 0U);
    full.gpu = need.gpu;
    full.mem = need.mem;
    full.speedup = need.speedup;
    full.gpu_time = world_.execution_time_on(*task, /*on_gpu=*/true);
  }
  write_up_to(full, out);
  return MRTA_OK;
}

}  // namespace mrta::host_detail
