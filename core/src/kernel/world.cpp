#include "world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace mrta {
namespace {

bool queue_before(const Task& a, const Task& b) {
  // Queue order (model section 4): priority, then earliest deadline, then
  // arrival order. Without short circuits: one hard-to-predict branch on
  // the result instead of one per key.
  const bool by_deadline = (a.deadline < b.deadline) | ((a.deadline == b.deadline) & (a.id < b.id));
  return (a.priority < b.priority) | ((a.priority == b.priority) & by_deadline);
}

// Removes ids[i], keeping the order (queue order, start order): an
// element at a time rather than vector::erase's memmove call, since the
// lists are a few ids long.
void erase_at(std::vector<TaskId>& ids, std::size_t i) {
  // Carried down from the back: a plain forward copy loop is turned back
  // into a memmove call by the compiler.
  TaskId* data = ids.data();
  TaskId carry = ids.back();
  for (std::size_t k = ids.size() - 1; k > i; --k) {
    std::swap(carry, data[k - 1]);
  }
  ids.pop_back();
}

// The index of `id` in `ids`. REQUIRES: it is there.
std::size_t index_of(const std::vector<TaskId>& ids, TaskId id) {
  std::size_t i = 0;
  while (ids[i] != id) {
    ++i;
  }
  return i;
}

}  // namespace

World::World(const Scenario& scenario, EventQueue& kernel, std::uint64_t seed)
    : kernel_(kernel),
      n_areas_(scenario.n_areas),
      range_hops_(scenario.range_hops),
      transfer_at_deadline_(scenario.transfer_at_deadline),
      resume_evicted_(scenario.preemption.evicted == PreemptionSpec::Evicted::Resume),
      laxity_(scenario.laxity) {
  robots_.reserve(scenario.robots.size());
  for (const RobotSpec& spec : scenario.robots) {
    Robot robot;
    robot.cpu_capacity = spec.cpu_capacity;
    robot.mem_capacity = spec.mem_capacity;
    robot.area = scenario.start_area;
    robots_.push_back(std::move(robot));
  }
  // Areas are vertices of an undirected graph; the transfer range is a hop
  // distance over it (model section 3). Adjacency lists, by counting sort
  // of the edge ends: linear in areas and edges.
  const auto n = static_cast<std::size_t>(n_areas_);
  first_neighbour_.assign(n + 1, 0);
  for (const auto& [a, b] : scenario.area_edges) {
    ++first_neighbour_[static_cast<std::size_t>(a) + 1];
    ++first_neighbour_[static_cast<std::size_t>(b) + 1];
  }
  for (std::size_t a = 0; a < n; ++a) {
    first_neighbour_[a + 1] += first_neighbour_[a];
  }
  neighbours_.resize(2 * scenario.area_edges.size());
  std::vector<int> next(first_neighbour_.begin(), first_neighbour_.end() - 1);
  for (const auto& [a, b] : scenario.area_edges) {
    neighbours_[static_cast<std::size_t>(next[static_cast<std::size_t>(a)]++)] = b;
    neighbours_[static_cast<std::size_t>(next[static_cast<std::size_t>(b)]++)] = a;
  }
  // Every robot starts in the start area, in id order.
  area_robots_.resize(n);
  area_unsorted_.assign(n, 0);
  area_slot_.resize(robots_.size());
  auto& start = area_robots_[static_cast<std::size_t>(scenario.start_area)];
  start.reserve(robots_.size());
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    area_slot_[r] = r;
    start.push_back(static_cast<int>(r));
  }
  if (scenario.mobility.enabled) {
    mobility_ = std::make_unique<Mobility>(scenario.mobility, robot_count(), seed);
    hold_range_ = scenario.mobility.hold_range;
    sync_mobility();
  }
  init_gpu(scenario);
}

const std::vector<int>& World::areas_within(int area, int radius, int target) const {
  if (bfs_stamp_.empty()) {
    bfs_stamp_.assign(static_cast<std::size_t>(n_areas_), 0);
    bfs_hops_.assign(static_cast<std::size_t>(n_areas_), 0);
  }
  // A new stamp marks every area unvisited without clearing the arrays.
  if (++bfs_search_ == 0) {
    std::fill(bfs_stamp_.begin(), bfs_stamp_.end(), 0);
    bfs_search_ = 1;
  }
  bfs_areas_.clear();
  bfs_areas_.push_back(area);
  bfs_stamp_[static_cast<std::size_t>(area)] = bfs_search_;
  bfs_hops_[static_cast<std::size_t>(area)] = 0;
  for (std::size_t i = 0; i < bfs_areas_.size() && area != target; ++i) {
    const auto from = static_cast<std::size_t>(bfs_areas_[i]);
    const int distance = bfs_hops_[from];
    if (distance == radius) {
      break;  // breadth-first: every area after it is as far
    }
    for (int k = first_neighbour_[from]; k < first_neighbour_[from + 1]; ++k) {
      const int to = neighbours_[static_cast<std::size_t>(k)];
      const auto index = static_cast<std::size_t>(to);
      if (bfs_stamp_[index] != bfs_search_) {
        bfs_stamp_[index] = bfs_search_;
        bfs_hops_[index] = distance + 1;
        bfs_areas_.push_back(to);
        if (to == target) {
          return bfs_areas_;
        }
      }
    }
  }
  return bfs_areas_;
}

