// The cycle driver of a run: simulate() creates the plugin instance, drives
// the world and the plugin through the model's cycle as kernel events
// (model section 1) and collects the results.
#include <atomic>
#include <cstring>
#include <stdexcept>

#include "cancellation.hpp"
#include "simulation_run.hpp"

namespace mrta {
namespace host_detail {
namespace {

// Distinct per simulation of the process, so that a handle of another run
// (another thread, an earlier instance) never matches either.
std::atomic<std::uint64_t> next_serial{1};

}  // namespace

Simulation::Simulation(const Scenario& scenario, const Trace& trace,
                       const PreparedAllocator& allocator, std::uint64_t seed,
                       const RunOptions& options)
    : Simulation(scenario, &trace, std::nullopt, allocator, seed, options) {}

Simulation::Simulation(const Scenario& scenario, TraceGenerator generator,
                       const PreparedAllocator& allocator, std::uint64_t seed,
                       const RunOptions& options)
    : Simulation(scenario, nullptr, std::move(generator), allocator, seed, options) {}

Simulation::Simulation(const Scenario& scenario, const Trace* trace,
                       std::optional<TraceGenerator> generator, const PreparedAllocator& allocator,
                       std::uint64_t seed, const RunOptions& options)
    : scenario_(scenario),
      trace_(trace),
      generator_(std::move(generator)),
      allocator_(allocator),
      table_(allocator.library->table()),
      options_(options),
      world_(scenario, kernel_, seed),
      metrics_(scenario.cycles, scenario.warmup, options.keep_cycles),
      random_(derive_seed(seed, "allocator:" + allocator.spec.name)),
      stream_seed_(stream_seed_of(seed, allocator.spec.name)),
      serial_((next_serial.fetch_add(1, std::memory_order_relaxed) & kSerialMask) << kCounterBits) {
  // The metrics hear of the world's events through this simulation (first,
  // as when they were an observer of their own before it): one virtual call
  // per event instead of two.
  world_.add_observer(this);
  if (scenario.faults.enabled()) {
    faults_.emplace(scenario.faults, seed);
    world_.set_failure_policy({scenario.faults.running == FaultSpec::Running::Return,
                               scenario.faults.queue == FaultSpec::Queue::Held});
  }
  if (scenario.messages.enabled()) {
    message_random_.emplace(derive_seed(seed, "messages"));
  }
  // A trace file or a workload file names its task types: their GPU needs
  // are the scenario's types of those ids, none for another id
  // (docs/scenarios.md, "Trace files", "Workload files"). A workload's
  // arrivals index its own type names, not tasks.set.
  if (trace_ != nullptr && (scenario.trace_file || scenario.workload.file)) {
    world_.map_arrival_types(trace_->types);
  } else if (generator_ && generator_->workload() != nullptr) {
    world_.map_arrival_types(generator_->workload()->types);
  }
}

Simulation::~Simulation() {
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

AllocatorResult Simulation::run() {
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
  // The decision times' clock calibrated over the run (tick_clock.hpp).
  std::optional<TickCalibration> calibration;
  if (options_.timing) {
    calibration.emplace(tick_clock_);
  }
  schedule_cycle(0);
  kernel_.run_until(scenario_.cycles);
  bool timed = options_.timing;
  if (calibration) {
    if (const std::optional<double> ns_per_tick = calibration->ns_per_tick()) {
      decision_times_.set_ns_per_tick(*ns_per_tick);
    } else {
      timed = false;  // no times rather than wrong ones
    }
  }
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
  result.summary = metrics_.summarise(world_, decision_calls_, decision_times_, timed);
  result.cycles = metrics_.take_records();
  result.diagnostics = diagnostics_;
  return result;
}

void Simulation::on_arrival(const Task& task) {
  metrics_.on_arrival(task);
  log("arrive", task);
}

void Simulation::on_start(const Task& task) {
  report("start", MRTA_EVENT_STARTED, task);
}

void Simulation::on_complete(const Task& task) {
  metrics_.on_complete(task);
  report("complete", MRTA_EVENT_COMPLETED, task);
}

void Simulation::on_fail(const Task& task) {
  metrics_.on_fail(task);
  if (task.lost) [[unlikely]] {
    report("lost", MRTA_EVENT_LOST, task);
  } else {
    report("fail", MRTA_EVENT_FAILED, task);
  }
}

void Simulation::on_return(const Task& task, int from) {
  metrics_.on_return(task, from);
  log_move("return", task, from);
  notify(MRTA_EVENT_RETURNED, task);
}

Simulation::Delivery Simulation::draw_delivery() {
  // One draw a message: lost with p, else late with q, else on time.
  const double u = message_random_->unit();
  const MessageSpec& spec = scenario_.messages;
  if (u < spec.loss) {
    metrics_.messages(1, 0, 0);
    return Delivery::Lost;
  }
  if (u < spec.loss + spec.delay_probability) {
    metrics_.messages(1, 1, 1);
    return Delivery::Late;
  }
  metrics_.messages(1, 1, 0);
  return Delivery::OnTime;
}

void Simulation::on_postpone(const Task& task) {
  report("postpone", MRTA_EVENT_POSTPONED, task);
}

void Simulation::on_preempt(const Task& task) {
  metrics_.on_preempt(task);
  report("preempt", MRTA_EVENT_PREEMPTED, task);
}

void Simulation::on_transfer(const Task& task, int from) {
  // With mobility.hold_range a transfer counts when it lands (in range or
  // not: on_transfer_landed), not at its award.
  if (!scenario_.mobility.hold_range || !scenario_.mobility.enabled) {
    metrics_.on_transfer(task, from);
  }
  log_move("transfer", task, from);
  notify(MRTA_EVENT_TRANSFERRED, task);
}

void Simulation::on_transfer_landed(const Task& task, int from, bool in_range) {
  if (in_range) {
    metrics_.on_transfer(task, from);
    return;
  }
  metrics_.transfer_failed();
  log_move("out_of_range", task, from);
}

void Simulation::log_move(const char* what, const Task& task, int from) {
  if (options_.event_log != nullptr) {
    options_.event_log->push_back(fmt::format("t={} {} task={} from={} robot={} prio={}",
                                              world_.now(), what, task.id, from, task.robot,
                                              task.priority));
  }
}

std::string Simulation::plugin_error() {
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

std::string Simulation::where() const {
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

std::string Simulation::describe(const char* what) const {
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

void Simulation::create_instance() {
  const mrta_params params{&allocator_.spec.params, allocator_.library->context()};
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

void Simulation::destroy_instance() {
  void* self = std::exchange(self_, nullptr);
  invoke("destroy", [&] {
    table_.destroy(self);
    return MRTA_OK;
  });
  raise_if_failed();
}

void Simulation::raise_if_failed() const {
  if (fatal_) {
    throw SimulationError(
        fmt::format("allocator '{}' at cycle {}: {}", name(), fatal_->cycle, fatal_->message));
  }
}

void Simulation::call_plugin(const char* what, mrta_status status) {
  raise_if_failed();
  if (status != MRTA_OK) {
    throw SimulationError(fmt::format("allocator '{}' at cycle {}: {} failed: {}", name(), now(),
                                      what, plugin_error()));
  }
}

void Simulation::report(const char* what, int kind, const Task& task) {
  log(what, task);
  notify(kind, task);
}

void Simulation::write_log(const char* what, const Task& task) {
  options_.event_log->push_back(fmt::format("t={} {} task={} robot={} prio={}", world_.now(), what,
                                            task.id, task.robot, task.priority));
}

void Simulation::deliver(int kind, const Task& task) {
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

void Simulation::schedule_cycle(Time t) {
  const auto index = static_cast<std::size_t>(t);
  if (generator_) {
    // Cycle t - 1's events have all run (this is its sample phase): its
    // rows can go.
    generator_->next(cycle_);
  }
  // Typed events (a function, this, the cycle): no std::function per event.
  const auto cycle = static_cast<std::uint64_t>(t);
  if (world_.mobility() != nullptr && t > 0) {
    // Random waypoint: every cycle after the first (docs/model.md "Movement").
    kernel_.schedule(
        t, kMove,
        [](void* self, std::uint64_t) { static_cast<Simulation*>(self)->world_.move_mobile(); },
        this, cycle);
  }
  if (!moves_at(index).empty()) {
    kernel_.schedule(
        t, kMove,
        [](void* self, std::uint64_t c) {
          static_cast<Simulation*>(self)->move_robots(static_cast<std::size_t>(c));
        },
        this, cycle);
  }
  if (faults_ && faults_->due(t)) {
    // After the moves event of the cycle (scheduled first, same phase).
    kernel_.schedule(
        t, kMove,
        [](void* self, std::uint64_t c) {
          static_cast<Simulation*>(self)->apply_faults(static_cast<Time>(c));
        },
        this, cycle);
  }
  kernel_.schedule(
      t, kArrive,
      [](void* self, std::uint64_t c) {
        static_cast<Simulation*>(self)->arrive(static_cast<Time>(c));
      },
      this, cycle);
  kernel_.schedule(
      t, kDecide,
      [](void* self, std::uint64_t c) {
        static_cast<Simulation*>(self)->decide(static_cast<std::size_t>(c));
      },
      this, cycle);
  kernel_.schedule(
      t, kSample,
      [](void* self, std::uint64_t c) {
        static_cast<Simulation*>(self)->sample(static_cast<Time>(c));
      },
      this, cycle);
}

void Simulation::move_robots(std::size_t index) {
  const auto& areas = moves_at(index);
  for (std::size_t r = 0; r < areas.size(); ++r) {
    world_.move(static_cast<int>(r), areas[r]);
  }
}

void Simulation::apply_faults(Time t) {
  while (faults_->due(t)) {
    const FaultClock::Transition change = faults_->take(t);
    if (options_.event_log != nullptr) {
      options_.event_log->push_back(fmt::format(
          "t={} {} robot={}", t, change.fails ? "robot_fail" : "robot_repair", change.robot));
    }
    if (change.fails) {
      world_.fail_robot(change.robot);
    } else {
      world_.repair_robot(change.robot);
    }
  }
}

void Simulation::arrive(Time t) {
  // An on_event of the finish phase may have failed.
  raise_if_failed();
  // Between cycles, a cancelled run stops (CancellationToken::cancel(),
  // seen through memory shared with the parent in a child process).
  if (options_.cancel != nullptr && options_.cancel->cancelled()) {
    throw RunCancelled(fmt::format("allocator '{}': cancelled at cycle {}", name(), t));
  }
  // The arrivals go to robots at random: their robots, and the last task of
  // each queue (where an insertion starts comparing), are asked for from
  // memory some arrivals ahead (a large fleet's do not fit the caches).
  constexpr std::size_t kRobotAhead = 16;
  constexpr std::size_t kQueueAhead = 8;
  const std::vector<Arrival>& arrivals = arrivals_at(static_cast<std::size_t>(t));
  for (std::size_t i = 0; i < arrivals.size(); ++i) {
    if (i + kRobotAhead < arrivals.size()) {
      world_.prefetch_robot(arrivals[i + kRobotAhead].robot);
    }
    if (i + kQueueAhead < arrivals.size()) {
      world_.prefetch_queue_back(arrivals[i + kQueueAhead].robot);
    }
    world_.arrive(arrivals[i]);
  }
}

template <class Call>
void Simulation::timed_call(const char* what, Call call) {
  mrta_status status = MRTA_OK;
  if (options_.timing) {
    // Ticks of the cheaper clock (tick_clock.hpp), made nanoseconds at the
    // end of the run: steady_clock's two reads were a fifth of a `local`
    // run's time.
    const std::uint64_t start = tick_clock_.now();
    status = invoke(what, call);
    const std::uint64_t end = tick_clock_.now();
    // A thread moved between processors whose counters disagree could read
    // a smaller end: that call counts as 0, not as 2^64 ticks.
    decision_times_.add(end >= start ? end - start : 0);
  } else {
    status = invoke(what, call);
  }
  ++decision_calls_;
  call_plugin(what, status);
}

void Simulation::decide(std::size_t index) {
  // A centralised allocator's coordinators act first, one per area.
  if (table_.coordinator_turn != nullptr) {
    for (int area = 0; area < world_.area_count(); ++area) {
      const TurnScope turn(*this, 0, TurnState::Kind::Coordinator, -1, area);
      const PositionScope at(options_.position, RunPosition::Phase::CoordinatorTurn, now(), -1,
                             area);
      timed_call("coordinator_turn", [&] { return table_.coordinator_turn(self_, turn.handle()); });
    }
  }
  // The robots decide in a random order (the trace's): the next ones, and
  // then their queued tasks, are asked for from memory a few turns ahead.
  constexpr std::size_t kRobotAhead = 4;
  constexpr std::size_t kQueueAhead = 2;
  const std::vector<int>& order = order_at(index);
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i + kRobotAhead < order.size()) {
      world_.prefetch_robot(order[i + kRobotAhead]);
    }
    if (i + kQueueAhead < order.size()) {
      world_.prefetch_queue(order[i + kQueueAhead]);
    }
    const int robot = order[i];
    if (!world_.is_up(robot)) [[unlikely]] {
      continue;  // a failed robot takes no turn; its held queue is postponed below
    }
    const TurnScope turn(*this, 0, TurnState::Kind::Robot, robot, world_.robot(robot).area);
    const PositionScope at(options_.position, RunPosition::Phase::RobotTurn, now(), robot,
                           world_.robot(robot).area);
    timed_call("robot_turn", [&] { return table_.robot_turn(self_, turn.handle()); });
    if (open_offer_) {
      metrics_.transfer_failed();
      close_open_offer();
    }
  }
  // Tasks left undecided (including tasks evicted onto a robot that had
  // already decided) are postponed at the end of the phase (model 10).
  world_.postpone_undecided();
}

void Simulation::sample(Time t) {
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

}  // namespace host_detail

AllocatorResult simulate(const Scenario& scenario, const Trace& trace,
                         const PreparedAllocator& allocator, std::uint64_t seed,
                         const RunOptions& options) {
  host_detail::Simulation simulation(scenario, trace, allocator, seed, options);
  return simulation.run();
}

AllocatorResult simulate_generated(const Scenario& scenario, std::uint64_t trace_seed,
                                   const PreparedAllocator& allocator, std::uint64_t seed,
                                   const RunOptions& options) {
  if (scenario.trace_file) {
    // Its trace is the file's: drawing one would run on other arrivals.
    throw std::logic_error("simulate_generated: the scenario has a trace file");
  }
  host_detail::Simulation simulation(scenario, TraceGenerator(scenario, trace_seed), allocator,
                                     seed, options);
  return simulation.run();
}

}  // namespace mrta
