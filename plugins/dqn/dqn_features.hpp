// What the DQN allocator sees and is paid (model 6.5 and 10): the 9 state
// features, the valid-action mask and the rewards. Pure functions, so the
// unit tests check them directly.
#ifndef MRTA_DQN_FEATURES_HPP
#define MRTA_DQN_FEATURES_HPP

#include <mrta/policy.hpp>

#include <algorithm>
#include <array>
#include <cstdint>

namespace mrta::dqn {

// The network's outputs, in this order.
enum Action : int { kRun = 0, kTransfer = 1, kPostpone = 2 };
inline constexpr int kActions = 3;
inline constexpr int kStateSize = 9;
using State = std::array<float, kStateSize>;
// With the parameter gpu_features (docs/allocators-dqn.md), two more
// (add_gpu_features); the network then has 11 inputs.
inline constexpr int kGpuFeatures = 2;
inline constexpr int kMaxStateSize = kStateSize + kGpuFeatures;
using Features = std::array<float, kMaxStateSize>;

// Facts of the run the features need.
struct RunFacts {
  int n_areas = 1;
  int laxity = 5;
  bool transfer_at_deadline = true;
};

// The state of model 10, each feature scaled to about [0, 1]:
//   0 CPU load    (running + reserved) / capacity
//   1 memory load (running + reserved) / capacity
//   2 area index / (areas - 1)           (0 with a single area)
//   3 tasks still to decide / 10         (robot turn: after this one; an
//                                         answer: the receiver's whole queue)
//   4 task CPU / capacity
//   5 task memory / capacity
//   6 (priority - 1) / 2
//   7 (deadline - now) / L               (L = laxity, taken as 1 when 0)
//   8 1 when the task is an offered transfer, else 0
inline State make_state(const mrta_robot_state& robot, const mrta_task& task, const RunFacts& run,
                        std::int64_t now, int remaining, bool offered) {
  const double laxity = std::max(run.laxity, 1);
  State s{};
  s[0] = static_cast<float>((robot.cpu_running + robot.cpu_reserved) / robot.cpu_capacity);
  s[1] = static_cast<float>((robot.mem_running + robot.mem_reserved) / robot.mem_capacity);
  s[2] =
      run.n_areas > 1 ? static_cast<float>(robot.area) / static_cast<float>(run.n_areas - 1) : 0.0F;
  s[3] = static_cast<float>(remaining) / 10.0F;
  s[4] = static_cast<float>(task.cpu / robot.cpu_capacity);
  s[5] = static_cast<float>(task.mem / robot.mem_capacity);
  s[6] = static_cast<float>(task.priority - 1) / 2.0F;
  s[7] = static_cast<float>(static_cast<double>(task.deadline - now) / laxity);
  s[8] = offered ? 1.0F : 0.0F;
  return s;
}

// The published 9 features, then (with gpu_features) the GPU's, in the
// model's heterogeneous-processor terms (docs/model.md "Heterogeneous
// processors"):
//   9  free GPU share of the robot (capacity - running - reserved) /
//      capacity; 0 without a GPU
//   10 the task's GPU share / the robot's GPU capacity (a robot without a
//      GPU: / 100, the reference GPU); 0 for a task without GPU needs
inline Features with_features(const State& published, bool gpu, const mrta_robot_gpu& robot,
                              const mrta_task_gpu& need) {
  Features f{};
  std::copy(published.begin(), published.end(), f.begin());
  if (gpu) {
    f[kStateSize] =
        robot.capacity > 0
            ? static_cast<float>((robot.capacity - robot.running - robot.reserved) / robot.capacity)
            : 0.0F;
    f[kStateSize + 1] =
        static_cast<float>(need.gpu / (robot.capacity > 0 ? robot.capacity : 100.0));
  }
  return f;
}

// A task may be offered unless it moved once already (model 10), or it is at
// its deadline while transfer.at_deadline is off.
inline bool may_transfer(const mrta_task& task, std::int64_t now, const RunFacts& run) {
  return task.transferred == 0 && (run.transfer_at_deadline || now < task.deadline);
}

// Bit a set = action a valid. Run only if the task fits, transfer only if the
// task may move, postpone always.
inline std::uint32_t valid_actions(bool fits, bool transferable) {
  return (fits ? 1U << kRun : 0U) | (transferable ? 1U << kTransfer : 0U) | (1U << kPostpone);
}

// Rewards of model 6.5, with its coefficients as parameters.
struct Rewards {
  std::array<double, 3> value{1.0, 0.3, 0.05};  // V = [alpha1, alpha2, alpha3]
  double beta = -0.2;                           // added when a transfer failed
  int laxity = 5;

  // The action led to the task being performed (run, or a transfer that
  // found a receiver; every acceptor of an offer): V_i.
  [[nodiscard]] double performed(const mrta_task& task) const {
    return value[static_cast<std::size_t>(std::clamp(task.priority, 1, 3) - 1)];
  }
  // Otherwise (postponed, or a transfer nobody took; a decliner):
  // -j (3 - i) / L, plus beta when the action was a transfer. j is the
  // postponement count at the decision, before any increment.
  [[nodiscard]] double otherwise(const mrta_task& task, bool failed_transfer) const {
    const int i = std::clamp(task.priority, 1, 3);
    const double r = -static_cast<double>(task.postponements) * (3 - i) / std::max(laxity, 1);
    return failed_transfer ? r + beta : r;
  }
};

}  // namespace mrta::dqn

#endif  // MRTA_DQN_FEATURES_HPP