int World::hops(int area_a, int area_b) const {
  // Ends at area_b, if it is reachable at all.
  return areas_within(area_a, n_areas_, area_b).back() == area_b
             ? bfs_hops_[static_cast<std::size_t>(area_b)]
             : -1;
}

bool World::in_range(int a, int b) const {
  if (range_hops_ == kUnboundedRange) {
    return true;
  }
  if (mobility_) {
    return mobility_->in_range(a, b);
  }
  const int area_a = robot(a).area;
  const int area_b = robot(b).area;
  return area_a == area_b ||
         (range_hops_ > 0 && areas_within(area_a, range_hops_, area_b).back() == area_b);
}

void World::sort_area(int area) const {
  const auto index = static_cast<std::size_t>(area);
  std::vector<int>& robots = area_robots_[index];
  std::sort(robots.begin(), robots.end());
  for (std::size_t i = 0; i < robots.size(); ++i) {
    area_slot_[static_cast<std::size_t>(robots[i])] = i;
  }
  area_unsorted_[index] = 0;
}

const std::vector<int>& World::robots_in_area(int area) const {
  if (area_unsorted_[static_cast<std::size_t>(area)] != 0) {
    sort_area(area);
  }
  return area_robots_[static_cast<std::size_t>(area)];
}

std::vector<int> World::robots_in_range(int id) const {
  std::vector<int> out;
  robots_in_range(id, out);
  return out;
}

void World::robots_in_range(int id, std::vector<int>& out) const {
  out.clear();
  if (range_hops_ == kUnboundedRange) {
    // A failed robot is in no area list, so only this case looks at `up`.
    for (int other = 0; other < robot_count(); ++other) {
      if (other != id && robots_[static_cast<std::size_t>(other)].up) {
        out.push_back(other);
      }
    }
    return;
  }
  if (mobility_) {
    mobility_->robots_in_range(id, out);
    if (robots_down_ > 0) [[unlikely]] {
      // The grid holds every robot; a failed one is out of everyone's reach.
      std::erase_if(out, [&](int other) { return !robots_[static_cast<std::size_t>(other)].up; });
    }
    return;
  }
  const int area = robot(id).area;
  if (range_hops_ == 0) {
    for (const int other : robots_in_area(area)) {
      if (other != id) {
        out.push_back(other);
      }
    }
    return;
  }
  // The robots of every area within range, then in id order.
  for (const int reached : areas_within(area, range_hops_, -1)) {
    for (const int other : area_robots_[static_cast<std::size_t>(reached)]) {
      if (other != id) {
        out.push_back(other);
      }
    }
  }
  std::sort(out.begin(), out.end());
}

bool World::fits(const Task& task, int id) const {
  // Model section 2: used counts running tasks and transfer reservations.
  const Robot& r = robot(id);
  // With GPU needs, every typed resource: a gpu_only task needs room on a GPU.
  return r.cpu_running + r.cpu_reserved + task.cpu <= r.cpu_capacity &&
         r.mem_running + r.mem_reserved + task.mem <= r.mem_capacity &&
         (task.gpu_type == 0 || device(task, id) != Device::none);
}

void World::running_load(int id, double* cpu, double* mem) const {
  const Robot& r = robot(id);
  if (!r.load_known) {
    // Summed in registers, in start order, as a plugin's loop over the
    // running list would: the same additions in the same order.
    double c0 = 0, c1 = 0, c2 = 0, m0 = 0, m1 = 0, m2 = 0;
    for (const TaskId task_id : r.running) {
      const Task& t = task(task_id);
      // Priorities are 1..3 (model 2, trace checks).
      if (t.priority == 1) {
        c0 += t.cpu;
        m0 += t.mem;
      } else if (t.priority == 2) {
        c1 += t.cpu;
        m1 += t.mem;
      } else {
        c2 += t.cpu;
        m2 += t.mem;
      }
    }
    r.load_cpu = {c0, c1, c2};
    r.load_mem = {m0, m1, m2};
    r.load_known = true;
  }
  // Element by element: a std::copy of three doubles became a memmove call.
  for (std::size_t i = 0; i < 3; ++i) {
    cpu[i] = r.load_cpu[i];
    mem[i] = r.load_mem[i];
  }
}

void World::refresh_undecided(Robot& robot) const {
  // Before any decision of cycle now(), no queued task has decided_at ==
  // now(): all are undecided.
  if (robot.undecided_at != now()) {
    robot.undecided = robot.queue.size();
    robot.undecided_at = now();
  }
}

