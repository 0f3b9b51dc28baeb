// The world: robots, areas, tasks, and the mechanics of model section 5.
//
// Allocators never touch it directly: they ask the host, and the host calls
// these methods, which refuse (with an mrta_status) anything the model does
// not allow. Resource changes happen only here and in the event handlers
// this class schedules on the kernel (completions and transfer landings).
#ifndef MRTA_WORLD_HPP
#define MRTA_WORLD_HPP

#include <mrta/policy.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "kernel.hpp"
#include "mobility.hpp"
#include "scenario.hpp"
#include "trace.hpp"

namespace mrta {

// Phases of a cycle, in the order they run (model section 1).
enum Phase : int { kFinish = 0, kLand = 1, kMove = 2, kArrive = 3, kDecide = 4, kSample = 5 };

using TaskId = std::uint64_t;

enum class TaskState : std::uint8_t { Queued, Reserved, Running, Completed, Failed };

struct Task {
  TaskId id = 0;
  double cpu = 0;
  double mem = 0;
  int priority = 1;
  int execution_time = 1;
  Time arrival = 0;
  Time deadline = 0;  // last cycle it may start
  int postponements = 0;
  int robot = 0;   // holder: queue, reservation or running
  int origin = 0;  // the robot it arrived at (a failed robot's task returns there)
  bool transferred = false;
  bool lost = false;  // failed because its robot failed (docs/model.md "Robot failures")
  // GPU (model "Heterogeneous processors", gpu.cpp): whether it runs, or is
  // reserved, on its robot's GPU, and its GPU needs (World::gpu_need; 0:
  // none).
  std::uint8_t on_gpu = 0;
  std::uint16_t gpu_type = 0;
  TaskState state = TaskState::Queued;
  // With preemption.evicted = "resume": the work it did before its
  // evictions, in cycles of its CPU execution time (a cycle on a GPU does
  // gpu_speedup of them, rounded down), below execution_time. 0 otherwise,
  // and after a robot failure returns it (from scratch). (In what was
  // padding: a Task stays 104 bytes.)
  std::int32_t done = 0;
  Time decided_at = -1;  // cycle of its last decision (one per cycle)
  Time started = -1;
  std::uint64_t start_order = 0;  // tie-break "most recently started"
  // Running: its completion; reserved: its landing (a robot failure
  // cancels either).
  EventId completion = 0;
};

struct Robot {
  double cpu_capacity = 100;
  double mem_capacity = 100;
  double cpu_running = 0;
  double mem_running = 0;
  double cpu_reserved = 0;
  double mem_reserved = 0;
  int area = 0;
  // False while the robot is failed: it takes no turn, receives no offer and
  // is in no area's list (docs/model.md "Robot failures").
  bool up = true;
  std::vector<TaskId> queue;    // sorted by (priority, deadline, arrival, id)
  std::vector<TaskId> running;  // in start order
  // The priority of running[i], kept beside it: an eviction plan learns
  // whether there is anything to evict without a lookup of every task.
  std::vector<int> running_priority;
  // The running tasks' CPU and memory per priority (index 0 = priority 1),
  // summed in start order when asked (World::running_load), then kept: a
  // start adds its task last, as a fresh sum would; a removal drops them.
  // The same sums, bit for bit, as a fresh loop over the list.
  // (Mutable: a cache the world fills on a const read.)
  mutable std::array<double, 3> load_cpu{};
  mutable std::array<double, 3> load_mem{};
  mutable bool load_known = false;
  // Queued tasks not yet decided at cycle undecided_at (World::undecided):
  // kept as the queue changes, so reading it costs no scan of the queue.
  std::size_t undecided = 0;
  Time undecided_at = -1;
};

// A robot's GPU (capacity 0: none) and what its tasks use, as for the CPU
// (World::gpu; docs/model.md, "Heterogeneous processors"). Kept beside the
// robots, not in them: a Robot stays the size it was without GPUs.
struct RobotGpu {
  double capacity = 0;
  double mem_capacity = 0;
  double running = 0;
  double mem_running = 0;
  double reserved = 0;
  double mem_reserved = 0;
};

// Observers of what happens in the world (metrics, plugin notifications).
class WorldObserver {
 public:
  virtual ~WorldObserver() = default;
  virtual void on_arrival(const Task& /*task*/) {}
  virtual void on_start(const Task& /*task*/) {}
  virtual void on_complete(const Task& /*task*/) {}
  virtual void on_fail(const Task& /*task*/) {}
  virtual void on_postpone(const Task& /*task*/) {}
  virtual void on_preempt(const Task& /*task*/) {}
  virtual void on_transfer(const Task& /*task*/, int /*from*/) {}
  // A robot failure sent the task back to its origin robot's queue.
  virtual void on_return(const Task& /*task*/, int /*from*/) {}
  // With mobility.hold_range only: a transfer reached its land phase, with
  // both robots in range (it starts) or not (it went back to `from`).
  virtual void on_transfer_landed(const Task& /*task*/, int /*from*/, bool /*in_range*/) {}
  // With mobility.hold_range only: a transfer in flight whose receiver
  // failed never lands; it failed (counted as a landing would count it).
  virtual void on_flight_lost(const Task& /*task*/, int /*from*/) {}
};

class World {
 public:
  // `seed` seeds the mobility stream (derive_seed(seed, "mobility")) when
  // the scenario enables `[mobility]`; it is not read otherwise.
  World(const Scenario& scenario, EventQueue& kernel, std::uint64_t seed = 0);

