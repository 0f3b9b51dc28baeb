#include "simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <optional>
#include <tuple>

#include "kernel.hpp"
#include "random.hpp"
#include "run_position.hpp"
#include "world.hpp"

// The opaque handles of mrta/policy.h, defined by the host.
struct mrta_params {
  const std::vector<mrta::Param>* items;
};

struct mrta_turn {
  enum class Kind { Robot, Answer, Coordinator };
  void* simulation;
  Kind kind;
  int robot;  // -1 for a coordinator
  int area;
};

namespace mrta {
namespace {

mrta_task to_c(const Task& task) {
  mrta_task out{};
  out.id = task.id;
  out.cpu = task.cpu;
  out.mem = task.mem;
  out.priority = task.priority;
  out.execution_time = task.execution_time;
  out.arrival = task.arrival;
  out.deadline = task.deadline;
  out.postponements = task.postponements;
  out.transferred = task.transferred ? 1 : 0;
  out.robot = task.robot;
  return out;
}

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

const char* type_text(int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return "a boolean";
    case MRTA_PARAM_INT: return "an integer";
    case MRTA_PARAM_DOUBLE: return "a number";
    default: return "a string";
  }
}

bool type_matches(const Param& param, int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return param.type == Param::Type::Bool;
    case MRTA_PARAM_INT: return param.type == Param::Type::Int;
    case MRTA_PARAM_DOUBLE:
      return param.type == Param::Type::Double || param.type == Param::Type::Int;
    default: return param.type == Param::Type::String;
  }
}

// The host side of one run. Every mrta_host callback is noexcept: a failure
// inside one is stored in `fatal_` and turned into MRTA_ERROR for the plugin;
// the host raises it once the plugin call has returned.
class Simulation final : public WorldObserver {
 public:
  Simulation(const Scenario& scenario, const Trace& trace, const PreparedAllocator& allocator,
             std::uint64_t seed, const RunOptions& options)
      : scenario_(scenario),
        trace_(trace),
        allocator_(allocator),
        table_(allocator.library->table()),
        options_(options),
        world_(scenario, kernel_),
        metrics_(scenario.cycles),
        random_(derive_seed(seed, "allocator:" + allocator.spec.name)),
        stream_seed_(derive_seed(seed, "allocator-plugin:" + allocator.spec.name)) {
    world_.add_observer(&metrics_);
    world_.add_observer(this);
  }

  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  ~Simulation() override {
    if (self_ != nullptr) {
      const PositionScope at(options_.position, RunPosition::Phase::Destroy, now());
      table_.destroy(self_);
    }
  }

  AllocatorResult run() {
    create_instance();
    if (allocator_.spec.load_state) {
      if (table_.load_state == nullptr) {
        throw SimulationError(
            fmt::format("allocator '{}': the plugin cannot load state ('load' key)", name()));
      }
      const PositionScope at(options_.position, RunPosition::Phase::LoadState, now());
      call_plugin("load_state", table_.load_state(self_, allocator_.spec.load_state->c_str()));
    }
    schedule_cycle(0);
    kernel_.run_until(scenario_.cycles);
    if (allocator_.spec.save_state) {
      if (table_.save_state == nullptr) {
        throw SimulationError(
            fmt::format("allocator '{}': the plugin cannot save state ('save' key)", name()));
      }
      const PositionScope at(options_.position, RunPosition::Phase::SaveState, now());
      call_plugin("save_state", table_.save_state(self_, allocator_.spec.save_state->c_str()));
    }
    AllocatorResult result;
    result.name = name();
    result.cycles = metrics_.records();
    result.summary =
        metrics_.summarise(world_, scenario_.warmup, std::move(decision_us_), options_.timing);
    return result;
  }

  // ---- mrta_host services (called from the plugin) --------------------
  static Simulation& of(const mrta_turn* t) { return *static_cast<Simulation*>(t->simulation); }