void World::insert_queued(Robot& robot, const Task& inserted) {
  refresh_undecided(robot);
  if (inserted.decided_at != now()) {
    ++robot.undecided;
  }
  // The place lower_bound would find, searched from the back: an arrival
  // (the latest deadline and id) goes after every task of its priority and
  // above, so it usually passes few tasks. The tasks after it move up by
  // one in place: queues are short, a memmove call costs more.
  std::vector<TaskId>& queue = robot.queue;
  std::size_t position = queue.size();
  queue.push_back(inserted.id);
  while (position > 0 && !queue_before(task(queue[position - 1]), inserted)) {
    queue[position] = queue[position - 1];
    --position;
  }
  queue[position] = inserted.id;
}

void World::remove_queued(Robot& robot, const Task& removed) {
  const auto position = std::find(robot.queue.begin(), robot.queue.end(), removed.id);
  if (position == robot.queue.end()) {
    throw std::logic_error(
        fmt::format("task {} is not in robot {}'s queue", removed.id, removed.robot));
  }
  refresh_undecided(robot);
  if (removed.decided_at != now()) {
    --robot.undecided;
  }
  erase_at(robot.queue, static_cast<std::size_t>(position - robot.queue.begin()));
}

TaskId World::arrive(const Arrival& arrival) {
  // Priorities are 1..3 (model 2; traces are checked when read): the
  // per-priority sums of the eviction plan and of running_load index by
  // it. Checked before a slot is taken, so a refusal leaves no trace.
  if (arrival.priority < 1 || arrival.priority > 3) [[unlikely]] {
    throw std::invalid_argument(
        fmt::format("an arrival of priority {}: priorities are 1, 2 or 3", arrival.priority));
  }
  std::uint32_t slot = 0;
  if (free_slots_.empty()) {
    slot = static_cast<std::uint32_t>(slots_.size());
    if (slot == kNoSlot) {
      throw std::length_error("more than 2^32 - 1 tasks alive at once");
    }
    slots_.emplace_back();
  } else {
    slot = free_slots_.back();
    free_slots_.pop_back();
  }
  // Filled in its slot: a copy built on the stack and assigned was read
  // back in wide pieces from narrower stores (a store-forwarding stall).
  Task& task = slots_[slot];
  task = Task{};
  task.id = next_id_;
  task.cpu = arrival.cpu;
  task.mem = arrival.mem;
  task.priority = arrival.priority;
  task.execution_time = arrival.execution_time;
  task.arrival = now();
  task.deadline = now() + laxity_;
  task.robot = arrival.robot;
  task.origin = arrival.robot;
  if (gpu_on_ && arrival.type < gpu_type_of_.size()) {
    task.gpu_type = gpu_type_of_[arrival.type];
  }
  window_.push_back(slot);
  ++next_id_;
  ++counts_.arrived;
  ++counts_.queued;
  Robot& robot = mutable_robot(arrival.robot);
  insert_queued(robot, task);
  notify([&](WorldObserver& o) { o.on_arrival(task); });
  const TaskId id = task.id;
  if (!robot.up && !failure_policy_.hold_queue) [[unlikely]] {
    // A failed robot whose queue is lost loses what arrives there too.
    remove_queued(robot, task);
    lose(task);
  }
  return id;
}

void World::retire(TaskId id) {
  const std::size_t index = window_front_ + static_cast<std::size_t>(id - first_window_id_);
  free_slots_.push_back(window_[index]);
  window_[index] = kNoSlot;
  while (window_front_ < window_.size() && window_[window_front_] == kNoSlot) {
    ++window_front_;
    ++first_window_id_;
  }
  // Dropping the dead head costs a move of what is left; doing it only when
  // the head is the larger part keeps it amortised O(1) per task.
  if (window_front_ >= 1024 && 2 * window_front_ >= window_.size()) {
    window_.erase(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(window_front_));
    window_front_ = 0;
  }
}

void World::move(int robot_id, int area) {
  Robot& robot = mutable_robot(robot_id);
  if (robot.area == area) {
    return;
  }
  if (!robot.up) [[unlikely]] {
    robot.area = area;  // in no list until its repair
    return;
  }
  leave_area(robot_id);
  robot.area = area;
  join_area(robot_id);
}

void World::leave_area(int robot_id) {
  // Out of its area's list by a swap with the last robot there, O(1) ...
  const Robot& robot = this->robot(robot_id);
  std::vector<int>& from = area_robots_[static_cast<std::size_t>(robot.area)];
  const std::size_t slot = area_slot_[static_cast<std::size_t>(robot_id)];
  if (slot + 1 != from.size()) {
    from[slot] = from.back();
    area_slot_[static_cast<std::size_t>(from[slot])] = slot;
    area_unsorted_[static_cast<std::size_t>(robot.area)] = 1;
  }
  from.pop_back();
}