  void add_observer(WorldObserver* observer) { observers_.push_back(observer); }

  [[nodiscard]] int robot_count() const { return static_cast<int>(robots_.size()); }
  [[nodiscard]] int area_count() const { return n_areas_; }
  [[nodiscard]] const Robot& robot(int id) const { return robots_[static_cast<std::size_t>(id)]; }
  // A task that is alive: queued, reserved or running. A finished task
  // (completed or failed) is folded into the counts and its slot reused,
  // so memory follows the tasks alive, not the run's history.
  // REQUIRES: has_task(id).
  [[nodiscard]] const Task& task(TaskId id) const { return slots_[slot_of(id)]; }
  [[nodiscard]] bool has_task(TaskId id) const { return find_slot(id) != kNoSlot; }
  // The task if it is alive, else null: has_task and task in one lookup.
  [[nodiscard]] const Task* find_task(TaskId id) const {
    const std::uint32_t slot = find_slot(id);
    return slot == kNoSlot ? nullptr : &slots_[slot];
  }
  // A task that arrived and has completed or failed since.
  [[nodiscard]] bool finished(TaskId id) const { return id < next_id_ && !has_task(id); }
  // Tasks alive now, and the most that were at once (memory reports).
  [[nodiscard]] std::size_t tasks_alive() const { return slots_.size() - free_slots_.size(); }
  [[nodiscard]] std::size_t task_slots() const { return slots_.size(); }
  [[nodiscard]] Time now() const { return kernel_.now(); }

  // Hop distance between areas; -1 when unreachable. A breadth-first
  // search over the area graph (no count x count matrix is kept).
  [[nodiscard]] int hops(int area_a, int area_b) const;
  // Whether robot b is within the transfer range of robot a.
  [[nodiscard]] bool in_range(int a, int b) const;
  // Robots in range of `robot`, itself excluded, in id order. What it costs
  // is what is in range (the robots of the areas within range_hops), not
  // the fleet, except for range "all".
  [[nodiscard]] std::vector<int> robots_in_range(int robot) const;
  // The same into `out` (cleared first), reusing its memory.
  void robots_in_range(int robot, std::vector<int>& out) const;
  // The robots now in `area`, in id order. Valid until the next move.
  [[nodiscard]] const std::vector<int>& robots_in_area(int area) const;

  // Undecided queued tasks of `robot` this cycle (is_pending of its queue).
  [[nodiscard]] std::size_t undecided(int robot_id) const {
    const Robot& r = robot(robot_id);
    return r.undecided_at == now() ? r.undecided : r.queue.size();
  }

