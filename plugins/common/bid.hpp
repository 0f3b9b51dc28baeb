// The published bid function of the auction allocators, model section 6.2
// (used by `auction` with the non-preemptive branch only, and by `pauction`
// with all three branches, model 6.3). Header-only and pure: it sees numbers,
// never the host.
//
// Bid of a robot for task T (free CPU Rc, free memory Rm, active tasks A,
// A_i those of priority i):
//
//   if Rc > cpu(T) and Rm > mem(T):                     bid = Rc + Rm
//   else if preemptive and prio(T) == 1
//           and Rc + sum_{A \ A1} cpu > cpu(T)
//           and Rm + sum_{A \ A1} mem > mem(T):         bid = Rc + Rm - sum_{A1} (cpu + mem)
//   else if preemptive and prio(T) == 2
//           and Rc + sum_{A3} cpu > cpu(T)
//           and Rm + sum_{A3} mem > mem(T):             bid = Rc + Rm - sum_{A \ A3} (cpu + mem)
//   else:                                              bid = -2   (no bid)
//
// The comparisons are strict, as published. Model 10 ("Auctions"): free =
// capacity - running - reserved, and A = the running tasks only (incoming
// reservations are not active tasks).
#ifndef MRTA_PLUGINS_COMMON_BID_HPP
#define MRTA_PLUGINS_COMMON_BID_HPP

#include <mrta/policy.hpp>

#include <array>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace mrta::bid {

// The value of the last branch: "no bid".
inline constexpr double kNoBid = -2.0;

// Which branch of the function produced the value.
enum class Branch {
  free,            // first branch: the task fits in the free resources
  preempt_high,    // second branch: a priority-1 task displacing priorities 2 and 3
  preempt_medium,  // third branch: a priority-2 task displacing priority 3
  none,            // last branch: no bid (value kNoBid)
};

struct Bid {
  double value = kNoBid;
  Branch branch = Branch::none;

  // Computed by one of the three bid branches (not the "no bid" branch).
  [[nodiscard]] constexpr bool from_branch() const { return branch != Branch::none; }
  // The bid relies on evicting running tasks (model 5.4).
  [[nodiscard]] constexpr bool preemptive() const {
    return branch == Branch::preempt_high || branch == Branch::preempt_medium;
  }
};

// CPU and memory of a robot's running tasks, summed per priority (index 0 =
// priority 1).
struct Load {
  std::array<double, 3> cpu{};
  std::array<double, 3> mem{};
};

// What the task needs.
struct Need {
  double cpu = 0;
  double mem = 0;
  int priority = 3;
};

[[nodiscard]] inline Need need_of(const mrta_task& task) {
  return Need{task.cpu, task.mem, task.priority};
}

// Sums running tasks by priority. Priorities outside 1..3 are refused.
[[nodiscard]] inline Load load_of(std::span<const mrta_task> running) {
  Load load;
  for (const mrta_task& task : running) {
    if (task.priority < 1 || task.priority > 3) {
      throw std::invalid_argument("bid: task priority " + std::to_string(task.priority) +
                                  " is not 1, 2 or 3");
    }
    const auto i = static_cast<std::size_t>(task.priority - 1);
    load.cpu[i] += task.cpu;
    load.mem[i] += task.mem;
  }
  return load;
}

// The same from the host's per-priority sums (mrta::Turn::running_load):
// bit for bit those of load_of over `running()`, summed in the same order.
[[nodiscard]] inline Load load_of(const mrta::Turn::RunningLoad& running) {
  return Load{running.cpu, running.mem};
}