  mrta_status robot_state(const mrta_turn* t, int robot, mrta_robot_state* out) {
    if (out == nullptr || !may_see(t, robot)) {
      return refuse(MRTA_E_BAD_ARGUMENT);
    }
    const Robot& r = world_.robot(robot);
    *out = mrta_robot_state{};
    out->robot = robot;
    out->area = r.area;
    out->cpu_capacity = r.cpu_capacity;
    out->mem_capacity = r.mem_capacity;
    out->cpu_running = r.cpu_running;
    out->mem_running = r.mem_running;
    out->cpu_reserved = r.cpu_reserved;
    out->mem_reserved = r.mem_reserved;
    out->queued = static_cast<std::int32_t>(r.queue.size());
    out->undecided = static_cast<std::int32_t>(std::count_if(
        r.queue.begin(), r.queue.end(), [&](TaskId id) { return world_.is_pending(id, robot); }));
    return MRTA_OK;
  }

  std::size_t running(const mrta_turn* t, int robot, mrta_task* buf, std::size_t cap) {
    if (!may_see(t, robot)) {
      refuse(MRTA_E_BAD_ARGUMENT);
      return 0;
    }
    const auto& ids = world_.robot(robot).running;
    for (std::size_t i = 0; i < ids.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = to_c(world_.task(ids[i]));
    }
    return ids.size();
  }

  std::size_t pending(const mrta_turn* t, mrta_task* buf, std::size_t cap) {
    std::vector<TaskId> ids = pending_ids(t);
    for (std::size_t i = 0; i < ids.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = to_c(world_.task(ids[i]));
    }
    return ids.size();
  }

  mrta_status run_task(const mrta_turn* t, TaskId id, std::uint32_t flags) {
    if (t->kind != mrta_turn::Kind::Robot) {
      return refuse(MRTA_E_NOT_ALLOWED);
    }
    if (!world_.is_pending(id, t->robot)) {
      return refuse(MRTA_E_NOT_PENDING);
    }
    const mrta_status status = world_.run(id, t->robot, (flags & MRTA_PREEMPT) != 0);
    if (status != MRTA_OK) {
      return refuse(status);
    }
    if (open_offer_ && open_offer_->task == id) {
      // The auctioneer won its own auction: a local run, no transfer (model 10).
      metrics_.own_win();
      open_offer_.reset();
    }
    return MRTA_OK;
  }

  mrta_status postpone(const mrta_turn* t, TaskId id) {
    if (t->kind == mrta_turn::Kind::Answer || !is_pending_in_turn(t, id)) {
      return refuse(t->kind == mrta_turn::Kind::Answer ? MRTA_E_NOT_ALLOWED : MRTA_E_NOT_PENDING);
    }
    close_offer_as_failed(id);
    return world_.postpone(id);
  }

  std::int64_t offer(const mrta_turn* t, TaskId id, mrta_answer* buf, std::size_t cap) {
    if (t->kind != mrta_turn::Kind::Robot) {
      return refuse(MRTA_E_NOT_ALLOWED);
    }
    if (!world_.is_pending(id, t->robot)) {
      return refuse(MRTA_E_NOT_PENDING);
    }
    const Task& task = world_.task(id);
    if (task.transferred) {
      return refuse(MRTA_E_ALREADY_MOVED);
    }
    if (world_.now() >= task.deadline && !scenario_.transfer_at_deadline) {
      return refuse(MRTA_E_AT_DEADLINE);
    }
    close_offer_as_failed(open_offer_ ? open_offer_->task : id);
    // One broadcast message, then one answer message per robot in range.
    metrics_.messages(1);
    OpenOffer offer;
    offer.task = id;
    const mrta_task info = to_c(task);
    if (table_.answer != nullptr) {
      for (const int receiver : world_.robots_in_range(t->robot)) {
        mrta_turn answer_turn{this, mrta_turn::Kind::Answer, receiver, world_.robot(receiver).area};
        mrta_answer answer{};
        const PositionScope at(options_.position, RunPosition::Phase::Answer, now(), receiver,
                               answer_turn.area, t->robot);
        const mrta_status status = table_.answer(self_, &answer_turn, &info, t->robot, &answer);
        if (status != MRTA_OK) {
          fatal(fmt::format("answer of robot {} to an offer of task {} failed: {}", receiver, id,
                            plugin_error()));
          return MRTA_ERROR;
        }
        answer.robot = receiver;
        metrics_.messages(1);
        offer.answers.push_back(answer);
      }
    }
    for (std::size_t i = 0; i < offer.answers.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = offer.answers[i];
    }
    const auto count = static_cast<std::int64_t>(offer.answers.size());
    open_offer_ = std::move(offer);
    return count;
  }