void World::join_area(int robot_id) {
  // ... and in at the end of its area's list, sorted again when next read.
  const Robot& robot = this->robot(robot_id);
  std::vector<int>& to = area_robots_[static_cast<std::size_t>(robot.area)];
  if (!to.empty() && to.back() > robot_id) {
    area_unsorted_[static_cast<std::size_t>(robot.area)] = 1;
  }
  area_slot_[static_cast<std::size_t>(robot_id)] = to.size();
  to.push_back(robot_id);
}

void World::fail_robot(int robot_id) {
  Robot& robot = mutable_robot(robot_id);
  if (!robot.up) {
    throw std::logic_error(fmt::format("robot {} fails while it is down", robot_id));
  }
  robot.up = false;
  ++robots_down_;
  leave_area(robot_id);
  // Its running tasks, in start order: their completions are cancelled and
  // their resources freed before any of them goes anywhere.
  std::vector<TaskId> running = std::move(robot.running);
  robot.running.clear();
  robot.running_priority.clear();
  robot.load_known = false;
  for (const TaskId id : running) {
    Task& task = mutable_task(id);
    kernel_.cancel(task.completion);
    task.completion = 0;
    robot.cpu_running -= task.cpu;
    robot.mem_running -= task.mem;
    hold_gpu(task, robot_id, /*reserved=*/false, -1);
    task.on_gpu = 0;
  }
  // The transfers reserved on it, in id order (the world keeps no list of
  // them: a failure is rare, a scan of the tasks alive is cheap enough).
  std::vector<TaskId> incoming;
  for_each_alive([&](const Task& task) {
    if (task.state == TaskState::Reserved && task.robot == robot_id) {
      incoming.push_back(task.id);
    }
  });
  for (const TaskId id : incoming) {
    Task& task = mutable_task(id);
    kernel_.cancel(task.completion);
    task.completion = 0;
    if (hold_range_) {
      // No landing will look for its flight any more: the transfer, which
      // counts when it lands, failed here.
      const auto flight = std::find_if(in_flight_.begin(), in_flight_.end(),
                                       [&](const auto& f) { return f.first == id; });
      if (flight != in_flight_.end()) {
        const int sender = flight->second;
        *flight = in_flight_.back();
        in_flight_.pop_back();
        notify([&](WorldObserver& o) { o.on_flight_lost(task, sender); });
      }
    }
    robot.cpu_reserved -= task.cpu;
    robot.mem_reserved -= task.mem;
    hold_gpu(task, robot_id, /*reserved=*/true, -1);
    task.on_gpu = 0;
  }
  // Exact zeros: what is left of the sums is rounding of the removals.
  robot.cpu_running = robot.mem_running = robot.cpu_reserved = robot.mem_reserved = 0;
  if (!gpus_.empty()) {
    RobotGpu& gpu = gpus_[static_cast<std::size_t>(robot_id)];
    gpu.running = gpu.mem_running = gpu.reserved = gpu.mem_reserved = 0;
  }
  for (const TaskId id : running) {
    displace(mutable_task(id), robot_id);
  }
  for (const TaskId id : incoming) {
    displace(mutable_task(id), robot_id);
  }
  if (!failure_policy_.hold_queue) {
    // The queue is lost, front to back.
    while (!robot.queue.empty()) {
      Task& task = mutable_task(robot.queue.front());
      remove_queued(robot, task);
      lose(task);
    }
  }
}

void World::displace(Task& task, int failed_robot) {
  // Back to the queue of the robot it arrived at, from scratch, with its
  // original deadline (as an evicted task, model 5.4); unless the policy
  // loses it, or that queue is a lost one (its robot is down and its queue
  // is not held: the failed robot itself when the task never moved).
  const Robot& origin = robot(task.origin);
  if (!failure_policy_.return_running || (!origin.up && !failure_policy_.hold_queue)) {
    lose(task);
    return;
  }
  set_state(task, TaskState::Queued);
  task.robot = task.origin;
  task.started = -1;
  task.done = 0;  // from scratch, whatever preemption.evicted says
  task.decided_at = -1;
  insert_queued(mutable_robot(task.origin), task);
  notify([&](WorldObserver& o) { o.on_return(task, failed_robot); });
  if (now() > task.deadline) {
    remove_queued(mutable_robot(task.robot), task);
    fail(task);
  }
}

void World::repair_robot(int robot_id) {
  Robot& robot = mutable_robot(robot_id);
  if (robot.up) {
    throw std::logic_error(fmt::format("robot {} is repaired while it is up", robot_id));
  }
  robot.up = true;
  --robots_down_;
  join_area(robot_id);
}

