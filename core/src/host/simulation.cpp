#include "simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>

#include "child_call.hpp"
#include "kernel.hpp"
#include "random.hpp"
#include "run_position.hpp"
#include "world.hpp"

// The opaque handles of mrta/policy.h, defined by the host.
struct mrta_params {
  const std::vector<mrta::Param>* items;
};

// mrta_turn stays incomplete: a turn handle is an opaque number (see
// TurnState), never memory the host or the plugin reads.

namespace mrta {
namespace {

// One turn as the host keeps it. The plugin gets `handle` cast to
// mrta_turn*: slot (bit 0) + generation (the other bits). The generation is
// the simulation's serial and a per-run turn counter, so a handle kept past
// its turn matches no slot again: using one is detected, whether it would
// have pointed at freed stack memory or at another robot's turn.
struct TurnState {
  enum class Kind { Robot, Answer, Coordinator };
  std::uintptr_t handle = 0;  // 0: no turn in this slot
  Kind kind = Kind::Robot;
  int robot = -1;  // -1 for a coordinator
  int area = -1;
};
static_assert(sizeof(std::uintptr_t) >= 8, "turn handles need 64-bit pointers");

// Slot 0 holds the robot or coordinator turn, slot 1 an answer to its offer.
constexpr std::size_t kTurnSlots = 2;
constexpr int kCounterBits = 40;  // turns per run before the counter wraps
constexpr std::uint64_t kCounterMask = (std::uint64_t{1} << kCounterBits) - 1;
constexpr int kSerialBits = 63 - kCounterBits;
constexpr std::uint64_t kSerialMask = (std::uint64_t{1} << kSerialBits) - 1;

// Distinct per simulation of the process, so that a handle of another run
// (another thread, an earlier instance) never matches either.
std::atomic<std::uint64_t> next_serial{1};

class Simulation;
// The simulation running on this thread: the host services find it here,
// not through the handle, so a bad handle is never dereferenced.
thread_local Simulation* current_simulation = nullptr;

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

// Why `param` is outside the limits declared for it, or "" when it is
// within them. A number must be finite unless the plugin says otherwise,
// also when it declares no limits (a plugin built before limits existed).
std::string limits_violation(const Param& param, int type, const mrta_param_limits* limits) {
  const std::uint32_t flags = limits != nullptr ? limits->flags : 0u;
  const bool has_min = (flags & MRTA_LIMIT_MIN) != 0;
  const bool has_max = (flags & MRTA_LIMIT_MAX) != 0;
  const bool open_min = (flags & MRTA_LIMIT_MIN_EXCLUSIVE) != 0;
  const bool open_max = (flags & MRTA_LIMIT_MAX_EXCLUSIVE) != 0;
  bool inside = true;
  std::string value;
  if (type == MRTA_PARAM_DOUBLE) {
    const double v =
        param.type == Param::Type::Int ? static_cast<double>(param.as_int) : param.as_double;
    value = param.type == Param::Type::Int ? fmt::format("{}", param.as_int) : fmt::format("{}", v);
    if (!std::isfinite(v)) {
      return (flags & MRTA_LIMIT_NONFINITE) != 0 ? "" : fmt::format("{} is not a finite number", v);
    }
    inside = (!has_min || (open_min ? v > limits->min : v >= limits->min)) &&
             (!has_max || (open_max ? v < limits->max : v <= limits->max));
  } else if (type == MRTA_PARAM_INT) {
    const std::int64_t v = param.as_int;
    value = fmt::format("{}", v);
    inside = (!has_min || (open_min ? v > limits->int_min : v >= limits->int_min)) &&
             (!has_max || (open_max ? v < limits->int_max : v <= limits->int_max));
  } else if (type == MRTA_PARAM_STRING && limits != nullptr && limits->n_choices > 0) {
    for (std::size_t c = 0; c < limits->n_choices; ++c) {
      if (param.as_string == limits->choices[c]) {
        return "";
      }
    }
    return fmt::format("{} is not a choice (must be {})", quoted(param.as_string),
                       limits_text(type, limits));
  }
  return inside ? ""
                : fmt::format("{} is out of range (must be {})", value, limits_text(type, limits));
}

// The facts an instance is created with: the same for a run and a probe.
mrta_run_info run_info(const Scenario& scenario, std::uint64_t stream_seed) {
  mrta_run_info info{};
  info.n_robots = static_cast<std::int32_t>(scenario.robots.size());
  info.n_areas = scenario.n_areas;
  info.cycles = scenario.cycles;
  info.warmup = scenario.warmup;
  info.laxity = scenario.laxity;
  info.transfer_at_deadline = scenario.transfer_at_deadline ? 1 : 0;
  info.seed = stream_seed;
  return info;
}

// The seed of an allocator's instance (mrta_run_info.seed) in a run of `seed`.
std::uint64_t stream_seed_of(std::uint64_t seed, const std::string& name) {
  return derive_seed(seed, "allocator-plugin:" + name);
}

// The host side of one run. Every mrta_host callback is noexcept: a failure
// inside one is stored in `fatal_` and turned into MRTA_ERROR for the plugin;
// the host raises it once the plugin call has returned. Every call into the
// plugin is wrapped the same way (invoke): a C++ exception thrown through
// the C ABI becomes this allocator's error, never the whole process's.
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
        stream_seed_(stream_seed_of(seed, allocator.spec.name)),
        serial_((next_serial.fetch_add(1, std::memory_order_relaxed) & kSerialMask)
                << kCounterBits) {
    world_.add_observer(&metrics_);
    world_.add_observer(this);
  }

  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  ~Simulation() override {
    // Only after a failure (run() destroys the instance itself): the run's
    // error is already on its way, so a second one from destroy is dropped.
    if (self_ != nullptr) {
      const PositionScope at(options_.position, RunPosition::Phase::Destroy, now());
      try {
        table_.destroy(self_);
      } catch (...) {  // NOLINT(bugprone-empty-catch): see above
      }
    }
  }