// The bid function of model 6.2. `preemptive` enables the second and third
// branches (P-Auction, model 6.3). `active_load()` gives the running tasks'
// Load; it is called only when a preemptive branch needs it, so a bidder
// whose task fits in its free resources (the first branch, and the only one
// of `auction`) never has to list its running tasks.
template <class ActiveLoad>
[[nodiscard]] constexpr Bid evaluate_with(double free_cpu, double free_mem,
                                          ActiveLoad&& active_load, const Need& task,
                                          bool preemptive) {
  if (free_cpu > task.cpu && free_mem > task.mem) {
    return Bid{free_cpu + free_mem, Branch::free};
  }
  if (!preemptive || (task.priority != 1 && task.priority != 2)) {
    return Bid{kNoBid, Branch::none};
  }
  const Load active = active_load();
  if (task.priority == 1) {
    // A \ A1: the running tasks of priorities 2 and 3.
    const double cpu_lower = active.cpu[1] + active.cpu[2];
    const double mem_lower = active.mem[1] + active.mem[2];
    if (free_cpu + cpu_lower > task.cpu && free_mem + mem_lower > task.mem) {
      return Bid{free_cpu + free_mem - (active.cpu[0] + active.mem[0]), Branch::preempt_high};
    }
  } else {
    // A3: the running tasks of priority 3.
    if (free_cpu + active.cpu[2] > task.cpu && free_mem + active.mem[2] > task.mem) {
      const double kept = active.cpu[0] + active.mem[0] + active.cpu[1] + active.mem[1];
      return Bid{free_cpu + free_mem - kept, Branch::preempt_medium};
    }
  }
  return Bid{kNoBid, Branch::none};
}

// The same with the running tasks' Load already summed.
[[nodiscard]] constexpr Bid evaluate(double free_cpu, double free_mem, const Load& active,
                                     const Need& task, bool preemptive) {
  return evaluate_with(
      free_cpu, free_mem, [&active] { return active; }, task, preemptive);
}

// The GPU rule of the bid (docs/allocators.md, "GPU"; docs/model.md,
// "Heterogeneous processors"), applied after the published function for a
// task with GPU needs, on the bidder's own GPU:
//   - it would run on the bidder's GPU (the host's device rule,
//     mrta::Turn::device): a bid of a branch gets the free GPU share and
//     the free GPU memory added, so a robot that runs it faster bids more;
//   - it would run on the CPU: the published bid, unchanged;
//   - it fits no GPU there and is gpu_only: no bid (the bid does not plan
//     evictions on the GPU).
// A task without GPU needs keeps the published bid, bit for bit.
[[nodiscard]] inline Bid with_gpu(const Bid& bid, const mrta_robot_gpu& gpu,
                                  const mrta_task_gpu& need) {
  switch (mrta::Turn::device(gpu, need)) {
    case mrta::Turn::Device::none: return Bid{kNoBid, Branch::none};
    case mrta::Turn::Device::cpu: return bid;
    case mrta::Turn::Device::gpu: break;
  }
  if (!bid.from_branch()) {
    return bid;
  }
  const double free_gpu = gpu.capacity - gpu.running - gpu.reserved;
  const double free_gpu_mem = gpu.mem_capacity - gpu.mem_running - gpu.mem_reserved;
  return Bid{bid.value + (free_gpu + free_gpu_mem), bid.branch};
}

// The same asked of the host for the turn's robot (no call for a task
// without GPU needs).
[[nodiscard]] inline Bid with_gpu(const Bid& bid, const mrta::Turn& turn, const mrta_task& task) {
  if (!mrta::Turn::has_gpu_needs(task)) {
    return bid;
  }
  return with_gpu(bid, turn.gpu_state(), turn.task_gpu(task));
}

// Which bids take part in the auction (model 10, knob `valid_bids`).
enum class Validity {
  any_branch,      // every bid computed by one of the three branches, even <= -2
  above_sentinel,  // only bids strictly above the -2 sentinel
};

// The `valid_bids` parameter both auctions declare; the host refuses any
// other value before the auction is created (parse_validity still checks).
inline constexpr const char* kValidBidsChoices[] = {"any_branch", "above_sentinel"};
inline constexpr mrta::Parameter kValidBidsParam =
    mrta::Parameter::text("valid_bids", "any_branch",
                          "which bids count (model 10): \"any_branch\" (every bid of a bid "
                          "branch, even <= -2) or \"above_sentinel\" (only bids above -2)")
        .one_of(kValidBidsChoices);

