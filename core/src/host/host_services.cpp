// The ABI adapter of a run: the host services table of mrta/policy.h that
// every plugin instance gets, the checks of its turn handles, and the
// services themselves, acting on the run's world.
#include <algorithm>
#include <cstring>
#include <tuple>
#include <utility>

#include <mrta/plugins.hpp>

#include "simulation_run.hpp"

namespace mrta::host_detail {
namespace {

const Param* find_param(const mrta_params* params, const char* key) {
  if (params == nullptr || key == nullptr) {
    return nullptr;
  }
  for (const Param& p : *params->items) {
    if (p.key == key) {
      return &p;
    }
  }
  return nullptr;
}

// Wraps a host service so that nothing escapes into plugin code, nothing
// runs after a fatal error, and no call acts on a turn that has ended.
template <class R, class F>
R guard(const mrta_turn* handle, R on_error, F body) noexcept {
  Simulation* sim = current_simulation;
  // No run on this thread: a call from another thread, or after the run.
  // There is no allocator to report it to; refuse it.
  if (sim == nullptr || sim->failed()) {
    return on_error;
  }
  const TurnState* turn = sim->check_turn(handle);
  if (turn == nullptr) {
    return on_error;
  }
  try {
    return body(*sim, turn);
  } catch (const std::exception& error) {
    sim->fatal(fmt::format("host error: {}", error.what()));
  } catch (...) {
    sim->fatal("host error");
  }
  return on_error;
}

}  // namespace

void Simulation::bad_turn_handle() {
  fatal(fmt::format(
      "used a turn handle after its call returned, or one the host never gave it ({})", where()));
}

static_assert(sizeof(mrta_robot_state) == 64, "robot_state writes every field");

// Field by field, each load as wide as the field: the plugin wrote the
// answer in its own pieces just before, and a whole-struct copy read it
// back in wider ones (a store-forwarding stall per answer, see write_c).
void Simulation::copy_answers(const std::vector<mrta_answer>& answers, mrta_answer* buf,
                              std::size_t cap) {
  for (std::size_t i = 0; i < answers.size() && i < cap && buf != nullptr; ++i) {
    buf[i].robot = answers[i].robot;
    buf[i].kind = answers[i].kind;
    buf[i].value = answers[i].value;
    buf[i].flags = answers[i].flags;
    buf[i].reserved_ = answers[i].reserved_;
  }
}
static_assert(sizeof(mrta_answer) == 24, "copy_answers copies every field");

mrta_status Simulation::robot_state(const TurnState* t, int robot, mrta_robot_state* out) {
  if (out == nullptr || !may_see(t, robot)) {
    return refuse(t, "robot_state", MRTA_E_BAD_ARGUMENT);
  }
  // Every field written in place (mrta_robot_state has no padding), not a
  // zeroed copy first: see write_c.
  const Robot& r = world_.robot(robot);
  out->robot = robot;
  out->area = r.area;
  out->cpu_capacity = r.cpu_capacity;
  out->mem_capacity = r.mem_capacity;
  out->cpu_running = r.cpu_running;
  out->mem_running = r.mem_running;
  out->cpu_reserved = r.cpu_reserved;
  out->mem_reserved = r.mem_reserved;
  out->queued = static_cast<std::int32_t>(r.queue.size());
  out->undecided = static_cast<std::int32_t>(world_.undecided(robot));
  return MRTA_OK;
}

std::size_t Simulation::running(const TurnState* t, int robot, mrta_task* buf, std::size_t cap) {
  if (!may_see(t, robot)) {
    refuse(t, "running", MRTA_E_BAD_ARGUMENT);
    return 0;
  }
  const auto& ids = world_.robot(robot).running;
  for (std::size_t i = 0; i < ids.size() && i < cap && buf != nullptr; ++i) {
    write_c(world_.task(ids[i]), &buf[i]);
  }
  return ids.size();
}

mrta_status Simulation::running_load(const TurnState* t, int robot, double* cpu, double* mem) {
  if (cpu == nullptr || mem == nullptr || !may_see(t, robot)) {
    return refuse(t, "running_load", MRTA_E_BAD_ARGUMENT);
  }
  // In start order, as `running` lists them: the same sums, bit for bit, as
  // a plugin's own loop over that list (mrta::bid::load_of). The world
  // keeps them until the list changes.
  world_.running_load(robot, cpu, mem);
  return MRTA_OK;
}

std::size_t Simulation::pending(const TurnState* t, mrta_task* buf, std::size_t cap) {
  if (buf == nullptr) {
    cap = 0;
  }
  if (t->kind == TurnState::Kind::Robot) {
    // The robot's queue is in queue order already: copy as it goes, with
    // no list of ids in between (a robot turn is the hot path). The world
    // keeps the number of undecided tasks: once that many are found, the
    // rest of the queue is decided.
    const std::size_t undecided = world_.undecided(t->robot);
    std::size_t count = 0;
    for (const TaskId id : world_.robot(t->robot).queue) {
      if (count == undecided) {
        break;
      }
      if (const Task* task = world_.pending_task(id, t->robot); task != nullptr) {
        if (count < cap) {
          write_c(*task, &buf[count]);
        }
        ++count;
      }
    }
    return count;
  }
  if (t->kind != TurnState::Kind::Coordinator) {
    return 0;  // an answer turn decides no task of a queue
  }
  area_pool(t->area, pending_scratch_);
  for (std::size_t i = 0; i < pending_scratch_.size() && i < cap; ++i) {
    write_c(*pending_scratch_[i], &buf[i]);
  }
  return pending_scratch_.size();
}

mrta_status Simulation::run_task(const TurnState* t, TaskId id, std::uint32_t flags) {
  if (t->kind != TurnState::Kind::Robot) {
    return refuse(t, "run", MRTA_E_NOT_ALLOWED);
  }
  if (!world_.is_pending(id, t->robot)) {
    return refuse(t, "run", MRTA_E_NOT_PENDING);
  }
  const mrta_status status = world_.run(id, t->robot, (flags & MRTA_PREEMPT) != 0);
  if (status != MRTA_OK) {
    return refuse(t, "run", status);
  }
  if (open_offer_ && open_offer_->task == id) {
    // The auctioneer won its own auction: a local run, no transfer (model 10).
    metrics_.own_win();
    close_open_offer();
  }
  return MRTA_OK;
}

mrta_status Simulation::postpone(const TurnState* t, TaskId id) {
  // A robot turn (local's every other call) asks the world inline.
  const bool pending = t->kind == TurnState::Kind::Robot ? world_.is_pending(id, t->robot)
                                                         : is_pending_in_turn(t, id);
  if (t->kind == TurnState::Kind::Answer || !pending) {
    return refuse(t, "postpone",
                  t->kind == TurnState::Kind::Answer ? MRTA_E_NOT_ALLOWED : MRTA_E_NOT_PENDING);
  }
  close_offer_as_failed(id);
  return world_.postpone(id);
}

std::int64_t Simulation::offer(const TurnState* t, TaskId id, mrta_answer* buf, std::size_t cap) {
  if (t->kind != TurnState::Kind::Robot) {
    return refuse(t, "offer", MRTA_E_NOT_ALLOWED);
  }
  if (!world_.is_pending(id, t->robot)) {
    return refuse(t, "offer", MRTA_E_NOT_PENDING);
  }
  const Task& task = world_.task(id);
  if (task.transferred) {
    return refuse(t, "offer", MRTA_E_ALREADY_MOVED);
  }
  if (world_.now() >= task.deadline && !scenario_.transfer_at_deadline) {
    return refuse(t, "offer", MRTA_E_AT_DEADLINE);
  }
  close_offer_as_failed(open_offer_ ? open_offer_->task : id);
  // One broadcast message, then one answer message per robot in range. A
  // lost or late broadcast reaches nobody in time: the auction is decided
  // within this turn (docs/model.md "Lossy messages").
  const bool broadcast = send_message() == Delivery::OnTime;
  OpenOffer offer;
  offer.task = id;
  offer.answers = std::move(spare_answers_);  // its capacity, from the last offer
  offer.answers.clear();
  mrta_task info;
  write_c(task, &info);
  if (table_.answer == nullptr) {
    ++diagnostics_.offers_without_answer;
  } else if (broadcast) {
    const int from = t->robot;
    // The receivers' list is kept from offer to offer; an offer made from
    // inside an answer takes a fresh one.
    std::vector<int> receivers = std::exchange(receivers_, {});
    world_.robots_in_range(from, receivers);
    AnswerTurns answer_turns(*this);
    for (const int receiver : receivers) {
      const int area = world_.robot(receiver).area;
      mrta_turn* const handle = answer_turns.open(receiver, area);
      // The plugin writes its answer where the offer keeps it: no copy.
      // (The list is this call's own: an offer made from inside an answer
      // fills another one.)
      mrta_answer* const answer = &offer.answers.emplace_back();
      const PositionScope at(options_.position, RunPosition::Phase::Answer, now(), receiver, area,
                             from);
      const mrta_status status =
          invoke("answer", [&] { return table_.answer(self_, handle, &info, from, answer); });
      if (failed()) {
        return MRTA_ERROR;
      }
      if (status != MRTA_OK) {
        fatal(fmt::format("answer of robot {} to an offer of task {} failed: {}", receiver, id,
                          plugin_error()));
        return MRTA_ERROR;
      }
      answer->robot = receiver;
      if (send_message() != Delivery::OnTime) [[unlikely]] {
        // Answered, but the answer is lost or comes after the award.
        offer.answers.pop_back();
      }
    }
    receivers_ = std::move(receivers);
  }
  copy_answers(offer.answers, buf, cap);
  const auto count = static_cast<std::int64_t>(offer.answers.size());
  open_offer_ = std::move(offer);
  return count;
}

std::size_t Simulation::offer_answers(const TurnState* t, mrta_answer* buf, std::size_t cap) const {
  if (t->kind != TurnState::Kind::Robot || !open_offer_) {
    return 0;
  }
  copy_answers(open_offer_->answers, buf, cap);
  return open_offer_->answers.size();
}

mrta_status Simulation::award(const TurnState* t, TaskId id, int receiver, std::uint32_t flags) {
  if (t->kind != TurnState::Kind::Robot) {
    return refuse(t, "award", MRTA_E_NOT_ALLOWED);
  }
  if (!open_offer_ || open_offer_->task != id) {
    return refuse(t, "award", MRTA_E_NO_OFFER);
  }
  const auto& answers = open_offer_->answers;
  if (std::none_of(answers.begin(), answers.end(),
                   [&](const mrta_answer& a) { return a.robot == receiver; })) {
    return refuse(t, "award", MRTA_E_OUT_OF_RANGE);
  }
  const bool preempt = (flags & MRTA_PREEMPT) != 0;
  if (message_random_) [[unlikely]] {
    // The award is checked as the world would check it, then sent: a lost
    // one never reaches the receiver, which reserves nothing; the task stays
    // with the auctioneer, postponed, and the transfer failed. A late one
    // lands `delay` cycles later, its reservation held meanwhile.
    if (const mrta_status status = world_.can_reserve(id, receiver, preempt); status != MRTA_OK) {
      return refuse(t, "award", status);
    }
    const Delivery delivery = send_message();
    if (delivery == Delivery::Lost) {
      close_offer_as_failed(id);
      return world_.postpone(id);
    }
    const mrta_status status = world_.reserve(
        id, receiver, preempt, delivery == Delivery::Late ? scenario_.messages.delay : 0);
    if (status != MRTA_OK) {
      return refuse(t, "award", status);
    }
    close_open_offer();
    return MRTA_OK;
  }
  const mrta_status status = world_.reserve(id, receiver, preempt);
  if (status != MRTA_OK) {
    return refuse(t, "award", status);
  }
  metrics_.messages(1);
  close_open_offer();
  return MRTA_OK;
}

mrta_status Simulation::assign(const TurnState* t, TaskId id, int robot, std::uint32_t flags) {
  const mrta_status checked = check_placement(t, id, robot);
  if (checked != MRTA_OK) {
    return refuse(t, "assign", checked);
  }
  const mrta_status status = world_.run(id, robot, (flags & MRTA_PREEMPT) != 0);
  return status == MRTA_OK ? status : refuse(t, "assign", status);
}

mrta_status Simulation::enqueue(const TurnState* t, TaskId id, int robot) {
  const mrta_status checked = check_placement(t, id, robot);
  return checked == MRTA_OK ? world_.enqueue(id, robot) : refuse(t, "enqueue", checked);
}

std::size_t Simulation::area_robots(const TurnState* t, std::int32_t* buf, std::size_t cap) {
  // A robot does not know who shares its area (model 3); only an area
  // coordinator does.
  if (t->kind != TurnState::Kind::Coordinator) {
    refuse(t, "area_robots", MRTA_E_NOT_ALLOWED);
    return 0;
  }
  const std::vector<int>& robots = world_.robots_in_area(t->area);
  for (std::size_t i = 0; i < robots.size() && i < cap && buf != nullptr; ++i) {
    buf[i] = robots[i];
  }
  return robots.size();
}

std::int32_t Simulation::eviction_cost(const TurnState* t, TaskId id, int robot, double* freed) {
  // A coordinator asks this for every robot of its area and task it cannot
  // fit: the task is looked up once.
  if (!may_see(t, robot)) {
    refuse(t, "eviction_cost", MRTA_E_BAD_ARGUMENT);
    return 0;
  }
  double cost = 0;
  bool possible = false;
  if (const Task* task = world_.find_task(id); task != nullptr) {
    possible = world_.eviction_freed(*task, robot, cost);
  } else if (!world_.finished(id)) {
    refuse(t, "eviction_cost", MRTA_E_BAD_ARGUMENT);
    return 0;
  }
  // A task that has completed or failed (the world keeps it no more):
  // nothing can make it run again, and asking is no invalid action.
  if (freed != nullptr) {
    *freed = cost;
  }
  return possible ? 1 : 0;
}

mrta_status Simulation::refuse(const TurnState* t, const char* service, mrta_status status) {
  metrics_.invalid_action();
  const std::int64_t negated = -static_cast<std::int64_t>(status);
  const bool known = negated > 0 && negated < static_cast<std::int64_t>(Diagnostics::kCodes);
  ++diagnostics_.refused[known ? static_cast<std::size_t>(negated) : 0];
  if (!diagnostics_.first_refusal) {
    Diagnostics::Refusal first;
    first.cycle = world_.now();
    first.turn = t->kind == TurnState::Kind::Robot    ? "robot"
                 : t->kind == TurnState::Kind::Answer ? "answer"
                                                      : "coordinator";
    first.robot = t->robot;
    first.area = t->area;
    first.service = service;
    first.status = status;
    diagnostics_.first_refusal = first;
  }
  return status;
}

mrta_status Simulation::check_placement(const TurnState* t, TaskId id, int robot) const {
  if (t->kind != TurnState::Kind::Coordinator) {
    return MRTA_E_NOT_ALLOWED;
  }
  if (!is_pending_in_turn(t, id)) {
    return MRTA_E_NOT_PENDING;
  }
  if (!robot_exists(robot) || world_.robot(robot).area != t->area || !world_.is_up(robot)) {
    return MRTA_E_OUT_OF_RANGE;
  }
  return MRTA_OK;
}

bool Simulation::robot_exists(int robot) const {
  return robot >= 0 && robot < world_.robot_count();
}

bool Simulation::may_see(const TurnState* t, int robot) const {
  if (!robot_exists(robot)) {
    return false;
  }
  if (t->kind == TurnState::Kind::Coordinator) {
    // A failed robot is in no area (docs/model.md "Robot failures").
    return world_.robot(robot).area == t->area && world_.is_up(robot);
  }
  return robot == t->robot;
}

void Simulation::area_pool(int area, std::vector<const Task*>& tasks) {
  // The area pool: every undecided task queued on a robot of the area,
  // new arrivals included, in queue order (model 6.4). The tasks are kept
  // as pointers, valid during this call's copy-out: the merge and the copy
  // look no task up again.
  tasks.clear();
  std::vector<std::size_t>& ends = pool_run_ends_;
  ends.clear();
  for (const int r : world_.robots_in_area(area)) {
    for (const TaskId id : world_.robot(r).queue) {
      const Task* task = world_.find_task(id);
      if (task != nullptr && task->robot == r && world_.undecided_queued(*task)) {
        tasks.push_back(task);
      }
    }
    if (tasks.size() > (ends.empty() ? 0 : ends.back())) {
      ends.push_back(tasks.size());
    }
  }
  // Each robot's queue is in queue order already, so the pool is a merge of
  // sorted runs, pairwise (log of the runs passes): cheaper than sorting it,
  // and the order is the same, since no two tasks compare equal. Which run
  // the next task comes from is as good as random: the merge chooses with
  // selects, not branches (std::merge's were mostly mispredicted), and
  // compares the three keys without short circuits.
  const auto before = [](const Task* x, const Task* y) {
    const bool by_deadline =
        (x->deadline < y->deadline) | ((x->deadline == y->deadline) & (x->id < y->id));
    return (x->priority < y->priority) | ((x->priority == y->priority) & by_deadline);
  };
  std::vector<const Task*>& merged = pool_merge_scratch_;
  std::vector<std::size_t>& merged_ends = pool_merge_ends_;
  while (ends.size() > 1) {
    merged.resize(tasks.size());
    merged_ends.clear();
    std::size_t begin = 0;
    const Task* const* const from = tasks.data();
    const Task** out = merged.data() + begin;
    for (std::size_t i = 0; i < ends.size(); i += 2) {
      const std::size_t middle = ends[i];
      const std::size_t end = i + 1 < ends.size() ? ends[i + 1] : middle;
      std::size_t left = begin;
      std::size_t right = middle;
      while ((left < middle) & (right < end)) {
        const Task* l = from[left];
        const Task* r = from[right];
        const bool take_right = before(r, l);
        *out++ = take_right ? r : l;
        right += take_right ? 1 : 0;
        left += take_right ? 0 : 1;
      }
      while (left < middle) {
        *out++ = from[left++];
      }
      while (right < end) {
        *out++ = from[right++];
      }
      merged_ends.push_back(end);
      begin = end;
    }
    tasks.swap(merged);
    ends.swap(merged_ends);
  }
}

bool Simulation::is_pending_in_turn(const TurnState* t, TaskId id) const {
  if (t->kind == TurnState::Kind::Coordinator) {
    const Task* task = world_.find_task(id);
    return task != nullptr && world_.robot(task->robot).area == t->area &&
           world_.is_up(task->robot) && world_.undecided_queued(*task);
  }
  return world_.is_pending(id, t->robot);
}

void Simulation::close_open_offer() {
  if (open_offer_) {
    spare_answers_ = std::move(open_offer_->answers);
    open_offer_.reset();
  }
}

void Simulation::close_offer_as_failed(TaskId id) {
  if (open_offer_ && open_offer_->task == id) {
    metrics_.transfer_failed();
    close_open_offer();
  }
}

}  // namespace mrta::host_detail