  // Cache hints, with no effect on the state: a large fleet's robots, queues
  // and task slots do not fit the caches, and the robots take their turns
  // (and receive arrivals) in a random order, so each first touch of a robot
  // would otherwise wait for memory. The cycle driver knows which robots
  // come next and asks for them a few steps ahead.
  void prefetch_robot(int id) const {
    const auto* p = reinterpret_cast<const char*>(&robots_[static_cast<std::size_t>(id)]);
    for (std::size_t offset = 0; offset < sizeof(Robot); offset += 64) {
      __builtin_prefetch(p + offset);
    }
  }
  // The task slots of the robot's queue (and the queue itself): what its
  // turn reads first. Best after prefetch_robot(id) had time to land.
  void prefetch_queue(int id) const {
    const Robot& r = robots_[static_cast<std::size_t>(id)];
    for (const TaskId task : r.queue) {
      const std::uint32_t slot = find_slot(task);
      if (slot != kNoSlot) {
        const auto* p = reinterpret_cast<const char*>(&slots_[slot]);
        __builtin_prefetch(p);
        __builtin_prefetch(p + sizeof(Task) - 1);
      }
    }
  }
  // The last task of the robot's queue: an arrival is compared with it first.
  void prefetch_queue_back(int id) const {
    const Robot& r = robots_[static_cast<std::size_t>(id)];
    if (!r.queue.empty()) {
      const std::uint32_t slot = find_slot(r.queue.back());
      if (slot != kNoSlot) {
        __builtin_prefetch(&slots_[slot]);
      }
    }
  }

  [[nodiscard]] bool fits(const Task& task, int robot) const;

  // --- GPU (docs/model.md "Heterogeneous processors"; gpu.cpp) ------------
  // What a task type with gpu > 0 needs on a GPU; gpu_need(0) needs none.
  struct GpuNeed {
    double gpu = 0;
    double mem = 0;
    double speedup = 1;
    bool only = false;
  };
  [[nodiscard]] const GpuNeed& gpu_need(const Task& task) const {
    return gpu_needs_[task.gpu_type];
  }
  // The arrivals' type indices are those of `names` (a trace read from a
  // file): each maps to the scenario's task type of that id (none: no GPU
  // needs). By default they are the scenario's own type indices.
  void map_arrival_types(const std::vector<std::string>& names);
  enum class Device : std::uint8_t { cpu, gpu, none };
  // Where `task` would run on `robot` now (model rule: on the GPU when it
  // fits there, else on the CPU unless it is gpu_only). CPU and memory
  // are not looked at: fits() does.
  [[nodiscard]] Device device(const Task& task, int robot) const;
  // The execution time of `task` where it runs: ceil(time / speed-up), at
  // least 1 cycle, on a GPU; its own time on a CPU.
  [[nodiscard]] int execution_time_on(const Task& task, bool on_gpu) const;
  // What a start of `task` there runs: execution_time_on, less the work it
  // kept from its evictions (Task::done; preemption.evicted = "resume"),
  // at least 1 cycle.
  [[nodiscard]] int remaining_time_on(const Task& task, bool on_gpu) const;
  [[nodiscard]] bool gpu_on() const { return gpu_on_; }
  // The robot's GPU (all 0 for a robot without one).
  [[nodiscard]] const RobotGpu& gpu(int id) const {
    static const RobotGpu none;
    return gpus_.empty() ? none : gpus_[static_cast<std::size_t>(id)];
  }
  // The CPU and memory of `robot`'s running tasks per priority (index 0 =
  // priority 1), summed in start order: the bid function's active load
  // (model 6.2). An auction asks it of every bidder for every offer it
  // cannot fit freely, so it is summed again only after the running list
  // changed (the sums of an unchanged list are the same, bit for bit).
  void running_load(int robot, double* cpu, double* mem) const;
  // An undecided queued task of `robot` this cycle. (Inline: the host asks
  // for every task of every turn, and every placement.)
  [[nodiscard]] bool is_pending(TaskId id, int robot) const {
    return pending_task(id, robot) != nullptr;
  }
  // The same, giving the task; null when it is not pending there.
  [[nodiscard]] const Task* pending_task(TaskId id, int robot) const {
    const Task* t = find_task(id);
    return t != nullptr && t->robot == robot && undecided_queued(*t) ? t : nullptr;
  }
  // A queued task not decided yet this cycle.
  [[nodiscard]] bool undecided_queued(const Task& t) const {
    return t.state == TaskState::Queued && t.decided_at != now();
  }