  std::size_t offer_answers(const mrta_turn* t, mrta_answer* buf, std::size_t cap) const {
    if (t->kind != mrta_turn::Kind::Robot || !open_offer_) {
      return 0;
    }
    const auto& answers = open_offer_->answers;
    for (std::size_t i = 0; i < answers.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = answers[i];
    }
    return answers.size();
  }

  mrta_status award(const mrta_turn* t, TaskId id, int receiver, std::uint32_t flags) {
    if (t->kind != mrta_turn::Kind::Robot) {
      return refuse(MRTA_E_NOT_ALLOWED);
    }
    if (!open_offer_ || open_offer_->task != id) {
      return refuse(MRTA_E_NO_OFFER);
    }
    const auto& answers = open_offer_->answers;
    if (std::none_of(answers.begin(), answers.end(),
                     [&](const mrta_answer& a) { return a.robot == receiver; })) {
      return refuse(MRTA_E_OUT_OF_RANGE);
    }
    const mrta_status status = world_.reserve(id, receiver, (flags & MRTA_PREEMPT) != 0);
    if (status != MRTA_OK) {
      return refuse(status);
    }
    metrics_.messages(1);
    open_offer_.reset();
    return MRTA_OK;
  }

  mrta_status assign(const mrta_turn* t, TaskId id, int robot, std::uint32_t flags) {
    const mrta_status checked = check_placement(t, id, robot);
    if (checked != MRTA_OK) {
      return refuse(checked);
    }
    const mrta_status status = world_.run(id, robot, (flags & MRTA_PREEMPT) != 0);
    return status == MRTA_OK ? status : refuse(status);
  }

  mrta_status enqueue(const mrta_turn* t, TaskId id, int robot) {
    const mrta_status checked = check_placement(t, id, robot);
    return checked == MRTA_OK ? world_.enqueue(id, robot) : refuse(checked);
  }

  std::size_t area_robots(const mrta_turn* t, std::int32_t* buf, std::size_t cap) {
    // A robot does not know who shares its area (model 3); only an area
    // coordinator does.
    if (t->kind != mrta_turn::Kind::Coordinator) {
      refuse(MRTA_E_NOT_ALLOWED);
      return 0;
    }
    std::size_t count = 0;
    for (int r = 0; r < world_.robot_count(); ++r) {
      if (world_.robot(r).area == t->area) {
        if (buf != nullptr && count < cap) {
          buf[count] = r;
        }
        ++count;
      }
    }
    return count;
  }

  std::int32_t eviction_cost(const mrta_turn* t, TaskId id, int robot, double* freed) {
    if (!world_.has_task(id) || !may_see(t, robot)) {
      refuse(MRTA_E_BAD_ARGUMENT);
      return 0;
    }
    const World::EvictionPlan plan = world_.eviction_plan(world_.task(id), robot);
    if (freed != nullptr) {
      *freed = plan.freed;
    }
    return plan.possible ? 1 : 0;
  }

  Random& random() { return random_; }
  [[nodiscard]] Time now() const { return world_.now(); }
  [[nodiscard]] bool failed() const { return fatal_.has_value(); }
  void fatal(std::string message) {
    if (!fatal_) {
      fatal_ = std::move(message);
    }
  }