void World::start(Task& task, int robot_id) {
  Robot& robot = mutable_robot(robot_id);
  robot.cpu_running += task.cpu;
  robot.mem_running += task.mem;
  hold_gpu(task, robot_id, /*reserved=*/false, +1);
  robot.running.push_back(task.id);
  robot.running_priority.push_back(task.priority);
  if (robot.load_known) {
    // Last in start order: a fresh sum would add it last too, so adding it
    // to the kept sums gives the same bits.
    const std::size_t i = task.priority == 1 ? 0 : task.priority == 2 ? 1 : 2;  // as running_load
    robot.load_cpu[i] += task.cpu;
    robot.load_mem[i] += task.mem;
  }
  set_state(task, TaskState::Running);
  task.robot = robot_id;
  task.started = now();
  task.decided_at = now();
  task.start_order = next_start_order_++;
  const TaskId id = task.id;
  // The completion is an event at its finish time; preemption cancels it.
  task.completion = kernel_.schedule(
      now() + remaining_time_on(task, task.on_gpu != 0), kFinish,
      [](void* world, std::uint64_t task_id) { static_cast<World*>(world)->complete(task_id); },
      this, id);
  notify([&](WorldObserver& o) { o.on_start(task); });
}

World::EvictionPlan World::eviction_plan(const Task& task, int robot_id) const {
  EvictionPlan plan;
  plan.possible = plan_eviction(task, robot_id, &plan.victims, plan.freed);
  return plan;
}

bool World::eviction_freed(const Task& task, int robot_id, double& freed) const {
  return plan_eviction(task, robot_id, nullptr, freed);
}

bool World::plan_eviction(const Task& task, int robot_id, std::vector<TaskId>* victims,
                          double& freed) const {
  freed = 0;
  if (victims != nullptr) {
    victims->clear();
  }
  if (fits(task, robot_id)) {
    return true;
  }
  // Model 5.4: only strictly lower priority may go; lowest priority first,
  // and among equals the most recently started (our documented choice).
  // The candidates' keys are copied into a kept scratch list: a coordinator
  // asks this for every robot of its area and task it cannot fit, so it
  // allocates nothing and its sort reads no task slots.
  const Robot& robot = this->robot(robot_id);
  // Most often nothing running has a strictly lower priority (a coordinator
  // asks for every robot of its area): answered from the priorities alone.
  if (std::none_of(robot.running_priority.begin(), robot.running_priority.end(),
                   [&](int priority) { return priority > task.priority; })) {
    return false;
  }
  std::vector<EvictionCandidate>& candidates = eviction_candidates_;
  candidates.clear();
  for (const TaskId id : robot.running) {
    const Task& running = this->task(id);
    if (running.priority > task.priority) {
      const bool gpu = running.on_gpu != 0;
      candidates.push_back({running.priority, running.start_order, running.cpu, running.mem, id,
                            gpu ? gpu_need(running).gpu : 0.0, gpu ? gpu_need(running).mem : 0.0});
    }
  }
  // start_order is unique, so this order is total: no tie is left to the sort.
  std::sort(candidates.begin(), candidates.end(),
            [](const EvictionCandidate& x, const EvictionCandidate& y) {
              if (x.priority != y.priority) {
                return x.priority > y.priority;
              }
              return x.start_order > y.start_order;
            });
  double cpu_used = robot.cpu_running + robot.cpu_reserved;
  double mem_used = robot.mem_running + robot.mem_reserved;
  const RobotGpu& gpu = this->gpu(robot_id);
  double gpu_used = gpu.running + gpu.reserved;
  double gpu_mem_used = gpu.mem_running + gpu.mem_reserved;
  double sum = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const EvictionCandidate& victim = candidates[i];
    cpu_used -= victim.cpu;
    mem_used -= victim.mem;
    gpu_used -= victim.gpu;
    gpu_mem_used -= victim.gpu_mem;
    sum += victim.cpu + victim.mem;
    // Until it fits on every typed resource (a victim's GPU is freed too).
    if (cpu_used + task.cpu <= robot.cpu_capacity && mem_used + task.mem <= robot.mem_capacity &&
        (task.gpu_type == 0 || device_with(task, gpu, gpu_used, gpu_mem_used) != Device::none)) {
      if (victims != nullptr) {
        for (std::size_t k = 0; k <= i; ++k) {
          victims->push_back(candidates[k].id);
        }
      }
      freed = sum;
      return true;
    }
  }
  return false;
}

void World::remove_running(Robot& robot, TaskId id) {
  const std::size_t index = index_of(robot.running, id);
  erase_at(robot.running, index);
  robot.running_priority.erase(robot.running_priority.begin() + static_cast<std::ptrdiff_t>(index));
  robot.load_known = false;
}

bool World::evict_for(const Task& task, int robot_id) {
  // Taken out of the member for the loop: an observer of an eviction that
  // places a task itself (re-entering here) gets a list of its own.
  std::vector<TaskId> victims = std::move(eviction_victims_);
  double freed = 0;
  const bool possible = plan_eviction(task, robot_id, &victims, freed);
  if (possible) {
    for (const TaskId victim : victims) {
      evict(victim);
    }
  }
  eviction_victims_ = std::move(victims);
  return possible;
}