// Copies a task field by field, each load as wide as its field (see
// run_every_fitting_task). `from` and `to` are distinct.
inline void copy_task(const mrta_task& from, mrta_task& to) {
  to.id = from.id;
  to.cpu = from.cpu;
  to.mem = from.mem;
  to.priority = from.priority;
  to.execution_time = from.execution_time;
  to.arrival = from.arrival;
  to.deadline = from.deadline;
  to.postponements = from.postponements;
  to.transferred = from.transferred;
  to.robot = from.robot;
  to.reserved_ = from.reserved_;
}
static_assert(sizeof(mrta_task) == 64, "copy_task copies every field of mrta_task");

// A robot turn's view of its own robot's resources, read from the host
// when first needed and again only after the turn ran a task. Within a
// robot turn only a run on its robot (with the evictions it makes) changes
// that robot's running or reserved resources (model 5.1, 5.4): a refused
// run changes nothing, a postponement (5.2) moves no resources, and an
// award reserves on the receiver, never on the awarding robot (5.3). So
// these are the numbers the host would give at every read, without the
// calls. (The queued and undecided counts of `state()` may be stale: the
// auctions do not use them.)
class OwnRobot {
 public:
  // The kept numbers stay unset until first read (see below).
  // NOLINTNEXTLINE(clang-analyzer-optin.cplusplus.UninitializedObject)
  explicit OwnRobot(const mrta::Turn& turn) : turn_(turn) {}

  [[nodiscard]] const mrta_robot_state& state() {
    if (!state_known_) {
      turn_.state(state_);  // in place: no copy read back (Turn::state(out))
      state_known_ = true;
    }
    return state_;
  }
  [[nodiscard]] const mrta::Turn::RunningLoad& running_load() {
    if (!load_known_) {
      turn_.running_load(load_);
      load_known_ = true;
    }
    return load_;
  }
  // The robot's GPU, read as state() is (only for tasks with GPU needs).
  [[nodiscard]] const mrta_robot_gpu& gpu() {
    if (!gpu_known_) {
      gpu_ = turn_.gpu_state();
      gpu_known_ = true;
    }
    return gpu_;
  }
  // The model's fit test (section 2) on the robot's current resources, its
  // GPU too for a task with GPU needs (mrta::Turn::fits).
  [[nodiscard]] bool fits(const mrta_task& task) {
    return mrta::Turn::fits(state(), task) &&
           (!mrta::Turn::has_gpu_needs(task) ||
            mrta::Turn::device(gpu(), turn_.task_gpu(task)) != mrta::Turn::Device::none);
  }
  // with_gpu on this robot's GPU.
  [[nodiscard]] Bid with_gpu(const Bid& bid, const mrta_task& task) {
    if (!mrta::Turn::has_gpu_needs(task)) {
      return bid;
    }
    return mrta::bid::with_gpu(bid, gpu(), turn_.task_gpu(task));
  }
  // The turn asked the host to run a task here: read everything again.
  void ran() {
    state_known_ = false;
    load_known_ = false;
    gpu_known_ = false;
  }

 private:
  // Written when first read (the flags below say which are): by the host,
  // or all zeros when it refuses (Turn::state(out)). So not zeroed here.
  const mrta::Turn& turn_;
  mrta_robot_state state_;  // NOLINT(cppcoreguidelines-pro-type-member-init): see above
  mrta::Turn::RunningLoad load_;
  mrta_robot_gpu gpu_;  // NOLINT(cppcoreguidelines-pro-type-member-init): see above
  bool state_known_ = false;
  bool load_known_ = false;
  bool gpu_known_ = false;
};