  AllocatorResult run() {
    const CurrentSimulation current(this);
    create_instance();
    if (allocator_.spec.load_state) {
      if (table_.load_state == nullptr) {
        throw SimulationError(
            fmt::format("allocator '{}': the plugin cannot load state ('load' key)", name()));
      }
      const PositionScope at(options_.position, RunPosition::Phase::LoadState, now());
      call_plugin("load_state", invoke("load_state", [&] {
                    return table_.load_state(self_, allocator_.spec.load_state->c_str());
                  }));
    }
    schedule_cycle(0);
    kernel_.run_until(scenario_.cycles);
    raise_if_failed();
    if (allocator_.spec.save_state) {
      if (table_.save_state == nullptr) {
        throw SimulationError(
            fmt::format("allocator '{}': the plugin cannot save state ('save' key)", name()));
      }
      const PositionScope at(options_.position, RunPosition::Phase::SaveState, now());
      call_plugin("save_state", invoke("save_state", [&] {
                    return table_.save_state(self_, allocator_.spec.save_state->c_str());
                  }));
    }
    destroy_instance();
    AllocatorResult result;
    result.name = name();
    result.cycles = metrics_.records();
    result.summary =
        metrics_.summarise(world_, scenario_.warmup, std::move(decision_us_), options_.timing);
    result.diagnostics = diagnostics_;
    return result;
  }

  // ---- Turn handles -----------------------------------------------------
  // The turn a handle stands for, or null when it matches no turn in
  // progress (its call returned, or the host never gave it).
  [[nodiscard]] const TurnState* turn_of(const mrta_turn* handle) const {
    const auto h = reinterpret_cast<std::uintptr_t>(handle);
    const TurnState& slot = turns_[h & 1U];
    return h != 0 && slot.handle == h ? &slot : nullptr;
  }
  // turn_of, making a bad handle this allocator's fatal error. On every
  // service call: the check is inline, the report out of the way.
  const TurnState* check_turn(const mrta_turn* handle) {
    const TurnState* turn = turn_of(handle);
    if (turn == nullptr) [[unlikely]] {
      bad_turn_handle();
    }
    return turn;
  }
  [[gnu::cold, gnu::noinline]] void bad_turn_handle() {
    fatal(fmt::format(
        "used a turn handle after its call returned, or one the host never gave it ({})", where()));
  }

  // ---- mrta_host services (called from the plugin) --------------------