void World::evict(TaskId id) {
  Task& task = mutable_task(id);
  Robot& robot = mutable_robot(task.robot);
  kernel_.cancel(task.completion);
  task.completion = 0;
  if (resume_evicted_) {
    keep_work(task);  // before the device is forgotten below
  }
  robot.cpu_running -= task.cpu;
  robot.mem_running -= task.mem;
  hold_gpu(task, task.robot, /*reserved=*/false, -1);
  task.on_gpu = 0;
  remove_running(robot, id);
  // Back to its robot's queue, with its original deadline: from scratch
  // (model 5.4), or with the work kept above (preemption.evicted).
  set_state(task, TaskState::Queued);
  task.started = -1;
  task.decided_at = -1;
  insert_queued(robot, task);
  notify([&](WorldObserver& o) { o.on_preempt(task); });
  if (now() > task.deadline) {
    remove_queued(robot, task);
    fail(task);
  }
}

mrta_status World::run(TaskId id, int robot_id, bool preempt) {
  Task* found = queued_task(id);
  if (found == nullptr) {
    return MRTA_E_NOT_PENDING;
  }
  Task& task = *found;
  if (!fits(task, robot_id)) {
    if (!preempt) {
      return MRTA_E_NO_FIT;
    }
    if (!evict_for(task, robot_id)) {
      return MRTA_E_NO_FIT;
    }
  }
  remove_queued(mutable_robot(task.robot), task);
  // Its device is chosen now, after any eviction (model, "Heterogeneous processors").
  task.on_gpu = task.gpu_type != 0 && device(task, robot_id) == Device::gpu ? 1 : 0;
  start(task, robot_id);
  return MRTA_OK;
}

void World::lose(Task& task) {
  task.lost = true;
  fail(task);
}

void World::fail(Task& task) {
  set_state(task, TaskState::Failed);
  task.decided_at = now();
  notify([&](WorldObserver& o) { o.on_fail(task); });
  retire(task.id);
}

mrta_status World::postpone(TaskId id) {
  Task* task = queued_task(id);
  if (task == nullptr) {
    return MRTA_E_NOT_PENDING;
  }
  postpone(*task);
  return MRTA_OK;
}

void World::postpone(Task& task) {
  if (now() >= task.deadline) {
    // Postponing at j = L (the deadline) fails the task (model 4, 10).
    remove_queued(mutable_robot(task.robot), task);
    fail(task);
    return;
  }
  task.postponements += 1;
  Robot& robot = mutable_robot(task.robot);
  refresh_undecided(robot);
  if (task.decided_at != now()) {
    --robot.undecided;
  }
  task.decided_at = now();
  notify([&](WorldObserver& o) { o.on_postpone(task); });
}

mrta_status World::enqueue(TaskId id, int robot_id) {
  Task* found = queued_task(id);
  if (found == nullptr) {
    return MRTA_E_NOT_PENDING;
  }
  Task& task = *found;
  if (task.robot != robot_id) {
    remove_queued(mutable_robot(task.robot), task);
    task.robot = robot_id;
    insert_queued(mutable_robot(robot_id), task);
  }
  postpone(task);
  return MRTA_OK;
}

mrta_status World::transfer_refusal(const Task& task, int receiver) const {
  if (task.transferred) {
    return MRTA_E_ALREADY_MOVED;
  }
  if (now() >= task.deadline && !transfer_at_deadline_) {
    return MRTA_E_AT_DEADLINE;
  }
  if (receiver < 0 || receiver >= robot_count() || receiver == task.robot || !robot(receiver).up ||
      !in_range(task.robot, receiver)) {
    return MRTA_E_OUT_OF_RANGE;
  }
  return MRTA_OK;
}

mrta_status World::can_reserve(TaskId id, int receiver, bool preempt) const {
  const std::uint32_t slot = find_slot(id);
  if (slot == kNoSlot || slots_[slot].state != TaskState::Queued) {
    return MRTA_E_NOT_PENDING;
  }
  const Task& task = slots_[slot];
  if (const mrta_status refused = transfer_refusal(task, receiver); refused != MRTA_OK) {
    return refused;
  }
  double freed = 0;
  if (!fits(task, receiver) && (!preempt || !eviction_freed(task, receiver, freed))) {
    return MRTA_E_NO_FIT;
  }
  return MRTA_OK;
}

mrta_status World::reserve(TaskId id, int receiver, bool preempt, int extra_delay) {
  Task* found = queued_task(id);
  if (found == nullptr) {
    return MRTA_E_NOT_PENDING;
  }
  Task& task = *found;
  if (const mrta_status refused = transfer_refusal(task, receiver); refused != MRTA_OK) {
    return refused;
  }
  if (!fits(task, receiver)) {
    if (!preempt) {
      return MRTA_E_NO_FIT;
    }
    if (!evict_for(task, receiver)) {
      return MRTA_E_NO_FIT;
    }
  }
  const int sender = task.robot;
  remove_queued(mutable_robot(sender), task);
  Robot& robot = mutable_robot(receiver);
  robot.cpu_reserved += task.cpu;
  robot.mem_reserved += task.mem;
  // The device is chosen at the award, and its GPU share reserved with it.
  task.on_gpu = task.gpu_type != 0 && device(task, receiver) == Device::gpu ? 1 : 0;
  hold_gpu(task, receiver, /*reserved=*/true, +1);
  set_state(task, TaskState::Reserved);
  task.robot = receiver;
  task.transferred = true;
  task.decided_at = now();
  if (hold_range_) {
    in_flight_.emplace_back(id, sender);
  }
  // It lands, and starts, at the next cycle (model 5.3), or later by a late
  // award message.
  task.completion = kernel_.schedule(
      now() + 1 + extra_delay, kLand,
      [](void* world, std::uint64_t task_id) { static_cast<World*>(world)->land(task_id); }, this,
      id);
  notify([&](WorldObserver& o) { o.on_transfer(task, sender); });
  return MRTA_OK;
}