  // ---- WorldObserver: forwards outcomes to the plugin ------------------
  void on_arrival(const Task& task) override { log("arrive", task); }
  void on_start(const Task& task) override { report("start", MRTA_EVENT_STARTED, task); }
  void on_complete(const Task& task) override { report("complete", MRTA_EVENT_COMPLETED, task); }
  void on_fail(const Task& task) override { report("fail", MRTA_EVENT_FAILED, task); }
  void on_postpone(const Task& task) override { report("postpone", MRTA_EVENT_POSTPONED, task); }
  void on_preempt(const Task& task) override { report("preempt", MRTA_EVENT_PREEMPTED, task); }
  void on_transfer(const Task& task, int from) override {
    if (options_.event_log != nullptr) {
      options_.event_log->push_back(fmt::format("t={} transfer task={} from={} robot={} prio={}",
                                                world_.now(), task.id, from, task.robot,
                                                task.priority));
    }
    notify(MRTA_EVENT_TRANSFERRED, task);
  }

 private:
  struct OpenOffer {
    TaskId task = 0;
    std::vector<mrta_answer> answers;
  };

  [[nodiscard]] std::string name() const { return allocator_.spec.name; }
  [[nodiscard]] std::string plugin_error() const {
    const char* message = table_.last_error(self_);
    return message != nullptr && *message != '\0' ? message : "no message";
  }

  void create_instance() {
    const mrta_params params{&allocator_.spec.params};
    mrta_run_info info{};
    info.n_robots = world_.robot_count();
    info.n_areas = world_.area_count();
    info.cycles = scenario_.cycles;
    info.warmup = scenario_.warmup;
    info.laxity = scenario_.laxity;
    info.transfer_at_deadline = scenario_.transfer_at_deadline ? 1 : 0;
    info.seed = stream_seed_;
    std::array<char, 1024> error{};
    const PositionScope at(options_.position, RunPosition::Phase::Create, now());
    self_ = table_.create(&host_table(), &params, &info, error.data(), error.size());
    if (self_ == nullptr) {
      error.back() = '\0';
      throw SimulationError(fmt::format("allocator '{}' ({}): create failed: {}", name(),
                                        allocator_.library->path().string(),
                                        error[0] != '\0' ? error.data() : "no message"));
    }
  }

  void call_plugin(const char* what, mrta_status status) {
    if (fatal_) {
      throw SimulationError(fmt::format("allocator '{}' at cycle {}: {}", name(), now(), *fatal_));
    }
    if (status != MRTA_OK) {
      throw SimulationError(fmt::format("allocator '{}' at cycle {}: {} failed: {}", name(), now(),
                                        what, plugin_error()));
    }
  }

  mrta_status refuse(mrta_status status) {
    metrics_.invalid_action();
    return status;
  }

  // A coordinator places a task of its pool on a robot of its own area.
  [[nodiscard]] mrta_status check_placement(const mrta_turn* t, TaskId id, int robot) const {
    if (t->kind != mrta_turn::Kind::Coordinator) {
      return MRTA_E_NOT_ALLOWED;
    }
    if (!is_pending_in_turn(t, id)) {
      return MRTA_E_NOT_PENDING;
    }
    if (!robot_exists(robot) || world_.robot(robot).area != t->area) {
      return MRTA_E_OUT_OF_RANGE;
    }
    return MRTA_OK;
  }

  [[nodiscard]] bool robot_exists(int robot) const {
    return robot >= 0 && robot < world_.robot_count();
  }
  // A turn sees its own robot; a coordinator sees the robots of its area.
  [[nodiscard]] bool may_see(const mrta_turn* t, int robot) const {
    if (!robot_exists(robot)) {
      return false;
    }
    if (t->kind == mrta_turn::Kind::Coordinator) {
      return world_.robot(robot).area == t->area;
    }
    return robot == t->robot;
  }