// Step 1 of both auctions (model 6.2, 6.3): run every queued task that fits,
// in queue order. `buffer` is the allocator's own, kept from turn to turn.
// Returns the tasks still pending, in queue order, compacted in `buffer`:
// what pending() would read again, since a run without preemption evicts
// nothing and decides only its own task. `self` is read again only after
// a run (see OwnRobot).
inline std::span<const mrta_task> run_every_fitting_task(mrta::Turn& turn,
                                                         std::vector<mrta_task>& buffer,
                                                         OwnRobot& self) {
  const std::span<const mrta_task> pending = turn.pending(buffer);
  std::size_t kept = 0;
  // A kept task is moved down only past a task that ran: until then it is
  // in place already. (The host has just written the buffer field by
  // field; a whole-task copy reads it back in wider pieces, which stalls.)
  const auto keep = [&](std::size_t i) {
    if (kept != i) {
      copy_task(pending[i], buffer[kept]);
    }
    ++kept;
  };
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const mrta_task& task = pending[i];
    if (!self.fits(task)) {
      keep(i);
      continue;
    }
    const mrta_status status = turn.run(task);
    self.ran();
    if (status != MRTA_OK) {
      keep(i);
    }
  }
  return {buffer.data(), kept};
}

// The same for an allocator that keeps no view of its robot.
inline std::span<const mrta_task> run_every_fitting_task(mrta::Turn& turn,
                                                         std::vector<mrta_task>& buffer) {
  OwnRobot self(turn);
  return run_every_fitting_task(turn, buffer, self);
}

[[nodiscard]] inline Validity parse_validity(const std::string& text) {
  if (text == "any_branch") {
    return Validity::any_branch;
  }
  if (text == "above_sentinel") {
    return Validity::above_sentinel;
  }
  throw std::invalid_argument("valid_bids: '" + text +
                              "' is not \"any_branch\" or \"above_sentinel\"");
}

// Whether a bid of `value`, computed by a bid branch when `from_branch`, is
// valid under `rule`.
[[nodiscard]] constexpr bool is_valid(bool from_branch, double value, Validity rule) {
  if (!from_branch) {
    return false;
  }
  return rule == Validity::any_branch || value > kNoBid;
}

[[nodiscard]] constexpr bool is_valid(const Bid& bid, Validity rule) {
  return is_valid(bid.from_branch(), bid.value, rule);
}

// The answer with the highest valid bid under `rule`, ties broken
// uniformly at random with `random_below(n)` (called once, and only when n > 1
// answers tie), or nullptr when no bid is valid. Model 6.2 (ties: a
// documented choice). Allocation-free: the tied answers are counted, then
// the chosen one is found again in the same order.
template <class RandomBelow>
[[nodiscard]] const mrta_answer* highest_valid(std::span<const mrta_answer> answers, Validity rule,
                                               RandomBelow&& random_below) {
  std::size_t ties = 0;
  double best_value = 0;
  const mrta_answer* first = nullptr;
  for (const mrta_answer& answer : answers) {
    if (!is_valid(answer.kind == MRTA_ANSWER_BID, answer.value, rule)) {
      continue;
    }
    if (ties == 0 || answer.value > best_value) {
      ties = 1;
      best_value = answer.value;
      first = &answer;
    } else if (answer.value == best_value) {
      ++ties;
    }
  }
  if (ties <= 1) {
    return first;
  }
  std::size_t pick = random_below(ties);
  for (const mrta_answer& answer : answers) {
    if (is_valid(answer.kind == MRTA_ANSWER_BID, answer.value, rule) &&
        answer.value == best_value && pick-- == 0) {
      return &answer;
    }
  }
  return first;  // not reached: `pick` is below the number of ties
}

// The answer a bidder sends: a bid (flagged preemptive when it relies on
// eviction) or "no bid".
[[nodiscard]] inline mrta_answer to_answer(const Bid& bid) {
  mrta_answer answer{};
  if (bid.from_branch()) {
    answer.kind = MRTA_ANSWER_BID;
    answer.value = bid.value;
    answer.flags = bid.preemptive() ? MRTA_ANSWER_PREEMPTIVE : 0u;
  } else {
    answer.kind = MRTA_ANSWER_NO_BID;
    answer.value = kNoBid;
  }
  return answer;
}

}  // namespace mrta::bid

#endif  // MRTA_PLUGINS_COMMON_BID_HPP