void World::land(TaskId id) {
  Task& task = mutable_task(id);
  Robot& robot = mutable_robot(task.robot);
  robot.cpu_reserved -= task.cpu;
  robot.mem_reserved -= task.mem;
  task.completion = 0;
  // The GPU reservation is released first too: a landing out of range
  // (hold_range) goes back to its sender and runs on no GPU.
  hold_gpu(task, task.robot, /*reserved=*/true, -1);
  if (hold_range_ && !landed_in_range(task)) {
    return;
  }
  start(task, task.robot);
}

void World::complete(TaskId id) {
  Task& task = mutable_task(id);
  Robot& robot = mutable_robot(task.robot);
  robot.cpu_running -= task.cpu;
  robot.mem_running -= task.mem;
  hold_gpu(task, task.robot, /*reserved=*/false, -1);
  remove_running(robot, id);
  set_state(task, TaskState::Completed);
  task.completion = 0;
  notify([&](WorldObserver& o) { o.on_complete(task); });
  retire(id);
}

void World::postpone_undecided() {
  for (int r = 0; r < robot_count(); ++r) {
    if (undecided(r) == 0) {
      continue;  // the kept count: nothing of this queue is left to postpone
    }
    // Postponing keeps a task's place in the queue (the order does not look
    // at postponements) or fails it, which removes it: so the next task is
    // at the same index then, and no copy of the queue is needed.
    const std::vector<TaskId>& queue = robot(r).queue;
    std::size_t i = 0;
    while (i < queue.size()) {
      const TaskId id = queue[i];
      Task& task = mutable_task(id);
      if (task.state == TaskState::Queued && task.decided_at != now()) {
        postpone(task);
        if (i < queue.size() && queue[i] == id) {
          ++i;
        }
      } else {
        ++i;
      }
    }
  }
}

std::uint64_t& World::Counts::of(TaskState state) {
  switch (state) {
    case TaskState::Queued: return queued;
    case TaskState::Reserved: return reserved;
    case TaskState::Running: return running;
    case TaskState::Completed: return completed;
    case TaskState::Failed: break;
  }
  return failed;
}

void World::set_state(Task& task, TaskState state) {
  --counts_.of(task.state);
  ++counts_.of(state);
  task.state = state;
}

template <class F>
void World::for_each_alive(F&& f) const {
  for (std::size_t i = window_front_; i < window_.size(); ++i) {
    if (window_[i] != kNoSlot) {
      f(slots_[window_[i]]);
    }
  }
}

World::Counts World::counted() const {
  // Finished tasks are folded into counts_: only the alive ones can be
  // counted again, and every arrival must be one or the other.
  Counts counts;
  counts.completed = counts_.completed;
  counts.failed = counts_.failed;
  std::uint64_t alive = 0;
  for_each_alive([&](const Task& task) {
    ++alive;
    switch (task.state) {
      case TaskState::Queued: ++counts.queued; break;
      case TaskState::Reserved: ++counts.reserved; break;
      case TaskState::Running: ++counts.running; break;
      case TaskState::Completed: ++counts.completed; break;
      case TaskState::Failed: ++counts.failed; break;
    }
  });
  counts.arrived = alive + counts_.completed + counts_.failed;
  return counts;
}