  [[nodiscard]] std::vector<TaskId> pending_ids(const mrta_turn* t) const {
    std::vector<TaskId> ids;
    if (t->kind == mrta_turn::Kind::Coordinator) {
      // The area pool: every undecided task queued on a robot of the area,
      // new arrivals included, in queue order (model 6.4).
      for (int r = 0; r < world_.robot_count(); ++r) {
        if (world_.robot(r).area != t->area) {
          continue;
        }
        for (const TaskId id : world_.robot(r).queue) {
          if (world_.is_pending(id, r)) {
            ids.push_back(id);
          }
        }
      }
      std::sort(ids.begin(), ids.end(), [this](TaskId a, TaskId b) {
        const Task& x = world_.task(a);
        const Task& y = world_.task(b);
        return std::tie(x.priority, x.deadline, x.id) < std::tie(y.priority, y.deadline, y.id);
      });
    } else if (t->kind == mrta_turn::Kind::Robot) {
      for (const TaskId id : world_.robot(t->robot).queue) {
        if (world_.is_pending(id, t->robot)) {
          ids.push_back(id);
        }
      }
    }
    return ids;
  }

  [[nodiscard]] bool is_pending_in_turn(const mrta_turn* t, TaskId id) const {
    if (!world_.has_task(id)) {
      return false;
    }
    if (t->kind == mrta_turn::Kind::Coordinator) {
      const Task& task = world_.task(id);
      return world_.robot(task.robot).area == t->area && world_.is_pending(id, task.robot);
    }
    return world_.is_pending(id, t->robot);
  }

  // An offer not followed by an award (or an own win) failed (model 10).
  void close_offer_as_failed(TaskId id) {
    if (open_offer_ && open_offer_->task == id) {
      metrics_.transfer_failed();
      open_offer_.reset();
    }
  }

  void report(const char* what, int kind, const Task& task) {
    log(what, task);
    notify(kind, task);
  }

  void log(const char* what, const Task& task) {
    if (options_.event_log != nullptr) {
      options_.event_log->push_back(fmt::format("t={} {} task={} robot={} prio={}", world_.now(),
                                                what, task.id, task.robot, task.priority));
    }
  }

  void notify(int kind, const Task& task) {
    if (table_.on_event == nullptr || self_ == nullptr) {
      return;
    }
    mrta_event event{};
    event.kind = kind;
    event.robot = task.robot;
    event.time = world_.now();
    event.task = to_c(task);
    const PositionScope at(options_.position, RunPosition::Phase::OnEvent, now(), task.robot);
    table_.on_event(self_, &event);
  }

  // ---- The cycle as kernel events (model section 1) --------------------
  void schedule_cycle(Time t) {
    const auto index = static_cast<std::size_t>(t);
    if (!trace_.moves[index].empty()) {
      kernel_.schedule(t, kMove, [this, index] {
        const auto& areas = trace_.moves[index];
        for (std::size_t r = 0; r < areas.size(); ++r) {
          world_.move(static_cast<int>(r), areas[r]);
        }
      });
    }
    kernel_.schedule(t, kArrive, [this, index] {
      for (const Arrival& arrival : trace_.arrivals[index]) {
        world_.arrive(arrival);
      }
    });
    kernel_.schedule(t, kDecide, [this, index] { decide(index); });
    kernel_.schedule(t, kSample, [this, t] { sample(t); });
  }

