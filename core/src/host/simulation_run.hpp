// The host side of one run, shared by its two halves: the ABI adapter
// (host_services.cpp: the mrta_host table and the turn handles the plugin
// gets) and the cycle driver (cycle_driver.cpp: the model's cycle driving
// the world and the plugin). Private to the host layer.
#ifndef MRTA_SIMULATION_RUN_HPP
#define MRTA_SIMULATION_RUN_HPP

#include <mrta/policy.h>

#include <fmt/format.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "faults.hpp"
#include "kernel.hpp"
#include "metrics.hpp"
#include "random.hpp"
#include "run_position.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "tick_clock.hpp"
#include "trace.hpp"
#include "world.hpp"

// The opaque handles of mrta/policy.h, defined by the host.
struct mrta_params {
  const std::vector<mrta::Param>* items;
  // mrta_host::create_context: the registered context of an allocator that
  // lives in the calling program, else null.
  void* context = nullptr;
};

// mrta_turn stays incomplete: a turn handle is an opaque number (see
// TurnState), never memory the host or the plugin reads.

namespace mrta::host_detail {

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

class Simulation;
// The simulation running on this thread: the host services find it here,
// not through the handle, so a bad handle is never dereferenced. (Inline,
// so that no translation unit pays for a thread_local init wrapper.) The
// initial-exec model reads it at a fixed offset from the thread pointer:
// the default model of a shared library calls __tls_get_addr in every host
// service (docs/performance.md). The library then needs 8 bytes of static
// TLS, which glibc reserves even when it is dlopen()ed (the Python module,
// the MPI module).
[[gnu::tls_model("initial-exec")]] inline thread_local Simulation* current_simulation = nullptr;

// Writes the C view of a task in place: the field stores go straight to
// the plugin's buffer. (Building a copy and assigning it made the compiler
// reload the copy in 16-byte pieces from narrower stores, which stalls on
// store forwarding: most of a robot turn's pending() before.) mrta_task has
// no padding but reserved_, so every byte is written.
inline void write_c(const Task& task, mrta_task* out) {
  out->id = task.id;
  out->cpu = task.cpu;
  out->mem = task.mem;
  out->priority = task.priority;
  out->execution_time = task.execution_time;
  out->arrival = task.arrival;
  out->deadline = task.deadline;
  out->postponements = task.postponements;
  out->transferred = task.transferred ? 1 : 0;
  out->robot = task.robot;
  out->reserved_ = task.gpu_type != 0 ? MRTA_TASK_GPU : 0;
}
static_assert(sizeof(mrta_task) == 64, "write_c writes every field of mrta_task");

inline mrta_task to_c(const Task& task) {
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
  out.reserved_ = task.gpu_type != 0 ? MRTA_TASK_GPU : 0;
  return out;
}

// The facts an instance is created with: the same for a run and a probe.
inline mrta_run_info run_info(const Scenario& scenario, std::uint64_t stream_seed) {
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
inline std::uint64_t stream_seed_of(std::uint64_t seed, const std::string& name) {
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
             std::uint64_t seed, const RunOptions& options);
  // The same with the trace drawn a cycle at a time as the run goes.
  Simulation(const Scenario& scenario, TraceGenerator generator, const PreparedAllocator& allocator,
             std::uint64_t seed, const RunOptions& options);

  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  ~Simulation() override;

  AllocatorResult run();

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
  [[gnu::cold, gnu::noinline]] void bad_turn_handle();

  // ---- mrta_host services (called from the plugin) --------------------

  mrta_status robot_state(const TurnState* t, int robot, mrta_robot_state* out);

  mrta_status running_load(const TurnState* t, int robot, double* cpu, double* mem);
  // GPU services (host_gpu.cpp).
  mrta_status robot_gpu_state(const TurnState* t, int robot, mrta_robot_gpu* out);
  mrta_status task_gpu(const TurnState* t, std::uint64_t task, mrta_task_gpu* out);
  std::size_t running(const TurnState* t, int robot, mrta_task* buf, std::size_t cap);

  std::size_t pending(const TurnState* t, mrta_task* buf, std::size_t cap);

  mrta_status run_task(const TurnState* t, TaskId id, std::uint32_t flags);

  mrta_status postpone(const TurnState* t, TaskId id);

  std::int64_t offer(const TurnState* t, TaskId id, mrta_answer* buf, std::size_t cap);

  std::size_t offer_answers(const TurnState* t, mrta_answer* buf, std::size_t cap) const;
  static void copy_answers(const std::vector<mrta_answer>& answers, mrta_answer* buf,
                           std::size_t cap);

  mrta_status award(const TurnState* t, TaskId id, int receiver, std::uint32_t flags);

  mrta_status assign(const TurnState* t, TaskId id, int robot, std::uint32_t flags);

  mrta_status enqueue(const TurnState* t, TaskId id, int robot);

  std::size_t area_robots(const TurnState* t, std::int32_t* buf, std::size_t cap);

  std::int32_t eviction_cost(const TurnState* t, TaskId id, int robot, double* freed);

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
  void on_arrival(const Task& task) override;
  void on_start(const Task& task) override;
  void on_complete(const Task& task) override;
  void on_fail(const Task& task) override;
  void on_postpone(const Task& task) override;
  void on_preempt(const Task& task) override;
  void on_transfer(const Task& task, int from) override;
  void on_return(const Task& task, int from) override;
  void on_transfer_landed(const Task& task, int from, bool in_range) override;
  void on_flight_lost(const Task& /*task*/, int /*from*/) override { metrics_.transfer_failed(); }

 private:
  // One message of an auction (docs/model.md "Lossy messages"), counted.
  // Inline: without [messages] every message is on time, and an auction
  // sends one per answer.
  enum class Delivery { OnTime, Late, Lost };
  Delivery send_message() {
    if (!message_random_) [[likely]] {
      metrics_.messages(1);
      return Delivery::OnTime;
    }
    return draw_delivery();
  }
  Delivery draw_delivery();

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

  // The answer turns of one offer, opened one after another in slot 1: the
  // slot is saved once and given back when the offer's loop ends (or
  // throws), and each receiver's turn is written field by field. (A
  // TurnScope per receiver saved and restored the whole slot each time,
  // and read it back in wider pieces than it had just been written: a
  // store-forwarding stall per answer.) Every receiver still gets a fresh
  // handle, so an answer's handle is dead once the next answer opens, and
  // all of them once the offer returns.
  class AnswerTurns {
   public:
    explicit AnswerTurns(Simulation& simulation)
        : simulation_(simulation), slot_(simulation.turns_[1]) {
      saved_.handle = slot_.handle;
      saved_.kind = slot_.kind;
      saved_.robot = slot_.robot;
      saved_.area = slot_.area;
    }
    AnswerTurns(const AnswerTurns&) = delete;
    AnswerTurns& operator=(const AnswerTurns&) = delete;
    ~AnswerTurns() {
      slot_.handle = saved_.handle;
      slot_.kind = saved_.kind;
      slot_.robot = saved_.robot;
      slot_.area = saved_.area;
    }

    // The turn of `robot` answering, in place of the previous answer's.
    [[nodiscard]] mrta_turn* open(int robot, int area) {
      const std::uint64_t generation =
          simulation_.serial_ | (++simulation_.turn_count_ & kCounterMask);
      slot_.handle = static_cast<std::uintptr_t>((generation << 1U) | 1U);
      slot_.kind = TurnState::Kind::Answer;
      slot_.robot = robot;
      slot_.area = area;
      return reinterpret_cast<mrta_turn*>(slot_.handle);  // NOLINT(performance-no-int-to-ptr)
    }

   private:
    Simulation& simulation_;
    TurnState& slot_;
    TurnState saved_;
  };

  [[nodiscard]] std::string name() const { return allocator_.spec.name; }
  [[nodiscard]] std::string plugin_error();

  // Where the run is, for messages: the turn in progress, if any.
  [[nodiscard]] std::string where() const;

  // Names a plugin call for a message: "robot_turn of robot 2".
  [[nodiscard]] std::string describe(const char* what) const;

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

  void create_instance();

  // destroy, called at the end of a finished run so that its failure is
  // the run's error too.
  void destroy_instance();

  void raise_if_failed() const;

  void call_plugin(const char* what, mrta_status status);

  // Counts a refused request: into the cycle's invalid_actions, and by
  // status into the diagnostics, which also keep where the first one was.
  mrta_status refuse(const TurnState* t, const char* service, mrta_status status);

  // A coordinator places a task of its pool on a robot of its own area.
  [[nodiscard]] mrta_status check_placement(const TurnState* t, TaskId id, int robot) const;

  [[nodiscard]] bool robot_exists(int robot) const;
  // A turn sees its own robot; a coordinator sees the robots of its area.
  [[nodiscard]] bool may_see(const TurnState* t, int robot) const;

  // A coordinator's pool, into `tasks` (cleared first; its capacity is
  // reused from call to call). A robot turn reads its queue directly.
  void area_pool(int area, std::vector<const Task*>& tasks);

  [[nodiscard]] bool is_pending_in_turn(const TurnState* t, TaskId id) const;

  // An offer not followed by an award (or an own win) failed (model 10).
  void close_offer_as_failed(TaskId id);
  // Ends the open offer, keeping its answers' buffer for the next one.
  void close_open_offer();

  void report(const char* what, int kind, const Task& task);

  // Inline: a run without an event log pays one test per task event.
  void log(const char* what, const Task& task) {
    if (options_.event_log != nullptr) {
      write_log(what, task);
    }
  }
  void write_log(const char* what, const Task& task);
  // A log line of a task that moved between robots ("transfer", "return").
  void log_move(const char* what, const Task& task, int from);

  // The checked hook when the plugin has it: a failure stops the run (it
  // is raised once the host is back in control: this may be deep inside a
  // world update).
  void notify(int kind, const Task& task) {
    // Inline: most events go to an allocator without on_event.
    if (table_.on_event_checked != nullptr || table_.on_event != nullptr) {
      deliver(kind, task);
    }
  }
  void deliver(int kind, const Task& task);

  // ---- The cycle as kernel events (model section 1) --------------------
  void schedule_cycle(Time t);

  void move_robots(std::size_t index);

  // The failures and repairs due at `t`, after the area moves.
  void apply_faults(Time t);

  void arrive(Time t);

  void decide(std::size_t index);

  // Both public constructors: the whole trace, or its generator.
  Simulation(const Scenario& scenario, const Trace* trace, std::optional<TraceGenerator> generator,
             const PreparedAllocator& allocator, std::uint64_t seed, const RunOptions& options);

  template <class Call>
  void timed_call(const char* what, Call call);

  void sample(Time t);

  // Cycle `index` of the trace: the whole trace's row, or the generator's
  // current cycle (drawn by schedule_cycle, which runs the cycles in order).
  [[nodiscard]] const std::vector<Arrival>& arrivals_at(std::size_t index) const {
    return trace_ != nullptr ? trace_->arrivals[index] : cycle_.arrivals;
  }
  [[nodiscard]] const std::vector<int>& moves_at(std::size_t index) const {
    return trace_ != nullptr ? trace_->moves[index] : cycle_.moves;
  }
  [[nodiscard]] const std::vector<int>& order_at(std::size_t index) const {
    return trace_ != nullptr ? trace_->order[index] : cycle_.order;
  }

  const Scenario& scenario_;
  const Trace* trace_;  // null: drawn by generator_ into cycle_
  std::optional<TraceGenerator> generator_;
  CycleTrace cycle_;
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
  // The answers' buffer of the last closed offer, so that an offer
  // allocates nothing once it has grown.
  std::vector<mrta_answer> spare_answers_;
  std::vector<int> receivers_;  // of the last offer, for its memory (offer())
  std::optional<Fatal> fatal_;
  // Wall-clock times of the decision calls, with --timing only;
  // otherwise only their number.
  DecisionTimes decision_times_;
  TickClock tick_clock_;  // of decision_times_
  std::uint64_t decision_calls_ = 0;
  std::vector<const Task*> pending_scratch_;  // area_pool's, for pending()
  // area_pool's scratch: where each robot's run ends, and the merge's.
  std::vector<std::size_t> pool_run_ends_, pool_merge_ends_;
  std::vector<const Task*> pool_merge_scratch_;
  Diagnostics diagnostics_;
  // Robot failures and lossy messages, when the scenario has them: their
  // own streams, never the environment's or the allocator's.
  std::optional<FaultClock> faults_;
  std::optional<Random> message_random_;
};

}  // namespace mrta::host_detail

#endif  // MRTA_SIMULATION_RUN_HPP