  // --- Environment -------------------------------------------------------
  TaskId arrive(const Arrival& arrival);
  // A failed robot's area changes too (it rejoins the area it is assigned
  // when it is repaired), but it is in no area's list until then.
  void move(int robot, int area);

  // --- Robot failures (docs/model.md "Robot failures") --------------------
  struct FailurePolicy {
    bool return_running = false;  // running and incoming tasks go to their origin's queue
    bool hold_queue = true;       // the queue waits for the repair (else it is lost)
  };
  void set_failure_policy(FailurePolicy policy) { failure_policy_ = policy; }
  [[nodiscard]] bool is_up(int robot_id) const { return robot(robot_id).up; }
  [[nodiscard]] int robots_up() const { return robot_count() - robots_down_; }
  // The robot fails now: its running tasks and the transfers reserved on it
  // fail or return to their origin, its queue is held or lost, and it leaves
  // its area. REQUIRES: it is up.
  void fail_robot(int robot_id);
  // The robot is repaired now and rejoins the area it is assigned.
  // REQUIRES: it is down.
  void repair_robot(int robot_id);

  // --- Movement (docs/model.md "Movement"; world_mobility.cpp) ------------
  // Null unless the scenario enables `[mobility]`.
  [[nodiscard]] const Mobility* mobility() const { return mobility_.get(); }
  Mobility* mobility() { return mobility_.get(); }
  // The move phase with mobility on: positions to this cycle's, then each
  // robot's area from its position, and the neighbour grid again.
  void move_mobile();
  // The areas and the neighbour grid from the positions as they are (after
  // a test placed robots by hand).
  void sync_mobility();

  // --- Mechanics (model section 5) ----------------------------------------
  // Starts a queued task on `robot` now (5.1). With preempt, first evicts
  // strictly lower-priority running tasks there (5.4).
  mrta_status run(TaskId id, int robot, bool preempt);
  // Postpones (j += 1), or fails the task when its deadline is reached (5.2).
  mrta_status postpone(TaskId id);
  // Moves a queued task to another robot's queue, then postpones it there
  // (the coordinator's surplus, model 6.4).
  mrta_status enqueue(TaskId id, int robot);
  // Transfer award (5.3): the receiver reserves the task's resources now;
  // it starts there at the next cycle's land phase.
  // `extra_delay` cycles more in flight (a late award message, docs/model.md
  // "Lossy messages"): it lands at now + 1 + extra_delay.
  mrta_status reserve(TaskId id, int receiver, bool preempt, int extra_delay = 0);
  // What reserve() would answer, changing nothing.
  [[nodiscard]] mrta_status can_reserve(TaskId id, int receiver, bool preempt) const;
  // Why a queued task may not move to `receiver` at all (moved already, at
  // its deadline while that is off, out of range or down); MRTA_OK if it may.
  [[nodiscard]] mrta_status transfer_refusal(const Task& task, int receiver) const;
  // What MRTA_PREEMPT would evict on `robot` to fit `task` (5.4). Empty and
  // possible=true when it fits already.
  struct EvictionPlan {
    bool possible = false;
    std::vector<TaskId> victims;
    double freed = 0;  // CPU + memory of the victims
  };
  [[nodiscard]] EvictionPlan eviction_plan(const Task& task, int robot) const;
  // The same without the list of victims, allocating nothing: whether
  // eviction can make `task` fit on `robot`, and the CPU + memory it frees
  // (0 when it cannot, or when it fits already).
  [[nodiscard]] bool eviction_freed(const Task& task, int robot, double& freed) const;