  void decide(std::size_t index) {
    // A centralised allocator's coordinators act first, one per area.
    if (table_.coordinator_turn != nullptr) {
      for (int area = 0; area < world_.area_count(); ++area) {
        mrta_turn turn{this, mrta_turn::Kind::Coordinator, -1, area};
        const PositionScope at(options_.position, RunPosition::Phase::CoordinatorTurn, now(), -1,
                               area);
        timed_call("coordinator_turn", [&] { return table_.coordinator_turn(self_, &turn); });
      }
    }
    for (const int robot : trace_.order[index]) {
      mrta_turn turn{this, mrta_turn::Kind::Robot, robot, world_.robot(robot).area};
      const PositionScope at(options_.position, RunPosition::Phase::RobotTurn, now(), robot,
                             turn.area);
      timed_call("robot_turn", [&] { return table_.robot_turn(self_, &turn); });
      if (open_offer_) {
        metrics_.transfer_failed();
        open_offer_.reset();
      }
    }
    // Tasks left undecided (including tasks evicted onto a robot that had
    // already decided) are postponed at the end of the phase (model 10).
    world_.postpone_undecided();
  }

  template <class Call>
  void timed_call(const char* what, Call call) {
    mrta_status status = MRTA_OK;
    if (options_.timing) {
      const auto start = std::chrono::steady_clock::now();
      status = call();
      const auto end = std::chrono::steady_clock::now();
      decision_us_.push_back(std::chrono::duration<double, std::micro>(end - start).count());
    } else {
      status = call();
      decision_us_.push_back(0.0);
    }
    call_plugin(what, status);
  }

  void sample(Time t) {
    metrics_.sample(world_);
    if (options_.check_invariants) {
      try {
        world_.check_invariants();
      } catch (const std::logic_error& error) {
        throw SimulationError(fmt::format("allocator '{}': {}", name(), error.what()));
      }
    }
    if (table_.end_cycle != nullptr) {
      const PositionScope at(options_.position, RunPosition::Phase::EndCycle, t);
      table_.end_cycle(self_, t);
    }
    if (t + 1 < scenario_.cycles) {
      schedule_cycle(t + 1);
    }
  }

  static const mrta_host& host_table();

  const Scenario& scenario_;
  const Trace& trace_;
  const PreparedAllocator& allocator_;
  const mrta_policy& table_;
  RunOptions options_;
  EventQueue kernel_;
  World world_;
  Metrics metrics_;
  Random random_;
  std::uint64_t stream_seed_;
  void* self_ = nullptr;
  std::optional<OpenOffer> open_offer_;
  std::optional<std::string> fatal_;
  std::vector<double> decision_us_;
};