namespace mrta {

HostCallState HostCallState::current() {
  HostCallState state;
  state.simulation_ = host_detail::current_simulation;
  return state;
}

void HostCallState::make_current() const {
  host_detail::current_simulation = static_cast<host_detail::Simulation*>(simulation_);
}

}  // namespace mrta

namespace mrta::host_detail {

const mrta_host& Simulation::host_table() {
  static const mrta_host host = [] {
    mrta_host h{};
    h.abi_version = MRTA_ABI_VERSION;
    h.struct_size = sizeof(mrta_host);
    h.param_bool = [](const mrta_params* p, const char* key, std::int32_t* out) -> std::int32_t {
      const Param* param = find_param(p, key);
      if (param == nullptr || param->type != Param::Type::Bool || out == nullptr) {
        return 0;
      }
      *out = param->as_bool ? 1 : 0;
      return 1;
    };
    h.param_int = [](const mrta_params* p, const char* key, std::int64_t* out) -> std::int32_t {
      const Param* param = find_param(p, key);
      if (param == nullptr || param->type != Param::Type::Int || out == nullptr) {
        return 0;
      }
      *out = param->as_int;
      return 1;
    };
    h.param_double = [](const mrta_params* p, const char* key, double* out) -> std::int32_t {
      const Param* param = find_param(p, key);
      if (param == nullptr || out == nullptr ||
          (param->type != Param::Type::Double && param->type != Param::Type::Int)) {
        return 0;
      }
      *out = param->as_double;
      return 1;
    };
    h.param_string = [](const mrta_params* p, const char* key, char* buf,
                        std::size_t cap) -> std::int64_t {
      const Param* param = find_param(p, key);
      if (param == nullptr || param->type != Param::Type::String) {
        return -1;
      }
      if (buf != nullptr && cap > 0) {
        const std::size_t n = std::min(cap - 1, param->as_string.size());
        std::memcpy(buf, param->as_string.data(), n);
        buf[n] = '\0';
      }
      return static_cast<std::int64_t>(param->as_string.size());
    };
    h.param_count = [](const mrta_params* p) -> std::size_t {
      return p == nullptr ? 0 : p->items->size();
    };
    h.param_key = [](const mrta_params* p, std::size_t i) -> const char* {
      return p == nullptr || i >= p->items->size() ? "" : (*p->items)[i].key.c_str();
    };
    h.create_context = [](const mrta_params* p) -> void* {
      return p == nullptr ? nullptr : p->context;
    };
    // The facts of a turn stay readable after a failure, and a bad handle
    // reads as robot 0 of area 0: plugins index their arrays with them, and
    // the run's error is reported when the call returns.
    h.now = [](const mrta_turn* t) -> std::int64_t {
      Simulation* sim = current_simulation;
      if (sim == nullptr) {
        return -1;
      }
      sim->check_turn(t);
      return sim->now();
    };
    h.turn_robot = [](const mrta_turn* t) -> std::int32_t {
      Simulation* sim = current_simulation;
      const TurnState* turn = sim != nullptr ? sim->check_turn(t) : nullptr;
      return turn != nullptr ? turn->robot : 0;
    };
    h.turn_area = [](const mrta_turn* t) -> std::int32_t {
      Simulation* sim = current_simulation;
      const TurnState* turn = sim != nullptr ? sim->check_turn(t) : nullptr;
      return turn != nullptr ? turn->area : 0;
    };
    h.robot_state = [](const mrta_turn* t, std::int32_t robot, mrta_robot_state* out) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.robot_state(turn, robot, out);
      });
    };
    h.running = [](const mrta_turn* t, std::int32_t robot, mrta_task* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s, const TurnState* turn) {
        return s.running(turn, robot, buf, cap);
      });
    };
    h.pending = [](const mrta_turn* t, mrta_task* buf, std::size_t cap) {
      return guard(t, std::size_t{0},
                   [&](Simulation& s, const TurnState* turn) { return s.pending(turn, buf, cap); });
    };
    h.run = [](mrta_turn* t, std::uint64_t task, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.run_task(turn, task, flags);
      });
    };
    h.postpone = [](mrta_turn* t, std::uint64_t task) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s, const TurnState* turn) { return s.postpone(turn, task); });
    };
    h.offer = [](mrta_turn* t, std::uint64_t task, mrta_answer* answers, std::size_t cap) {
      return guard(t, std::int64_t{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.offer(turn, task, answers, cap);
      });
    };
    h.award = [](mrta_turn* t, std::uint64_t task, std::int32_t receiver, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.award(turn, task, receiver, flags);
      });
    };
    h.assign = [](mrta_turn* t, std::uint64_t task, std::int32_t robot, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.assign(turn, task, robot, flags);
      });
    };
    h.enqueue = [](mrta_turn* t, std::uint64_t task, std::int32_t robot) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.enqueue(turn, task, robot);
      });
    };
    h.area_robots = [](const mrta_turn* t, std::int32_t* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s, const TurnState* turn) {
        return s.area_robots(turn, buf, cap);
      });
    };
    h.eviction_cost = [](const mrta_turn* t, std::uint64_t task, std::int32_t robot,
                         double* freed) {
      return guard(t, std::int32_t{0}, [&](Simulation& s, const TurnState* turn) {
        return s.eviction_cost(turn, task, robot, freed);
      });
    };
    h.random_u64 = [](const mrta_turn* t) {
      return guard(t, std::uint64_t{0},
                   [](Simulation& s, const TurnState*) { return s.random().next_u64(); });
    };
    h.random_unit = [](const mrta_turn* t) {
      return guard(t, 0.0, [](Simulation& s, const TurnState*) { return s.random().unit(); });
    };
    h.offer_answers = [](const mrta_turn* t, mrta_answer* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s, const TurnState* turn) {
        return s.offer_answers(turn, buf, cap);
      });
    };
    h.running_load = [](const mrta_turn* t, std::int32_t robot, double* cpu, double* mem) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.running_load(turn, robot, cpu, mem);
      });
    };
    h.robot_gpu_state = [](const mrta_turn* t, std::int32_t robot, mrta_robot_gpu* out) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.robot_gpu_state(turn, robot, out);
      });
    };
    h.task_gpu = [](const mrta_turn* t, std::uint64_t task, mrta_task_gpu* out) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s, const TurnState* turn) {
        return s.task_gpu(turn, task, out);
      });
    };
    return h;
  }();
  return host;
}

}  // namespace mrta::host_detail