  // Postpones every undecided queued task (end of the decide phase).
  void postpone_undecided();

  // Throws std::logic_error when an invariant of the model is broken:
  // capacity, resource bookkeeping, one state per task, consistent queues.
  void check_invariants() const;

  struct Counts {
    std::uint64_t arrived = 0, queued = 0, reserved = 0, running = 0, completed = 0, failed = 0;
    std::uint64_t& of(TaskState state);
    bool operator==(const Counts&) const = default;
  };
  // Kept up to date at every change of a task's state: the per-cycle
  // metrics read it, so it must not cost a scan of every task that ever
  // arrived (that made a run quadratic in its cycles).
  [[nodiscard]] const Counts& counts() const { return counts_; }

 private:
  static constexpr std::uint32_t kNoSlot = 0xffffffffU;
  [[nodiscard]] std::uint32_t find_slot(TaskId id) const {
    if (id < first_window_id_ || id >= next_id_) {
      return kNoSlot;
    }
    return window_[window_front_ + static_cast<std::size_t>(id - first_window_id_)];
  }
  [[nodiscard]] std::uint32_t slot_of(TaskId id) const { return find_slot(id); }
  Task& mutable_task(TaskId id) { return slots_[slot_of(id)]; }
  // Folds a task that has just finished: frees its slot for the next
  // arrival and drops the window's finished head.
  void retire(TaskId id);
  Robot& mutable_robot(int id) { return robots_[static_cast<std::size_t>(id)]; }
  // A new cycle makes every queued task undecided again.
  void refresh_undecided(Robot& robot) const;
  void insert_queued(Robot& robot, const Task& inserted);
  void remove_queued(Robot& robot, const Task& removed);
  // A queued task (alive, state Queued), or null: one lookup for the
  // mechanics that act on one.
  Task* queued_task(TaskId id) {
    const std::uint32_t slot = find_slot(id);
    return slot != kNoSlot && slots_[slot].state == TaskState::Queued ? &slots_[slot] : nullptr;
  }
  // postpone() of a queued task.
  void postpone(Task& task);
  void start(Task& task, int robot);
  void evict(TaskId id);
  // Adds the cycles `task` ran since its start (now - started) to its
  // Task::done, as work: its CPU execution time's cycles. REQUIRES:
  // running.
  void keep_work(Task& task) const;
  // Takes a task out of its robot's running list (and the priorities beside it).
  static void remove_running(Robot& robot, TaskId id);
  // eviction_plan and eviction_freed: fills `victims` when it is not null.
  bool plan_eviction(const Task& task, int robot, std::vector<TaskId>* victims,
                     double& freed) const;
  struct EvictionCandidate {
    int priority;
    std::uint64_t start_order;
    double cpu, mem;
    TaskId id;
    double gpu, gpu_mem;  // what it holds on the GPU (0 when on the CPU)
  };
  // The device rule of device() against GPU use given as sums (an
  // eviction plan's, with its victims taken out).
  [[nodiscard]] Device device_with(const Task& task, const RobotGpu& gpu, double gpu_used,
                                   double gpu_mem_used) const;
  // The GPU resources of `task` on `robot`: `sign` +1 takes, -1 gives back,
  // into the running (reserved = false) or reserved sums. Nothing for a
  // task on the CPU.
  void hold_gpu(const Task& task, int robot, bool reserved, double sign);
  // The GPU part of check_invariants.
  void check_gpu_invariants() const;
  // Scratch of plan_eviction, kept from call to call (a World belongs to
  // one thread).
  mutable std::vector<EvictionCandidate> eviction_candidates_;
  // Evicts what a preemptive placement of `task` on `robot` needs (5.4);
  // false when eviction cannot make it fit. REQUIRES: it does not fit.
  bool evict_for(const Task& task, int robot);
  // The victims' list of evict_for, kept from call to call so that an
  // eviction allocates nothing.
  std::vector<TaskId> eviction_victims_;
  void complete(TaskId id);
  void land(TaskId id);
  // With mobility.hold_range: whether the landing task's two robots are
  // still in range; if not, the task is back in its sender's queue (or has
  // failed at its deadline) and the reservation is released.
  bool landed_in_range(Task& task);
  void fail(Task& task);
  // fail() of a task lost with its failed robot.
  void lose(Task& task);
  // What a robot failure does with one of its running or reserved tasks
  // (already out of the robot's lists and sums).
  void displace(Task& task, int failed_robot);
  void leave_area(int robot_id);
  void join_area(int robot_id);
  // Every change of a task's state goes through here, for counts_.
  void set_state(Task& task, TaskState state);
  // The counts from a scan of the tasks alive (check_invariants).
  [[nodiscard]] Counts counted() const;
  template <class F>
  void for_each_alive(F&& f) const;

