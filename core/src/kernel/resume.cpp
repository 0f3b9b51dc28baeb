// What an evicted task keeps of its work (`preemption.evicted`,
// docs/scenarios.md). Model 5.4 has it restart from scratch, the default:
// Task::done stays 0 and a start runs the whole execution time. With
// "resume" an eviction adds the cycles the task ran to Task::done, and its
// next start (here, or on a receiver after a transfer: the field travels
// with the task) runs only what is left.
#include <algorithm>
#include <cmath>

#include "world.hpp"

namespace mrta {

int World::remaining_time_on(const Task& task, bool on_gpu) const {
  if (task.done == 0) {
    return execution_time_on(task, on_gpu);  // the published time, bit for bit
  }
  // done < execution_time (keep_work), so at least one cycle of work is left.
  const int left = std::max(1, task.execution_time - task.done);
  if (!on_gpu) {
    return left;
  }
  // As execution_time_on: rounded up, at least one cycle.
  const double time = std::ceil(static_cast<double>(left) / gpu_needs_[task.gpu_type].speedup);
  return std::max(1, static_cast<int>(time));
}

void World::keep_work(Task& task) const {
  const Time ran = now() - task.started;
  if (ran <= 0) {
    return;  // evicted in the cycle it started: no cycle of work done
  }
  // A cycle on a GPU does gpu_speedup cycles of the CPU time's work; a part
  // of a cycle is not counted (rounded down), so resuming never skips work.
  const double work = task.on_gpu != 0
                          ? std::floor(static_cast<double>(ran) * gpu_needs_[task.gpu_type].speedup)
                          : static_cast<double>(ran);
  // An eviction comes before the completion, so this stays below the
  // execution time; the bound only guards against rounding.
  const double total = static_cast<double>(task.done) + work;
  task.done =
      static_cast<std::int32_t>(std::min(total, static_cast<double>(task.execution_time - 1)));
}

}  // namespace mrta