  mrta_status robot_state(const TurnState* t, int robot, mrta_robot_state* out) {
    if (out == nullptr || !may_see(t, robot)) {
      return refuse(t, "robot_state", MRTA_E_BAD_ARGUMENT);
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

  std::size_t running(const TurnState* t, int robot, mrta_task* buf, std::size_t cap) {
    if (!may_see(t, robot)) {
      refuse(t, "running", MRTA_E_BAD_ARGUMENT);
      return 0;
    }
    const auto& ids = world_.robot(robot).running;
    for (std::size_t i = 0; i < ids.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = to_c(world_.task(ids[i]));
    }
    return ids.size();
  }

  std::size_t pending(const TurnState* t, mrta_task* buf, std::size_t cap) {
    std::vector<TaskId> ids = pending_ids(t);
    for (std::size_t i = 0; i < ids.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = to_c(world_.task(ids[i]));
    }
    return ids.size();
  }

  mrta_status run_task(const TurnState* t, TaskId id, std::uint32_t flags) {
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
      open_offer_.reset();
    }
    return MRTA_OK;
  }

  mrta_status postpone(const TurnState* t, TaskId id) {
    if (t->kind == TurnState::Kind::Answer || !is_pending_in_turn(t, id)) {
      return refuse(t, "postpone",
                    t->kind == TurnState::Kind::Answer ? MRTA_E_NOT_ALLOWED : MRTA_E_NOT_PENDING);
    }
    close_offer_as_failed(id);
    return world_.postpone(id);
  }

  std::int64_t offer(const TurnState* t, TaskId id, mrta_answer* buf, std::size_t cap) {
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
    // One broadcast message, then one answer message per robot in range.
    metrics_.messages(1);
    OpenOffer offer;
    offer.task = id;
    const mrta_task info = to_c(task);
    if (table_.answer == nullptr) {
      ++diagnostics_.offers_without_answer;
    } else {
      const int from = t->robot;
      for (const int receiver : world_.robots_in_range(from)) {
        const TurnScope answer_turn(*this, 1, TurnState::Kind::Answer, receiver,
                                    world_.robot(receiver).area);
        mrta_answer answer{};
        const PositionScope at(options_.position, RunPosition::Phase::Answer, now(), receiver,
                               world_.robot(receiver).area, from);
        const mrta_status status = invoke("answer", [&] {
          return table_.answer(self_, answer_turn.handle(), &info, from, &answer);
        });
        if (failed()) {
          return MRTA_ERROR;
        }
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

  std::size_t offer_answers(const TurnState* t, mrta_answer* buf, std::size_t cap) const {
    if (t->kind != TurnState::Kind::Robot || !open_offer_) {
      return 0;
    }
    const auto& answers = open_offer_->answers;
    for (std::size_t i = 0; i < answers.size() && i < cap && buf != nullptr; ++i) {
      buf[i] = answers[i];
    }
    return answers.size();
  }

  mrta_status award(const TurnState* t, TaskId id, int receiver, std::uint32_t flags) {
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
    const mrta_status status = world_.reserve(id, receiver, (flags & MRTA_PREEMPT) != 0);
    if (status != MRTA_OK) {
      return refuse(t, "award", status);
    }
    metrics_.messages(1);
    open_offer_.reset();
    return MRTA_OK;
  }

  mrta_status assign(const TurnState* t, TaskId id, int robot, std::uint32_t flags) {
    const mrta_status checked = check_placement(t, id, robot);
    if (checked != MRTA_OK) {
      return refuse(t, "assign", checked);
    }
    const mrta_status status = world_.run(id, robot, (flags & MRTA_PREEMPT) != 0);
    return status == MRTA_OK ? status : refuse(t, "assign", status);
  }

  mrta_status enqueue(const TurnState* t, TaskId id, int robot) {
    const mrta_status checked = check_placement(t, id, robot);
    return checked == MRTA_OK ? world_.enqueue(id, robot) : refuse(t, "enqueue", checked);
  }

  std::size_t area_robots(const TurnState* t, std::int32_t* buf, std::size_t cap) {
    // A robot does not know who shares its area (model 3); only an area
    // coordinator does.
    if (t->kind != TurnState::Kind::Coordinator) {
      refuse(t, "area_robots", MRTA_E_NOT_ALLOWED);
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

  std::int32_t eviction_cost(const TurnState* t, TaskId id, int robot, double* freed) {
    if (!world_.has_task(id) || !may_see(t, robot)) {
      refuse(t, "eviction_cost", MRTA_E_BAD_ARGUMENT);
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
  // The first error of the run wins; it is raised once the plugin call in
  // progress has returned, naming the cycle it happened in.
  void fatal(std::string message) {
    if (!fatal_) {
      fatal_ = Fatal{world_.now(), std::move(message)};
    }
  }

  // The host services of every instance (runs and probe_allocator's).
  static const mrta_host& host_table();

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

  struct Fatal {
    Time cycle;
    std::string message;
  };

  // Sets the thread's current simulation for the host services (restored
  // on every way out of run()).
  class CurrentSimulation {
   public:
    explicit CurrentSimulation(Simulation* simulation) : previous_(current_simulation) {
      current_simulation = simulation;
    }
    CurrentSimulation(const CurrentSimulation&) = delete;
    CurrentSimulation& operator=(const CurrentSimulation&) = delete;
    ~CurrentSimulation() { current_simulation = previous_; }

   private:
    Simulation* previous_;
  };

  // One turn in progress in a slot, with a fresh handle; when the call
  // returns (or throws) the slot gets back what it held, so the handle is
  // dead from then on. (A slot is saved, not just cleared: an offer made on
  // the robot turn from inside an answer opens answer turns of its own.)
  class TurnScope {
   public:
    TurnScope(Simulation& simulation, std::size_t slot, TurnState::Kind kind, int robot, int area)
        : slot_(simulation.turns_[slot]), saved_(slot_) {
      const std::uint64_t generation =
          simulation.serial_ | (++simulation.turn_count_ & kCounterMask);
      slot_ = TurnState{static_cast<std::uintptr_t>((generation << 1U) | slot), kind, robot, area};
    }
    TurnScope(const TurnScope&) = delete;
    TurnScope& operator=(const TurnScope&) = delete;
    ~TurnScope() { slot_ = saved_; }

    [[nodiscard]] mrta_turn* handle() const {
      // The handle is a number the plugin hands back, never dereferenced.
      return reinterpret_cast<mrta_turn*>(slot_.handle);  // NOLINT(performance-no-int-to-ptr)
    }

   private:
    TurnState& slot_;
    TurnState saved_;
  };

  [[nodiscard]] std::string name() const { return allocator_.spec.name; }
  [[nodiscard]] std::string plugin_error() {
    const char* message = nullptr;
    try {
      message = table_.last_error(self_);
    } catch (const std::exception& error) {
      return fmt::format("no message (last_error threw a C++ exception through the C ABI: {})",
                         error.what());
    } catch (...) {
      return "no message (last_error threw a C++ exception through the C ABI)";
    }
    return message != nullptr && *message != '\0' ? message : "no message";
  }

  // Where the run is, for messages: the turn in progress, if any.
  [[nodiscard]] std::string where() const {
    if (turns_[1].handle != 0) {
      return fmt::format("in robot {}'s answer to an offer", turns_[1].robot);
    }
    if (turns_[0].handle != 0) {
      return turns_[0].kind == TurnState::Kind::Coordinator
                 ? fmt::format("in the coordinator turn of area {}", turns_[0].area)
                 : fmt::format("in robot {}'s turn", turns_[0].robot);
    }
    return "outside any turn";
  }

  // Names a plugin call for a message: "robot_turn of robot 2".
  [[nodiscard]] std::string describe(const char* what) const {
    if (turns_[1].handle != 0 && std::strcmp(what, "answer") == 0) {
      return fmt::format("{} of robot {}", what, turns_[1].robot);
    }
    if (turns_[0].handle != 0 && std::strcmp(what, "robot_turn") == 0) {
      return fmt::format("{} of robot {}", what, turns_[0].robot);
    }
    if (turns_[0].handle != 0 && std::strcmp(what, "coordinator_turn") == 0) {
      return fmt::format("{} of area {}", what, turns_[0].area);
    }
    return what;
  }

  // Calls into the plugin. The C ABI has no exceptions, but a plugin
  // written in C++ may still let one escape: it becomes this allocator's
  // error (raised like any other once the host is back in control) instead
  // of unwinding through the host and ending every allocator's run.
  template <class Call>
  mrta_status invoke(const char* what, Call call) noexcept {
    try {
      return call();
    } catch (const std::exception& error) {
      fatal(fmt::format("{} threw a C++ exception through the C ABI: {}", describe(what),
                        error.what()));
    } catch (...) {
      fatal(fmt::format("{} threw a C++ exception (not a std::exception) through the C ABI",
                        describe(what)));
    }
    return MRTA_ERROR;
  }

  void create_instance() {
    const mrta_params params{&allocator_.spec.params};
    const mrta_run_info info = run_info(scenario_, stream_seed_);
    std::array<char, 1024> error{};
    const PositionScope at(options_.position, RunPosition::Phase::Create, now());
    try {
      self_ = table_.create(&host_table(), &params, &info, error.data(), error.size());
    } catch (const std::exception& thrown) {
      throw SimulationError(
          fmt::format("allocator '{}' ({}): create threw a C++ exception through the C ABI: {}",
                      name(), allocator_.library->path().string(), thrown.what()));
    } catch (...) {
      throw SimulationError(fmt::format(
          "allocator '{}' ({}): create threw a C++ exception (not a std::exception) through the "
          "C ABI",
          name(), allocator_.library->path().string()));
    }
    // A create that used a turn service (there is no turn yet) fails too.
    raise_if_failed();
    if (self_ == nullptr) {
      error.back() = '\0';
      throw SimulationError(fmt::format("allocator '{}' ({}): create failed: {}", name(),
                                        allocator_.library->path().string(),
                                        error[0] != '\0' ? error.data() : "no message"));
    }
  }

  // destroy, called at the end of a finished run so that its failure is
  // the run's error too.
  void destroy_instance() {
    void* self = std::exchange(self_, nullptr);
    invoke("destroy", [&] {
      table_.destroy(self);
      return MRTA_OK;
    });
    raise_if_failed();
  }

  void raise_if_failed() const {
    if (fatal_) {
      throw SimulationError(
          fmt::format("allocator '{}' at cycle {}: {}", name(), fatal_->cycle, fatal_->message));
    }
  }

  void call_plugin(const char* what, mrta_status status) {
    raise_if_failed();
    if (status != MRTA_OK) {
      throw SimulationError(fmt::format("allocator '{}' at cycle {}: {} failed: {}", name(), now(),
                                        what, plugin_error()));
    }
  }

  // Counts a refused request: into the cycle's invalid_actions, and by
  // status into the diagnostics, which also keep where the first one was.
  mrta_status refuse(const TurnState* t, const char* service, mrta_status status) {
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

  // A coordinator places a task of its pool on a robot of its own area.
  [[nodiscard]] mrta_status check_placement(const TurnState* t, TaskId id, int robot) const {
    if (t->kind != TurnState::Kind::Coordinator) {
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
  [[nodiscard]] bool may_see(const TurnState* t, int robot) const {
    if (!robot_exists(robot)) {
      return false;
    }
    if (t->kind == TurnState::Kind::Coordinator) {
      return world_.robot(robot).area == t->area;
    }
    return robot == t->robot;
  }

  [[nodiscard]] std::vector<TaskId> pending_ids(const TurnState* t) const {
    std::vector<TaskId> ids;
    if (t->kind == TurnState::Kind::Coordinator) {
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
    } else if (t->kind == TurnState::Kind::Robot) {
      for (const TaskId id : world_.robot(t->robot).queue) {
        if (world_.is_pending(id, t->robot)) {
          ids.push_back(id);
        }
      }
    }
    return ids;
  }

  [[nodiscard]] bool is_pending_in_turn(const TurnState* t, TaskId id) const {
    if (!world_.has_task(id)) {
      return false;
    }
    if (t->kind == TurnState::Kind::Coordinator) {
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

  // The checked hook when the plugin has it: a failure stops the run (it
  // is raised once the host is back in control: this may be deep inside a
  // world update).
  void notify(int kind, const Task& task) {
    // Inline: most events go to an allocator without on_event.
    if (table_.on_event_checked != nullptr || table_.on_event != nullptr) {
      deliver(kind, task);
    }
  }
  void deliver(int kind, const Task& task) {
    if (self_ == nullptr || failed()) {
      return;
    }
    mrta_event event{};
    event.kind = kind;
    event.robot = task.robot;
    event.time = world_.now();
    event.task = to_c(task);
    const PositionScope at(options_.position, RunPosition::Phase::OnEvent, now(), task.robot);
    const mrta_status status = invoke("on_event", [&] {
      if (table_.on_event_checked != nullptr) {
        return table_.on_event_checked(self_, &event);
      }
      table_.on_event(self_, &event);
      return MRTA_OK;
    });
    if (status != MRTA_OK && !failed()) {
      fatal(fmt::format("on_event failed: {}", plugin_error()));
    }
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
      // An on_event of the finish phase may have failed.
      raise_if_failed();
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
        const TurnScope turn(*this, 0, TurnState::Kind::Coordinator, -1, area);
        const PositionScope at(options_.position, RunPosition::Phase::CoordinatorTurn, now(), -1,
                               area);
        timed_call("coordinator_turn",
                   [&] { return table_.coordinator_turn(self_, turn.handle()); });
      }
    }
    for (const int robot : trace_.order[index]) {
      const TurnScope turn(*this, 0, TurnState::Kind::Robot, robot, world_.robot(robot).area);
      const PositionScope at(options_.position, RunPosition::Phase::RobotTurn, now(), robot,
                             world_.robot(robot).area);
      timed_call("robot_turn", [&] { return table_.robot_turn(self_, turn.handle()); });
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
      status = invoke(what, call);
      const auto end = std::chrono::steady_clock::now();
      decision_us_.push_back(std::chrono::duration<double, std::micro>(end - start).count());
    } else {
      status = invoke(what, call);
      decision_us_.push_back(0.0);
    }
    call_plugin(what, status);
  }

  void sample(Time t) {
    raise_if_failed();  // an on_event of the decide phase's postponements
    metrics_.sample(world_);
    if (options_.check_invariants) {
      try {
        world_.check_invariants();
      } catch (const std::logic_error& error) {
        throw SimulationError(fmt::format("allocator '{}': {}", name(), error.what()));
      }
    }
    const PositionScope at(options_.position, RunPosition::Phase::EndCycle, t);
    if (table_.end_cycle_checked != nullptr) {
      call_plugin("end_cycle",
                  invoke("end_cycle", [&] { return table_.end_cycle_checked(self_, t); }));
    } else if (table_.end_cycle != nullptr) {
      call_plugin("end_cycle", invoke("end_cycle", [&] {
                    table_.end_cycle(self_, t);
                    return MRTA_OK;
                  }));
    }
    if (t + 1 < scenario_.cycles) {
      schedule_cycle(t + 1);
    }
  }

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
  std::uint64_t serial_;          // this simulation's bits of every turn handle
  std::uint64_t turn_count_ = 0;  // turns opened so far
  std::array<TurnState, kTurnSlots> turns_{};
  void* self_ = nullptr;
  std::optional<OpenOffer> open_offer_;
  std::optional<Fatal> fatal_;
  std::vector<double> decision_us_;
  Diagnostics diagnostics_;
};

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
    return h;
  }();
  return host;
}

}  // namespace

std::string status_name(mrta_status status) {
  switch (status) {
    case MRTA_OK: return "MRTA_OK";
    case MRTA_ERROR: return "MRTA_ERROR";
    case MRTA_E_NO_FIT: return "MRTA_E_NO_FIT";
    case MRTA_E_NOT_PENDING: return "MRTA_E_NOT_PENDING";
    case MRTA_E_OUT_OF_RANGE: return "MRTA_E_OUT_OF_RANGE";
    case MRTA_E_NOT_ALLOWED: return "MRTA_E_NOT_ALLOWED";
    case MRTA_E_ALREADY_MOVED: return "MRTA_E_ALREADY_MOVED";
    case MRTA_E_BAD_ARGUMENT: return "MRTA_E_BAD_ARGUMENT";
    case MRTA_E_NO_OFFER: return "MRTA_E_NO_OFFER";
    case MRTA_E_AT_DEADLINE: return "MRTA_E_AT_DEADLINE";
    default: return fmt::format("status {}", status);
  }
}

std::uint64_t Diagnostics::refused_total() const {
  std::uint64_t total = 0;
  for (const std::uint64_t count : refused) {
    total += count;
  }
  return total;
}

void Diagnostics::merge(const Diagnostics& other, std::size_t replication) {
  for (std::size_t i = 0; i < kCodes; ++i) {
    refused[i] += other.refused[i];
  }
  if (!first_refusal && other.first_refusal) {
    first_refusal = other.first_refusal;
    first_refusal->replication = replication;
  }
  offers_without_answer += other.offers_without_answer;
}

std::vector<std::string> Diagnostics::warnings(const std::string& allocator,
                                               std::size_t runs) const {
  std::vector<std::string> lines;
  const std::string over = runs > 1 ? fmt::format(" over {} replications", runs) : std::string();
  if (const std::uint64_t total = refused_total(); total > 0) {
    std::string counts;
    // Most negative last, as the header lists them; the unknown ones at the end.
    for (std::size_t i = 1; i <= kCodes; ++i) {
      const std::size_t code = i % kCodes;
      if (refused[code] > 0) {
        counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ",
                              code == 0 ? std::string("other statuses")
                                        : status_name(-static_cast<mrta_status>(code)),
                              refused[code]);
      }
    }
    std::string first;
    if (first_refusal) {
      const Refusal& f = *first_refusal;
      const std::string turn = std::strcmp(f.turn, "coordinator") == 0
                                   ? fmt::format("the coordinator turn of area {}", f.area)
                               : std::strcmp(f.turn, "answer") == 0
                                   ? fmt::format("robot {}'s answer to an offer", f.robot)
                                   : fmt::format("robot {}'s turn", f.robot);
      first = fmt::format(
          "; the first: {} ({}) in {} at cycle {}{}", f.service, status_name(f.status), turn,
          f.cycle, runs > 1 ? fmt::format(" of replication {}", f.replication) : std::string());
    }
    lines.push_back(fmt::format("allocator '{}' made {} request{} the host refused{} ({}){}",
                                allocator, total, total == 1 ? "" : "s", over, counts, first));
  }
  if (offers_without_answer > 0) {
    lines.push_back(
        fmt::format("allocator '{}' offered {} task{}{} but has no answer: no robot can bid",
                    allocator, offers_without_answer, offers_without_answer == 1 ? "" : "s", over));
  }
  return lines;
}

PreparedAllocator prepare_allocator(const AllocatorSpec& spec, PluginCache* cache) {
  PreparedAllocator prepared;
  prepared.spec = spec;
  try {
    prepared.library = cache != nullptr ? cache->load(spec.plugin)
                                        : PluginLibrary::load(find_plugin(spec.plugin));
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
    const auto index = static_cast<std::size_t>(declared - table.params);
    if (const std::string violation =
            limits_violation(param, declared->type, prepared.library->limits(index));
        !violation.empty()) {
      throw ScenarioError(
          fmt::format("{}: {}.{}: {}", param.where, spec.name, param.key, violation));
    }
  }
  return prepared;
}

void check_allocator_state(const PreparedAllocator& allocator, std::int64_t replications) {
  namespace fs = std::filesystem;
  const AllocatorSpec& spec = allocator.spec;
  const mrta_policy& table = allocator.library->table();
  const auto fail = [&](const std::string& where, const char* key, const std::string& what) {
    throw ScenarioError(
        fmt::format("{}{}.{}: {}", where.empty() ? "" : where + ": ", spec.name, key, what));
  };
  std::error_code error;
  if (spec.load_state) {
    const fs::path& file = *spec.load_state;
    if (table.load_state == nullptr) {
      fail(spec.load_where, "load",
           fmt::format("the plugin of allocator '{}' cannot load state (it has no load_state)",
                       spec.name));
    }
    const fs::file_status status = fs::status(file, error);
    if (!fs::exists(status)) {
      fail(spec.load_where, "load", fmt::format("{} does not exist", file.string()));
    }
    if (fs::is_directory(status)) {
      fail(spec.load_where, "load", fmt::format("{} is a directory, not a file", file.string()));
    }
    if (!fs::is_regular_file(status)) {
      fail(spec.load_where, "load", fmt::format("{} is not a regular file", file.string()));
    }
  }
  if (spec.save_state) {
    const fs::path& file = *spec.save_state;
    if (table.save_state == nullptr) {
      fail(spec.save_where, "save",
           fmt::format("the plugin of allocator '{}' cannot save state (it has no save_state)",
                       spec.name));
    }
    if (fs::is_directory(fs::status(file, error))) {
      fail(spec.save_where, "save", fmt::format("{} is a directory, not a file", file.string()));
    }
    // The plugin writes the file at the end of the run: a missing directory
    // would only show after the whole run.
    if (const fs::path dir = file.parent_path(); !dir.empty()) {
      const fs::file_status status = fs::status(dir, error);
      if (!fs::exists(status)) {
        fail(spec.save_where, "save", fmt::format("the directory {} does not exist", dir.string()));
      }
      if (!fs::is_directory(status)) {
        fail(spec.save_where, "save", fmt::format("{} is not a directory", dir.string()));
      }
    }
    if (replications > 1 && spec.load_state) {
      // Both exist (load was checked): the same file under any spelling.
      const bool same = fs::equivalent(*spec.load_state, file, error) ||
                        fs::absolute(*spec.load_state, error).lexically_normal() ==
                            fs::absolute(file, error).lexically_normal();
      if (same) {
        fail(spec.save_where, "save",
             "`load` and `save` name the same file, which replication 0 would write while the "
             "other replications read it");
      }
    }
  }
}

void probe_allocator(const Scenario& scenario, const PreparedAllocator& allocator,
                     ProbeCache* cache, bool in_process) {
  const AllocatorSpec& spec = allocator.spec;
  const mrta_policy& table = allocator.library->table();
  // Replication 0's seed: the others differ only in it.
  const mrta_run_info info = run_info(scenario, stream_seed_of(scenario.seed, spec.name));
  std::string key;
  if (cache != nullptr) {
    // Everything a constructor may judge, but the seed: a campaign varying
    // `seed` would otherwise create every allocator once per point, and a
    // plugin has no business refusing one seed and accepting another.
    key = fmt::format("{}\n{} {} {} {} {} {}\n{}\n", allocator.library->path().string(),
                      info.n_robots, info.n_areas, info.cycles, info.warmup, info.laxity,
                      info.transfer_at_deadline,
                      spec.load_state ? spec.load_state->string() : std::string());
    for (const Param& p : spec.params) {
      key +=
          fmt::format("{} {} {} {} {} {:a} {} {}\n", p.key.size(), p.key, static_cast<int>(p.type),
                      p.as_bool, p.as_int, p.as_double, p.as_string.size(), p.as_string);
    }
    if (cache->contains(key)) {
      return;
    }
  }
  const std::string who = (spec.where.empty() ? "" : spec.where + ": ") + spec.name;
  const auto probe = [&] {
    const mrta_params params{&spec.params};
    // The plugin's calls are guarded as in a run: an exception that escapes
    // through the C ABI is the allocator's failure, not the host's.
    const auto guarded = [&](const char* what, const auto& call) {
      try {
        return call();
      } catch (const std::exception& thrown) {
        throw ScenarioError(fmt::format("{}: {} threw a C++ exception through the C ABI: {}", who,
                                        what, thrown.what()));
      } catch (...) {
        throw ScenarioError(fmt::format(
            "{}: {} threw a C++ exception (not a std::exception) through the C ABI", who, what));
      }
    };
    std::array<char, 1024> error{};
    void* self = guarded("create", [&] {
      return table.create(&Simulation::host_table(), &params, &info, error.data(), error.size());
    });
    if (self == nullptr) {
      error.back() = '\0';
      throw ScenarioError(fmt::format("{}: create failed: {}", who,
                                      error[0] != '\0' ? error.data() : "no message"));
    }
    std::string load_failure;
    try {
      if (spec.load_state && table.load_state != nullptr &&
          guarded("load_state", [&] { return table.load_state(self, spec.load_state->c_str()); }) !=
              MRTA_OK) {
        const char* message = guarded("last_error", [&] { return table.last_error(self); });
        load_failure = fmt::format(
            "{}{}.load: {}", spec.load_where.empty() ? "" : spec.load_where + ": ", spec.name,
            message != nullptr && *message != '\0' ? message : "load_state failed");
      }
    } catch (...) {
      guarded("destroy", [&] {
        table.destroy(self);
        return 0;
      });
      throw;
    }
    guarded("destroy", [&] {
      table.destroy(self);
      return 0;
    });
    if (!load_failure.empty()) {
      throw ScenarioError(load_failure);
    }
  };
  if (in_process) {
    probe();
  } else {
    call_in_child(probe, who, "create");
  }
  if (cache != nullptr) {
    cache->insert(std::move(key));
  }
}

AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options) {
  Simulation simulation(scenario, trace, allocator, seed, options);
  return simulation.run();
}

}  // namespace mrta