  template <class F>
  void notify(F&& f) {
    for (WorldObserver* observer : observers_) {
      f(*observer);
    }
  }

  EventQueue& kernel_;
  std::vector<Robot> robots_;
  // Tasks alive, in reusable slots; ids stay the arrival order (they are
  // what allocators and diagnostics see). window_ maps the ids from
  // first_window_id_ to next_id_ to their slots: ids arrive in order and
  // live a bounded time, so it holds about the ids of the tasks alive.
  std::vector<Task> slots_;
  std::vector<std::uint32_t> free_slots_;
  std::vector<std::uint32_t> window_;
  std::size_t window_front_ = 0;
  TaskId first_window_id_ = 0;
  TaskId next_id_ = 0;
  Counts counts_;
  int n_areas_ = 0;
  int range_hops_ = 0;
  bool transfer_at_deadline_ = true;
  // preemption.evicted = "resume": an evicted task keeps the work it did.
  bool resume_evicted_ = false;
  int laxity_ = 0;
  FailurePolicy failure_policy_;
  int robots_down_ = 0;
  // The area graph as adjacency lists (compressed: the neighbours of area a
  // are neighbours_[first_neighbour_[a] .. first_neighbour_[a + 1])).
  std::vector<int> first_neighbour_;
  std::vector<int> neighbours_;
  // The areas within `radius` hops of `area` (itself first), in breadth-first
  // order; stops early once `target` is reached (when >= 0). Uses the
  // scratch below: a World belongs to one thread.
  const std::vector<int>& areas_within(int area, int radius, int target) const;
  mutable std::vector<int> bfs_areas_;            // the areas found, in order
  mutable std::vector<int> bfs_hops_;             // per area, valid when stamped
  mutable std::vector<std::uint32_t> bfs_stamp_;  // per area: search that reached it
  mutable std::uint32_t bfs_search_ = 0;          // the current search
  // The robots of each area. A move swaps a robot out of its list in O(1)
  // (area_slot_ is its index there) and marks the lists it changed
  // unsorted; a read sorts a list again (by id) the first time it is read
  // after the moves.
  void sort_area(int area) const;
  mutable std::vector<std::vector<int>> area_robots_;
  mutable std::vector<std::uint8_t> area_unsorted_;
  mutable std::vector<std::size_t> area_slot_;  // per robot
  std::uint64_t next_start_order_ = 0;
  std::vector<WorldObserver*> observers_;
  std::unique_ptr<Mobility> mobility_;
  bool hold_range_ = false;
  // With hold_range_: the sender of each reserved transfer, by task.
  std::vector<std::pair<TaskId, int>> in_flight_;
  // GPU: on when a robot has a GPU and a task type may use one; else no task
  // has GPU needs and nothing of it runs. gpu_needs_[0] is "none";
  // gpu_type_of_[arrival type] the Task::gpu_type of its arrivals.
  bool gpu_on_ = false;
  std::vector<GpuNeed> gpu_needs_;
  std::vector<RobotGpu> gpus_;  // per robot; empty when no robot has a GPU
  std::vector<std::uint16_t> gpu_type_of_;
  std::vector<std::string> type_ids_;  // of gpu_type_of_'s default (the scenario's)
  void init_gpu(const Scenario& scenario);
};

}  // namespace mrta

#endif  // MRTA_WORLD_HPP