// Wraps a host service so that nothing escapes into plugin code and nothing
// runs after a fatal error.
template <class R, class F>
R guard(const mrta_turn* t, R on_error, F body) noexcept {
  if (t == nullptr || t->simulation == nullptr) {
    return on_error;
  }
  Simulation& sim = Simulation::of(t);
  if (sim.failed()) {
    return on_error;
  }
  try {
    return body(sim);
  } catch (const std::exception& error) {
    sim.fatal(fmt::format("host error: {}", error.what()));
  } catch (...) {
    sim.fatal("host error");
  }
  return on_error;
}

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
    h.now = [](const mrta_turn* t) -> std::int64_t {
      return guard(t, std::int64_t{-1}, [](Simulation& s) { return s.now(); });
    };
    h.turn_robot = [](const mrta_turn* t) -> std::int32_t { return t == nullptr ? -1 : t->robot; };
    h.turn_area = [](const mrta_turn* t) -> std::int32_t { return t == nullptr ? -1 : t->area; };
    h.robot_state = [](const mrta_turn* t, std::int32_t robot, mrta_robot_state* out) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s) { return s.robot_state(t, robot, out); });
    };
    h.running = [](const mrta_turn* t, std::int32_t robot, mrta_task* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s) { return s.running(t, robot, buf, cap); });
    };
    h.pending = [](const mrta_turn* t, mrta_task* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s) { return s.pending(t, buf, cap); });
    };
    h.run = [](mrta_turn* t, std::uint64_t task, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s) { return s.run_task(t, task, flags); });
    };
    h.postpone = [](mrta_turn* t, std::uint64_t task) {
      return guard(t, mrta_status{MRTA_ERROR}, [&](Simulation& s) { return s.postpone(t, task); });
    };
    h.offer = [](mrta_turn* t, std::uint64_t task, mrta_answer* answers, std::size_t cap) {
      return guard(t, std::int64_t{MRTA_ERROR},
                   [&](Simulation& s) { return s.offer(t, task, answers, cap); });
    };
    h.award = [](mrta_turn* t, std::uint64_t task, std::int32_t receiver, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s) { return s.award(t, task, receiver, flags); });
    };
    h.assign = [](mrta_turn* t, std::uint64_t task, std::int32_t robot, std::uint32_t flags) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s) { return s.assign(t, task, robot, flags); });
    };
    h.enqueue = [](mrta_turn* t, std::uint64_t task, std::int32_t robot) {
      return guard(t, mrta_status{MRTA_ERROR},
                   [&](Simulation& s) { return s.enqueue(t, task, robot); });
    };
    h.area_robots = [](const mrta_turn* t, std::int32_t* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s) { return s.area_robots(t, buf, cap); });
    };
    h.eviction_cost = [](const mrta_turn* t, std::uint64_t task, std::int32_t robot,
                         double* freed) {
      return guard(t, std::int32_t{0},
                   [&](Simulation& s) { return s.eviction_cost(t, task, robot, freed); });
    };
    h.random_u64 = [](const mrta_turn* t) {
      return guard(t, std::uint64_t{0}, [](Simulation& s) { return s.random().next_u64(); });
    };
    h.random_unit = [](const mrta_turn* t) {
      return guard(t, 0.0, [](Simulation& s) { return s.random().unit(); });
    };
    h.offer_answers = [](const mrta_turn* t, mrta_answer* buf, std::size_t cap) {
      return guard(t, std::size_t{0}, [&](Simulation& s) { return s.offer_answers(t, buf, cap); });
    };
    return h;
  }();
  return host;
}

}  // namespace

PreparedAllocator prepare_allocator(const AllocatorSpec& spec, PluginCache* cache) {
  PreparedAllocator prepared;
  prepared.spec = spec;
  try {
    if (cache != nullptr) {
      if (const auto found = cache->find(spec.plugin); found != cache->end()) {
        prepared.library = found->second;
      }
    }
    if (!prepared.library) {
      prepared.library = PluginLibrary::load(find_plugin(spec.plugin));
      if (cache != nullptr) {
        cache->emplace(spec.plugin, prepared.library);
      }
    }
  } catch (const PluginError& error) {
    // Point at the scenario: the `plugin` key, or where the allocator is named.
    if (spec.where.empty()) {
      throw;
    }
    throw PluginError(fmt::format("{}: {}: {}", spec.where,
                                  spec.plugin != spec.name ? spec.name + ".plugin" : spec.name,
                                  error.what()));
  }
  const mrta_policy& table = prepared.library->table();
  for (const Param& param : spec.params) {
    const mrta_param_spec* declared = nullptr;
    for (std::size_t i = 0; i < table.n_params; ++i) {
      if (param.key == table.params[i].name) {
        declared = &table.params[i];
      }
    }
    if (declared == nullptr) {
      std::string known;
      for (std::size_t i = 0; i < table.n_params; ++i) {
        known += (known.empty() ? "" : ", ") + std::string(table.params[i].name);
      }
      throw ScenarioError(
          fmt::format("{}: {}.{}: unknown parameter of allocator '{}' (it takes: {})", param.where,
                      spec.name, param.key, table.name, known.empty() ? "none" : known));
    }
    if (!type_matches(param, declared->type)) {
      throw ScenarioError(fmt::format("{}: {}.{}: expected {}", param.where, spec.name, param.key,
                                      type_text(declared->type)));
    }
  }
  return prepared;
}

AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options) {
  Simulation simulation(scenario, trace, allocator, seed, options);
  return simulation.run();
}

}  // namespace mrta
