// U-Bound (`central`), model section 6.4 and section 10 ("Centralized"): one
// coordinator per area, outside the robots, with perfect knowledge of the
// robots of its area. Its turn runs, for every area, before the robots decide.
//
// The pool (built by the host) is this cycle's new tasks of the robots now in
// the area plus every task still queued on them. In queue order, each task:
//   - goes to the fitting robot of the area with the most free CPU + memory
//     (choice of 6.4; ties uniformly at random from the allocator's stream,
//     model 10); it runs there at once, with no transfer overhead;
//   - else, with preemption (5.4), to the robot where the eviction order
//     frees the least CPU + memory to make it fit (ties at random); the tasks
//     it evicts rejoin this cycle's pool in queue order, so the pool is
//     re-read after every preemptive placement;
//   - else it is surplus: queued (postponed, j += 1, failing at its deadline)
//     on the area's robots in round robin, the pointer kept per area across
//     cycles (model 10), so that a robot that moves carries its share away.
// The robots themselves do nothing: the coordinator decided every task.
#include <mrta/policy.hpp>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

class Central {
 public:
  static constexpr mrta::PluginInfo info{
      "central", "U-Bound: per-area coordinators place every task, with preemption", "1.0"};

  explicit Central(const mrta::Config& config)
      : round_robin_(static_cast<std::size_t>(config.run().n_areas > 0 ? config.run().n_areas : 0),
                     0) {}

  void robot_turn(mrta::Turn& /*turn*/) {}

  void coordinator_turn(mrta::Turn& turn) {
    const std::span<const int> robots = turn.area_robots(robots_);
    if (robots.empty()) {
      return;  // an area without robots has an empty pool
    }
    area_ = turn.area();
    // The round-robin pointer's robot, kept as an index for the turn: one
    // division per turn instead of one per surplus task.
    next_surplus_ =
        static_cast<std::size_t>(round_robin_.at(static_cast<std::size_t>(area_)) % robots.size());
    // The pool is read once and placed in order: a placement only takes its
    // own task out of the pool (run, queued as postponed, or failed) and
    // leaves the others and their order as they were. Only an eviction puts
    // tasks back, so the pool is read again after each preemptive placement
    // (reading it after every placement made a turn quadratic in its pool).
    for (;;) {
      const std::span<const mrta_task> pool = turn.pending(pool_);
      if (pool.empty()) {
        return;
      }
      read_states(turn, robots);
      bool evicted = false;
      for (const mrta_task& task : pool) {
        if (place(turn, robots, task)) {
          evicted = true;
          break;
        }
      }
      if (!evicted) {
        return;  // every task of the pool is decided: it is empty now
      }
    }
  }