void World::check_invariants() const {
  // Sums are of integers in the published sets; the tolerance covers
  // scenarios with fractional sizes.
  constexpr double kEpsilon = 1e-9;
  std::vector<double> cpu_run(robots_.size(), 0), mem_run(robots_.size(), 0);
  std::vector<double> cpu_res(robots_.size(), 0), mem_res(robots_.size(), 0);
  std::vector<int> queued(robots_.size(), 0), running(robots_.size(), 0);
  std::vector<std::size_t> undecided(robots_.size(), 0);
  for_each_alive([&](const Task& task) {
    const auto r = static_cast<std::size_t>(task.robot);
    // The work kept from evictions: none unless preemption.evicted is
    // "resume", and always some of the execution time left.
    if (task.done < 0 ||
        (task.done > 0 && (!resume_evicted_ || task.done >= task.execution_time))) {
      throw std::logic_error(
          fmt::format("invariant broken at cycle {}: task {} kept {} cycles of "
                      "work of {}",
                      now(), task.id, task.done, task.execution_time));
    }
    switch (task.state) {
      case TaskState::Queued:
        ++queued[r];
        if (task.decided_at != now()) {
          ++undecided[r];
        }
        break;
      case TaskState::Reserved:
        cpu_res[r] += task.cpu;
        mem_res[r] += task.mem;
        break;
      case TaskState::Running:
        cpu_run[r] += task.cpu;
        mem_run[r] += task.mem;
        ++running[r];
        break;
      default: break;
    }
  });
  // Every robot that is up is in its area's list, once; a failed one in none.
  std::vector<int> listed(robots_.size(), 0);
  for (std::size_t a = 0; a < area_robots_.size(); ++a) {
    for (const int r : area_robots_[a]) {
      if (static_cast<int>(a) != robots_[static_cast<std::size_t>(r)].area) {
        throw std::logic_error(
            fmt::format("invariant broken at cycle {} on robot {}: listed in area {}, not its own",
                        now(), r, a));
      }
      ++listed[static_cast<std::size_t>(r)];
    }
  }
  int down = 0;
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    const Robot& robot = robots_[r];
    const auto fail_with = [&](std::string_view what) {
      throw std::logic_error(
          fmt::format("invariant broken at cycle {} on robot {}: {}", now(), r, what));
    };
    if (listed[r] != (robot.up ? 1 : 0)) {
      fail_with(robot.up ? "up but not in its area's list once" : "failed but in an area's list");
    }
    if (!robot.up) {
      ++down;
      if (!robot.running.empty() || cpu_res[r] != 0 || mem_res[r] != 0) {
        fail_with("failed but running or receiving a task");
      }
    }
    if (robot.cpu_running + robot.cpu_reserved > robot.cpu_capacity + kEpsilon ||
        robot.mem_running + robot.mem_reserved > robot.mem_capacity + kEpsilon) {
      fail_with("above capacity");
    }
    if (std::abs(robot.cpu_running - cpu_run[r]) > kEpsilon ||
        std::abs(robot.mem_running - mem_run[r]) > kEpsilon ||
        std::abs(robot.cpu_reserved - cpu_res[r]) > kEpsilon ||
        std::abs(robot.mem_reserved - mem_res[r]) > kEpsilon) {
      fail_with("resource bookkeeping differs from its tasks");
    }
    if (static_cast<int>(robot.queue.size()) != queued[r] ||
        static_cast<int>(robot.running.size()) != running[r] ||
        robot.running_priority.size() != robot.running.size()) {
      fail_with("queue or running list differs from its tasks");
    }
    std::array<double, 3> load_cpu{};
    std::array<double, 3> load_mem{};
    for (std::size_t i = 0; i < robot.running.size(); ++i) {
      const Task& running_task = task(robot.running[i]);
      if (robot.running_priority[i] != running_task.priority) {
        fail_with("the kept priorities of the running tasks differ from the tasks");
      }
      if (running_task.priority < 1 || running_task.priority > 3) {
        fail_with("a running task's priority is not 1, 2 or 3");
      }
      const auto p = static_cast<std::size_t>(running_task.priority - 1);
      load_cpu[p] += running_task.cpu;
      load_mem[p] += running_task.mem;
    }
    // The kept running load is the fresh sum in start order, bit for bit
    // (what running_load promises the bidders).
    if (robot.load_known && (robot.load_cpu != load_cpu || robot.load_mem != load_mem)) {
      fail_with("the kept running load differs from a fresh sum of the running tasks");
    }
    if (this->undecided(static_cast<int>(r)) != undecided[r]) {
      fail_with("the kept number of undecided tasks differs from its queue");
    }
    if (!std::is_sorted(robot.queue.begin(), robot.queue.end(),
                        [this](TaskId a, TaskId b) { return queue_before(task(a), task(b)); })) {
      fail_with("queue out of order");
    }
  }
  if (down != robots_down_) {
    throw std::logic_error(
        fmt::format("invariant broken at cycle {}: {} robots are down, the kept count says {}",
                    now(), down, robots_down_));
  }
  const Counts c = counted();
  if (c.queued + c.reserved + c.running != tasks_alive()) {
    throw std::logic_error(fmt::format(
        "invariant broken at cycle {}: task slots in use differ from the tasks alive", now()));
  }
  if (c.queued + c.reserved + c.running + c.completed + c.failed != c.arrived) {
    throw std::logic_error(
        fmt::format("invariant broken at cycle {}: task states do not add up", now()));
  }
  if (c != counts_) {
    throw std::logic_error(fmt::format(
        "invariant broken at cycle {}: the kept task counts differ from the tasks", now()));
  }
  if (hold_range_ && in_flight_.size() != c.reserved) {
    // Every reservation knows its sender (mobility.hold_range).
    throw std::logic_error(
        fmt::format("invariant broken at cycle {}: reservations without their sender", now()));
  }
  check_gpu_invariants();
}

}  // namespace mrta