 private:
  // The resources of the area's robots, rooms_[i] for robots[i], and what
  // runs on them. Nothing but this turn's own placements changes them during
  // the turn: an assign adds its task to its robot's running resources (the
  // host's own sum, done here too), an enqueue changes none (only queue
  // sizes, which this allocator does not look at), an eviction its robot's
  // (everything is read again then, with the pool).
  void read_states(const mrta::Turn& turn, std::span<const int> robots) {
    rooms_.resize(robots.size());
    fit_tied_.resize(robots.size());
    lowest_running_.assign(robots.size(), LowestRunning{});
    gpus_.clear();  // read again by the first task with GPU needs
    surplus_.clear();
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const mrta_robot_state s = turn.state(robots[i]);
      Room& room = rooms_[i];
      room.cpu_running = s.cpu_running;
      room.mem_running = s.mem_running;
      room.cpu_reserved = s.cpu_reserved;
      room.mem_reserved = s.mem_reserved;
      room.cpu_capacity = s.cpu_capacity;
      room.mem_capacity = s.mem_capacity;
      room.update();
    }
  }

  // Whether anything of a strictly lower priority than `priority` runs on
  // robots[i], the only tasks preemption may evict (model 5.4). When
  // nothing does, eviction cannot make room there and the coordinator need
  // not ask: most of its eviction questions are of this kind. The running
  // tasks are read when first needed after the robot last changed.
  bool may_evict_for(const mrta::Turn& turn, std::span<const int> robots, std::size_t i,
                     int priority) {
    LowestRunning& lowest = lowest_running_[i];
    if (!lowest.known) {
      lowest.known = true;
      lowest.any = false;
      for (const mrta_task& running : turn.running(running_, robots[i])) {
        if (!lowest.any || running.priority > lowest.priority) {
          lowest.priority = running.priority;
          lowest.any = true;
        }
      }
    }
    return lowest.any && lowest.priority > priority;
  }

  // Places the task; true when it evicted tasks (which rejoin the pool).
  bool place(mrta::Turn& turn, std::span<const int> robots, const mrta_task& task) {
    if (surely_surplus(task)) {
      queue_surplus(turn, robots, task);
      return false;
    }
    if (mrta::Turn::has_gpu_needs(task)) {
      return place_gpu(turn, robots, task);
    }
    if (const int index = most_free_fitting(turn, task); index >= 0) {
      const int robot = robots[static_cast<std::size_t>(index)];
      check(turn.assign(task, robot), "assign", task, robot);
      placed(static_cast<std::size_t>(index), task);
      return false;
    }
    if (const int index = cheapest_eviction(turn, robots, task); index >= 0) {
      const int robot = robots[static_cast<std::size_t>(index)];
      check(turn.assign(task, robot, /*preempt=*/true), "assign with preemption", task, robot);
      return true;
    }
    remember_surplus(task);
    queue_surplus(turn, robots, task);
    return false;
  }

  // The kept state of robot i after an assign without eviction: the host's
  // start adds the task to cpu_running and mem_running, and the same
  // additions here give the state it would report, bit for bit, without
  // asking. It runs there beside what ran before.
  void placed(std::size_t i, const mrta_task& task) {
    Room& room = rooms_[i];
    room.cpu_running += task.cpu;
    room.mem_running += task.mem;
    room.update();
    LowestRunning& lowest = lowest_running_[i];
    if (lowest.known && (!lowest.any || task.priority > lowest.priority)) {
      lowest.priority = task.priority;
      lowest.any = true;
    }
  }

  // The surplus goes to the area's robots in round robin (model 10).
  // The GPU rule of the placement (docs/allocators.md, "GPU"): a task with
  // GPU needs goes to a fitting robot (every typed resource, the host's
  // rule) where it would run on the GPU, the one with the most free CPU +
  // memory + GPU + GPU memory; when it runs on no GPU, to the fitting robot
  // with the most free CPU + memory, as published. Ties are drawn as in
  // most_free_fitting. Then eviction and the surplus as for any task, but
  // it is not remembered as surplus: a task without GPU needs of the same
  // size may fit where it did not. (A surplus of smaller CPU and memory
  // needs is its surplus too: it needs them on a GPU as well.)
  bool place_gpu(mrta::Turn& turn, std::span<const int> robots, const mrta_task& task) {
    const mrta_task_gpu need = turn.task_gpu(task);
    if (gpus_.size() != robots.size()) {
      gpus_.resize(robots.size());
      for (std::size_t i = 0; i < robots.size(); ++i) {
        gpus_[i] = turn.gpu_state(robots[i]);
      }
    }
    tied_.clear();
    bool on_gpu = false;
    double best = 0;
    for (std::size_t i = 0; i < rooms_.size(); ++i) {
      const Room& room = rooms_[i];
      const mrta::Turn::Device where = mrta::Turn::device(gpus_[i], need);
      if (room.cpu_used + task.cpu > room.cpu_capacity ||
          room.mem_used + task.mem > room.mem_capacity || where == mrta::Turn::Device::none) {
        continue;
      }
      const bool gpu = where == mrta::Turn::Device::gpu;
      const mrta_robot_gpu& g = gpus_[i];
      const double free = gpu ? room.free + ((g.capacity - g.running - g.reserved) +
                                             (g.mem_capacity - g.mem_running - g.mem_reserved))
                              : room.free;
      if (tied_.empty() || (gpu && !on_gpu) || (gpu == on_gpu && free > best)) {
        tied_.assign(1, static_cast<int>(i));
        on_gpu = gpu;
        best = free;
      } else if (gpu == on_gpu && free == best) {
        tied_.push_back(static_cast<int>(i));
      }
    }
    if (const int index = draw(turn, tied_); index >= 0) {
      const auto i = static_cast<std::size_t>(index);
      check(turn.assign(task, robots[i]), "assign", task, robots[i]);
      placed(i, task);
      if (on_gpu) {
        gpus_[i].running += need.gpu;
        gpus_[i].mem_running += need.mem;
      }
      return false;
    }
    if (const int index = cheapest_eviction(turn, robots, task); index >= 0) {
      const int robot = robots[static_cast<std::size_t>(index)];
      check(turn.assign(task, robot, /*preempt=*/true), "assign with preemption", task, robot);
      return true;
    }
    queue_surplus(turn, robots, task);
    return false;
  }

  void queue_surplus(mrta::Turn& turn, std::span<const int> robots, const mrta_task& task) {
    const int robot = robots[next_surplus_];
    ++round_robin_[static_cast<std::size_t>(area_)];
    next_surplus_ = next_surplus_ + 1 == robots.size() ? 0 : next_surplus_ + 1;
    check(turn.enqueue(task, robot), "enqueue", task, robot);
  }

  // Whether a task needs at least the CPU and the memory of a task found
  // surplus earlier in this reading of the pool: then it is surplus too,
  // and the coordinator need not look at the robots again (most of the
  // pool is such tasks, decided again every cycle until their deadline).
  // Exact, because everything the verdict rests on only gets worse for
  // the later task until the pool is read again:
  //   - no robot fits it: the robots' used resources only grow (an assign
  //     without preemption), and a rounded sum grows with its terms;
  //   - eviction cannot make it fit: the pool is in priority order, so the
  //     later task's priority number is at least as large, its eviction
  //     candidates are a prefix of the earlier task's, in the same order
  //     (tasks started since have no larger priority number than it, so
  //     none of them is a candidate), and the rounded running totals left
  //     after each victim are as large or larger.
  // Neither path draws from the random stream for a surplus task, so the
  // stream is consumed the same. An eviction makes the pool be read again,
  // and read_states forgets these tasks.
  bool surely_surplus(const mrta_task& task) const {
    // Without early exit: whether a need is met is as good as random, and
    // the list is short.
    bool surplus = false;
    for (const Need& need : surplus_) {
      surplus = surplus | ((task.cpu >= need.cpu) & (task.mem >= need.mem));
    }
    return surplus;
  }
  void remember_surplus(const mrta_task& task) {
    // The first few needs found surplus are enough: the tasks come from a
    // few types, and a later surplus task usually meets one of them.
    if (surplus_.size() < kSurplusKept) {
      surplus_.push_back({task.cpu, task.mem});
    }
  }

  // The fitting robot with the most free CPU + memory (its index in the
  // area's robots); -1 when none fits. Whether a robot fits, and whether it
  // is the freest, change from task to task as good as at random: the
  // robots are compared with selects, not branches, which were mostly
  // mispredicted. One pass: the ties are the fitting robots as free as the
  // freest so far, in index order, started again at a strictly freer one
  // (so they end as the fitting robots as free as the freest).
  int most_free_fitting(const mrta::Turn& turn, const mrta_task& task) {
    const std::size_t n = rooms_.size();
    bool any = false;
    double best_free = 0;
    std::size_t count = 0;
    int* const tied = fit_tied_.data();
    for (std::size_t i = 0; i < n; ++i) {
      const Room& room = rooms_[i];
      // The model's fit test (mrta::Turn::fits), both sides evaluated:
      // (running + reserved) + need <= capacity, the same sums.
      const bool fit = (room.cpu_used + task.cpu <= room.cpu_capacity) &
                       (room.mem_used + task.mem <= room.mem_capacity);
      const bool better = fit & (!any | (room.free > best_free));
      const bool tie = fit & any & (room.free == best_free);
      // The selects as masks: the compiler turned the conditional
      // assignments back into branches.
      const std::uint64_t keep = static_cast<std::uint64_t>(better) - 1;  // all ones unless better
      count &= keep;
      tied[count] = static_cast<int>(i);
      count += static_cast<std::size_t>(better | tie);
      best_free = std::bit_cast<double>((std::bit_cast<std::uint64_t>(best_free) & keep) |
                                        (std::bit_cast<std::uint64_t>(room.free) & ~keep));
      any = any | fit;
    }
    if (count == 0) {
      return -1;
    }
    return count == 1 ? tied[0] : tied[turn.random_below(count)];
  }

  // The robot where preemption frees the least CPU + memory (its index);
  // -1 when eviction cannot make room anywhere.
  int cheapest_eviction(const mrta::Turn& turn, std::span<const int> robots,
                        const mrta_task& task) {
    if (task.priority >= kLowPriority) {
      // Nothing runs at a strictly lower priority than low (model 2, the
      // ABI's 1..3): no robot's running tasks need be read to know it.
      return -1;
    }
    tied_.clear();
    double best_cost = 0;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      if (!may_evict_for(turn, robots, i, task.priority)) {
        continue;  // eviction_cost would say it cannot
      }
      const double cost = turn.eviction_cost(task, robots[i]);
      if (cost < 0) {
        continue;
      }
      if (tied_.empty() || cost < best_cost) {
        tied_.assign(1, static_cast<int>(i));
        best_cost = cost;
      } else if (cost == best_cost) {
        tied_.push_back(static_cast<int>(i));
      }
    }
    return draw(turn, tied_);
  }

  // One of the tied robots (indices), uniformly from the allocator's stream
  // (no draw when there is no tie).
  static int draw(const mrta::Turn& turn, const std::vector<int>& tied) {
    if (tied.empty()) {
      return -1;
    }
    return tied.size() == 1 ? tied.front() : tied[turn.random_below(tied.size())];
  }

  // A refused placement would leave the task in the pool for ever: an error.
  static void check(mrta_status status, const char* what, const mrta_task& task, int robot) {
    if (status != MRTA_OK) {
      throw std::runtime_error(std::string("central: ") + what + " of task " +
                               std::to_string(task.id) + " on robot " + std::to_string(robot) +
                               " was refused (status " + std::to_string(status) + ")");
    }
  }

  static constexpr int kLowPriority = 3;    // mrta_task::priority: 1 high .. 3 low
  std::vector<std::uint64_t> round_robin_;  // per area, across cycles
  int area_ = 0;                            // of this turn
  std::size_t next_surplus_ = 0;            // round_robin_[area_] % robots (this turn's robots)
  // Buffers kept from turn to turn, so that a turn allocates nothing.
  std::vector<int> robots_;      // the area's robots
  std::vector<mrta_task> pool_;  // the area pool
  // A robot's state as this turn knows it, with what the choice reads
  // computed once per change rather than once per task.
  struct Room {
    double cpu_running = 0, mem_running = 0, cpu_reserved = 0, mem_reserved = 0;
    double cpu_capacity = 0, mem_capacity = 0;
    double cpu_used = 0, mem_used = 0;  // running + reserved (the fit test's left sums)
    double free = 0;                    // free CPU + free memory (mrta::Turn::free_cpu, free_mem)
    void update() {
      cpu_used = cpu_running + cpu_reserved;
      mem_used = mem_running + mem_reserved;
      free =
          (cpu_capacity - cpu_running - cpu_reserved) + (mem_capacity - mem_running - mem_reserved);
    }
  };
  std::vector<Room> rooms_;  // of robots_, this turn
  struct LowestRunning {
    bool known = false;  // read since the robot last changed
    bool any = false;    // anything runs there
    int priority = 0;    // the lowest priority running (the largest number)
  };
  std::vector<LowestRunning> lowest_running_;  // of robots_, this turn
  struct Need {
    double cpu, mem;
  };
  static constexpr std::size_t kSurplusKept = 8;
  std::vector<Need> surplus_;         // needs of tasks found surplus (surely_surplus)
  std::vector<mrta_task> running_;    // buffer of may_evict_for
  std::vector<int> tied_;             // indices of the robots tied for the best choice
  std::vector<int> fit_tied_;         // most_free_fitting's ties, one per robot
  std::vector<mrta_robot_gpu> gpus_;  // of robots_, this turn (place_gpu; empty: not read)
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(Central)
