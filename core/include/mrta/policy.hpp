// mrta/policy.hpp — header-only C++ layer over the C ABI of mrta/policy.h.
//
// An allocator author writes an ordinary class and registers it with
// MRTA_REGISTER_ALLOCATOR(Class). The class needs:
//
//   static constexpr mrta::PluginInfo info{"name", "one-line description", "1.0"};
//   explicit Class(const mrta::Config& config);     // reads its parameters
//   void robot_turn(mrta::Turn& turn);              // a robot's decide phase
//
// and may add, each one turning on an optional capability of the table:
//
//   static constexpr mrta::Parameter params[] = {
//       mrta::Parameter::real("key", "0.5", "what").in(0.0, 1.0)};  // checked by the host
//   (or the plain C form: static constexpr mrta_param_spec params[] = {...}, with an
//   optional parallel static constexpr mrta_param_limits param_limits[])
//   mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int from);
//   void coordinator_turn(mrta::Turn& turn);        // makes it centralised
//   void on_event(const mrta_event& event);
//   void end_cycle(std::int64_t time);
//   void save_state(const std::string& path);
//   void load_state(const std::string& path);
//
// Exceptions thrown by these members never cross the boundary: the layer
// catches them and returns MRTA_ERROR with the message, which stops the run
// of that allocator (on_event and end_cycle included: the layer fills the
// status-returning on_event_checked / end_cycle_checked of the table).
//
// A member named like a capability whose signature the layer does not accept
// (say `answer` taking a non-const `mrta::Turn&`) is a compile-time error,
// not a capability silently left out.
#ifndef MRTA_POLICY_HPP
#define MRTA_POLICY_HPP

#include <mrta/policy.h>

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <iterator>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace mrta {

struct PluginInfo {
  const char* name;
  const char* description;
  const char* version;
};

// A declared parameter with the values it accepts, for
// `static constexpr mrta::Parameter params[]`. The host checks every value a
// scenario gives against these limits before the constructor runs, and
// reports one outside them with the key's file:line:col, like a scenario key:
//
//   static constexpr const char* kLosses[] = {"mse", "huber"};
//   static constexpr mrta::Parameter params[] = {
//       mrta::Parameter::real("gamma", "0.5", "discount factor").in(0.0, 1.0),
//       mrta::Parameter::real("rate", "0.001", "step size").above(0.0),
//       mrta::Parameter::integer("batch", "24", "batch size").in(1, 65536),
//       mrta::Parameter::text("loss", "mse", "loss function").one_of(kLosses),
//       mrta::Parameter::boolean("learn", "true", "learn online"),
//   };
//
// A number (real) is always refused when it is nan or infinite, unless
// allow_nonfinite(). An integer parameter takes integer bounds. A misuse
// (bounds on a string, a fractional bound for an integer) does not compile.
class Parameter {
 public:
  static constexpr Parameter boolean(const char* name, const char* default_value,
                                     const char* description) {
    return {name, MRTA_PARAM_BOOL, default_value, description};
  }
  static constexpr Parameter integer(const char* name, const char* default_value,
                                     const char* description) {
    return {name, MRTA_PARAM_INT, default_value, description};
  }
  static constexpr Parameter real(const char* name, const char* default_value,
                                  const char* description) {
    return {name, MRTA_PARAM_DOUBLE, default_value, description};
  }
  static constexpr Parameter text(const char* name, const char* default_value,
                                  const char* description) {
    return {name, MRTA_PARAM_STRING, default_value, description};
  }

  // value >= low / value > low / value <= high / value < high.
  template <class N>
  [[nodiscard]] constexpr Parameter at_least(N low) const {
    return bound(false, false, low);
  }
  template <class N>
  [[nodiscard]] constexpr Parameter above(N low) const {
    return bound(false, true, low);
  }
  template <class N>
  [[nodiscard]] constexpr Parameter at_most(N high) const {
    return bound(true, false, high);
  }
  template <class N>
  [[nodiscard]] constexpr Parameter below(N high) const {
    return bound(true, true, high);
  }
  // low <= value <= high.
  template <class L, class H>
  [[nodiscard]] constexpr Parameter in(L low, H high) const {
    return at_least(low).at_most(high);
  }
  // A real that may be nan or +-inf (bounds then apply to the finite values).
  [[nodiscard]] constexpr Parameter allow_nonfinite() const {
    if (spec.type != MRTA_PARAM_DOUBLE) {
      throw std::logic_error("mrta::Parameter: allow_nonfinite() is for real parameters");
    }
    Parameter p = *this;
    p.limits.flags |= MRTA_LIMIT_NONFINITE;
    return p;
  }
  // A string that must be one of `choices` (an array with static storage).
  template <std::size_t N>
  [[nodiscard]] constexpr Parameter one_of(const char* const (&choices)[N]) const {
    if (spec.type != MRTA_PARAM_STRING) {
      throw std::logic_error("mrta::Parameter: one_of() is for text parameters");
    }
    Parameter p = *this;
    p.limits.choices = choices;
    p.limits.n_choices = N;
    return p;
  }

  mrta_param_spec spec{};
  mrta_param_limits limits{};

 private:
  constexpr Parameter(const char* name, std::int32_t type, const char* default_value,
                      const char* description)
      : spec{name, type, default_value, description} {}

  template <class N>
  [[nodiscard]] constexpr Parameter bound(bool upper, bool exclusive, N value) const {
    static_assert(std::is_arithmetic_v<N> && !std::is_same_v<N, bool>,
                  "mrta::Parameter: a bound is a number");
    Parameter p = *this;
    if (spec.type == MRTA_PARAM_INT) {
      if constexpr (std::is_floating_point_v<N>) {
        throw std::logic_error("mrta::Parameter: an integer parameter takes integer bounds");
      } else {
        (upper ? p.limits.int_max : p.limits.int_min) = static_cast<std::int64_t>(value);
      }
    } else if (spec.type == MRTA_PARAM_DOUBLE) {
      (upper ? p.limits.max : p.limits.min) = static_cast<double>(value);
    } else {
      throw std::logic_error("mrta::Parameter: only numbers have bounds");
    }
    const std::uint32_t bit = upper ? MRTA_LIMIT_MAX : MRTA_LIMIT_MIN;
    const std::uint32_t open = upper ? MRTA_LIMIT_MAX_EXCLUSIVE : MRTA_LIMIT_MIN_EXCLUSIVE;
    p.limits.flags = (p.limits.flags | bit) & ~open;
    if (exclusive) {
      p.limits.flags |= open;
    }
    return p;
  }
};

// The allocator's scenario table and the facts of the run.
// REQUIRES: used only inside the constructor (the host owns the table).
class Config {
 public:
  Config(const mrta_host* host, const mrta_params* params, const mrta_run_info* info)
      : host_(host), params_(params), info_(*info) {}

  [[nodiscard]] const mrta_run_info& run() const { return info_; }
  [[nodiscard]] bool has(const char* key) const {
    for (std::size_t i = 0; i < host_->param_count(params_); ++i) {
      if (std::strcmp(host_->param_key(params_, i), key) == 0) {
        return true;
      }
    }
    return false;
  }
  [[nodiscard]] double get(const char* key, double fallback) const {
    double value = fallback;
    return host_->param_double(params_, key, &value) != 0 ? value : checked(key, fallback);
  }
  [[nodiscard]] std::int64_t get(const char* key, std::int64_t fallback) const {
    std::int64_t value = fallback;
    return host_->param_int(params_, key, &value) != 0 ? value : checked(key, fallback);
  }
  [[nodiscard]] int get(const char* key, int fallback) const {
    return static_cast<int>(get(key, static_cast<std::int64_t>(fallback)));
  }
  [[nodiscard]] bool get(const char* key, bool fallback) const {
    std::int32_t value = fallback ? 1 : 0;
    return host_->param_bool(params_, key, &value) != 0 ? value != 0 : checked(key, fallback);
  }
  [[nodiscard]] std::string get(const char* key, const char* fallback) const {
    const std::int64_t length = host_->param_string(params_, key, nullptr, 0);
    if (length < 0) {
      return checked(key, std::string(fallback));
    }
    std::string value(static_cast<std::size_t>(length) + 1, '\0');
    host_->param_string(params_, key, value.data(), value.size());
    value.resize(static_cast<std::size_t>(length));
    return value;
  }

 private:
  // A key that is present but did not read as the asked type is an error,
  // never a silent default.
  template <class T>
  T checked(const char* key, T fallback) const {
    if (has(key)) {
      throw std::invalid_argument(std::string("parameter '") + key + "' has the wrong type");
    }
    return fallback;
  }

  const mrta_host* host_;
  const mrta_params* params_;
  mrta_run_info info_;
};

// One turn: a robot's decision round, its answer to an offer, or an area
// coordinator's round. Thin, allocation-light wrappers over mrta_host.
// Valid only during the call that gave it: a copy kept for later holds a
// dead handle, and the host fails the run on its first use.
class Turn {
 public:
  Turn(const mrta_host* host, mrta_turn* turn) : host_(host), turn_(turn) {}
  // A copy does not take over the kept robot() (below): a copy kept past
  // the call must reach the host on its first use, which fails the run.
  Turn(const Turn& other)
      : host_(other.host_), turn_(other.turn_), last_status_(other.last_status_) {}
  Turn& operator=(const Turn& other) {
    if (this != &other) {
      host_ = other.host_;
      turn_ = other.turn_;
      last_status_ = other.last_status_;
      robot_ = -1;
    }
    return *this;
  }
  ~Turn() = default;

  [[nodiscard]] std::int64_t now() const { return host_->now(turn_); }
  // Asked of the host once per Turn object: a turn's robot does not change
  // during its call, and the bid of every answer needs it
  // (docs/performance.md). A coordinator turn has none (-1): asked each
  // time.
  [[nodiscard]] int robot() const {
    if (robot_ < 0) {
      robot_ = host_->turn_robot(turn_);
    }
    return robot_;
  }
  [[nodiscard]] int area() const { return host_->turn_area(turn_); }

  // The turn's robot, or in a coordinator turn any robot of the area.
  [[nodiscard]] mrta_robot_state state(int robot_id = -1) const {
    mrta_robot_state out{};
    host_->robot_state(turn_, robot_id < 0 ? robot() : robot_id, &out);
    return out;
  }
  // The same written into a state the allocator keeps. The host writes it
  // field by field; reading those fields back one by one is forwarded from
  // the stores, where the copy out of `state()` reads them back in wider
  // pieces and stalls (docs/performance.md, "pauction"). When the host
  // refuses (a robot this turn may not see, a failed run), `out` is all
  // zeros, as `state()` would be, and the host's status is returned.
  mrta_status state(mrta_robot_state& out, int robot_id = -1) const {
    const mrta_status status = host_->robot_state(turn_, robot_id < 0 ? robot() : robot_id, &out);
    if (status != MRTA_OK) {
      out = mrta_robot_state{};
    }
    return status;
  }
  [[nodiscard]] std::vector<mrta_task> running(int robot_id = -1) const {
    return collect([&](mrta_task* buf, std::size_t cap) {
      return host_->running(turn_, robot_id < 0 ? robot() : robot_id, buf, cap);
    });
  }
  // Undecided tasks in queue order: the robot's queue, or the area pool.
  [[nodiscard]] std::vector<mrta_task> pending() const {
    return collect(
        [&](mrta_task* buf, std::size_t cap) { return host_->pending(turn_, buf, cap); });
  }
  // The same into a buffer the allocator keeps from turn to turn: once it
  // has grown, a turn allocates nothing (docs/performance.md). The span
  // views the buffer: valid until the buffer is next filled or changed.
  std::span<const mrta_task> pending(std::vector<mrta_task>& buffer) const {
    return collect_into(
        buffer, [&](mrta_task* buf, std::size_t cap) { return host_->pending(turn_, buf, cap); });
  }
  std::span<const mrta_task> running(std::vector<mrta_task>& buffer, int robot_id = -1) const {
    return collect_into(buffer, [&](mrta_task* buf, std::size_t cap) {
      return host_->running(turn_, robot_id < 0 ? robot() : robot_id, buf, cap);
    });
  }
  // CPU and memory of a robot's running tasks per priority (index 0 =
  // priority 1), summed in start order: the bid function's active load
  // (model 6.2) without listing the tasks. An older host without the
  // service gets the same sums from `running()`.
  struct RunningLoad {
    std::array<double, 3> cpu{};
    std::array<double, 3> mem{};
  };
  [[nodiscard]] RunningLoad running_load(int robot_id = -1) const {
    RunningLoad load;
    running_load(load, robot_id);
    return load;
  }
  // The same written into a load the allocator keeps (see state(out)):
  // all zeros when the host refuses, and the host's status returned (an
  // older host's refusal shows as no running tasks, as in running()).
  mrta_status running_load(RunningLoad& load, int robot_id = -1) const {
    const int robot_of_turn = robot_id < 0 ? robot() : robot_id;
    if (host_->struct_size >= offsetof(mrta_host, running_load) + sizeof(void*)) {
      const mrta_status status =
          host_->running_load(turn_, robot_of_turn, load.cpu.data(), load.mem.data());
      if (status != MRTA_OK) {
        load = RunningLoad{};
      }
      return status;
    }
    load = RunningLoad{};
    for (const mrta_task& task : running(robot_of_turn)) {
      if (task.priority < 1 || task.priority > 3) {
        throw std::invalid_argument("running_load: task priority " + std::to_string(task.priority) +
                                    " is not 1, 2 or 3");
      }
      const auto i = static_cast<std::size_t>(task.priority - 1);
      load.cpu[i] += task.cpu;
      load.mem[i] += task.mem;
    }
    return MRTA_OK;
  }
  [[nodiscard]] std::vector<int> area_robots() const {
    std::vector<int> ids(16);
    for (;;) {
      const std::size_t count = host_->area_robots(turn_, ids.data(), ids.size());
      if (count <= ids.size()) {
        ids.resize(count);
        return ids;
      }
      ids.resize(count);
    }
  }
  // The same into a buffer the allocator keeps (as pending(buffer)): a
  // coordinator reads its area's robots every turn without allocating.
  std::span<const int> area_robots(std::vector<int>& buffer) const {
    return collect_into(
        buffer, [&](int* buf, std::size_t cap) { return host_->area_robots(turn_, buf, cap); });
  }

  // Free CPU and memory: capacity minus running minus reserved (model 10).
  [[nodiscard]] static double free_cpu(const mrta_robot_state& s) {
    return s.cpu_capacity - s.cpu_running - s.cpu_reserved;
  }
  [[nodiscard]] static double free_mem(const mrta_robot_state& s) {
    return s.mem_capacity - s.mem_running - s.mem_reserved;
  }
  // The model's fit test (section 2): used + need <= capacity, on both.
  [[nodiscard]] static bool fits(const mrta_robot_state& s, const mrta_task& task) {
    return s.cpu_running + s.cpu_reserved + task.cpu <= s.cpu_capacity &&
           s.mem_running + s.mem_reserved + task.mem <= s.mem_capacity;
  }
  // The whole fit test on the host's numbers: CPU and memory as above, and
  // for a task with GPU needs the GPU too (a gpu_only task does not fit a
  // robot without room on a GPU). The static fits() above is the CPU and
  // memory part only.
  [[nodiscard]] bool fits(const mrta_task& task, int robot_id = -1) const {
    return fits(state(robot_id), task) && gpu_allows(task, robot_id);
  }

  // ---- GPU (docs/model.md, "Heterogeneous processors") -----------------
  // Whether the host marked the task as having GPU needs (MRTA_TASK_GPU;
  // never from an older host, nor in a scenario without GPUs).
  [[nodiscard]] static bool has_gpu_needs(const mrta_task& task) {
    return (static_cast<std::uint32_t>(task.reserved_) & MRTA_TASK_GPU) != 0;
  }
  // Whether the host has the GPU services (appended after running_load).
  [[nodiscard]] bool has_gpu_services() const {
    return host_->struct_size >= offsetof(mrta_host, task_gpu) + sizeof(void*);
  }
  // The robot's GPU (capacity 0: none). An older host's robots have none.
  [[nodiscard]] mrta_robot_gpu gpu_state(int robot_id = -1) const {
    mrta_robot_gpu out{};
    out.struct_size = sizeof(mrta_robot_gpu);
    if (has_gpu_services()) {
      host_->robot_gpu_state(turn_, robot_id < 0 ? robot() : robot_id, &out);
    }
    return out;
  }
  // The task's GPU needs (flags 0, speed-up 1: none; so too from an older host).
  [[nodiscard]] mrta_task_gpu task_gpu(const mrta_task& task) const {
    mrta_task_gpu out{};
    out.struct_size = sizeof(mrta_task_gpu);
    out.speedup = 1;
    if (has_gpu_needs(task) && has_gpu_services()) {
      host_->task_gpu(turn_, task.id, &out);
    }
    return out;
  }
  // Where the host would run the task: on the GPU when it fits there (GPU
  // share and GPU memory, running + reserved + need <= capacity), else on
  // the CPU, or nowhere for a gpu_only task. CPU and memory are not looked
  // at (fits() does).
  enum class Device { cpu, gpu, none };
  [[nodiscard]] static Device device(const mrta_robot_gpu& gpu, const mrta_task_gpu& need) {
    if ((need.flags & MRTA_GPU_CAPABLE) == 0) {
      return Device::cpu;
    }
    if (gpu.capacity > 0 && gpu.running + gpu.reserved + need.gpu <= gpu.capacity &&
        gpu.mem_running + gpu.mem_reserved + need.mem <= gpu.mem_capacity) {
      return Device::gpu;
    }
    return (need.flags & MRTA_GPU_ONLY) != 0 ? Device::none : Device::cpu;
  }
  [[nodiscard]] Device device(const mrta_task& task, int robot_id = -1) const {
    if (!has_gpu_needs(task)) {
      return Device::cpu;  // no host call for a task without GPU needs
    }
    return device(gpu_state(robot_id), task_gpu(task));
  }
  // The GPU part of the fit test: true for a task without GPU needs.
  [[nodiscard]] bool gpu_allows(const mrta_task& task, int robot_id = -1) const {
    return device(task, robot_id) != Device::none;
  }
  // The task's execution time on that device.
  [[nodiscard]] static int execution_time_on(const mrta_task& task, const mrta_task_gpu& need,
                                             Device where) {
    return where == Device::gpu ? need.gpu_time : task.execution_time;
  }

  mrta_status run(const mrta_task& task, bool preempt = false) {
    return host_->run(turn_, task.id, preempt ? MRTA_PREEMPT : 0u);
  }
  mrta_status postpone(const mrta_task& task) { return host_->postpone(turn_, task.id); }
  // Broadcast to the robots in range; their answers (empty when none).
  std::vector<mrta_answer> offer(const mrta_task& task) {
    std::vector<mrta_answer> answers;
    answers.resize(offer(task, answers).size());
    return answers;
  }
  // The same into a buffer the allocator keeps from offer to offer: once it
  // has grown, an offer allocates nothing (docs/performance.md). The span
  // views the buffer: valid until the buffer is next filled or changed.
  std::span<const mrta_answer> offer(const mrta_task& task, std::vector<mrta_answer>& buffer) {
    // A host that cannot repeat the answers (before offer_answers) gives
    // only as many as the first buffer holds: 64, as this wrapper always
    // asked of it, whatever the buffer has grown to.
    const bool repeats = host_->struct_size >= offsetof(mrta_host, offer_answers) + sizeof(void*);
    const std::size_t first = repeats ? std::max<std::size_t>(buffer.size(), 16) : 64;
    if (buffer.size() < first) {
      buffer.resize(first);
    }
    const std::int64_t count = host_->offer(turn_, task.id, buffer.data(), first);
    if (count < 0) {
      last_status_ = static_cast<mrta_status>(count);
      return {};
    }
    last_status_ = MRTA_OK;
    auto n = static_cast<std::size_t>(count);
    if (n > first) {
      // More robots answered than the buffer held: read them all.
      if (!repeats) {
        return {buffer.data(), first};
      }
      buffer.resize(n);
      n = std::min(n, host_->offer_answers(turn_, buffer.data(), buffer.size()));
    }
    return {buffer.data(), n};
  }
  [[nodiscard]] mrta_status last_offer_status() const { return last_status_; }
  mrta_status award(const mrta_task& task, int receiver, bool preempt = false) {
    return host_->award(turn_, task.id, receiver, preempt ? MRTA_PREEMPT : 0u);
  }
  mrta_status assign(const mrta_task& task, int robot_id, bool preempt = false) {
    return host_->assign(turn_, task.id, robot_id, preempt ? MRTA_PREEMPT : 0u);
  }
  mrta_status enqueue(const mrta_task& task, int robot_id) {
    return host_->enqueue(turn_, task.id, robot_id);
  }
  // CPU + memory that preempting for `task` on `robot_id` would free, or a
  // negative value when eviction cannot make it fit.
  [[nodiscard]] double eviction_cost(const mrta_task& task, int robot_id) const {
    double freed = 0.0;
    return host_->eviction_cost(turn_, task.id, robot_id, &freed) != 0 ? freed : -1.0;
  }

  [[nodiscard]] std::uint64_t random_u64() const { return host_->random_u64(turn_); }
  [[nodiscard]] double random_unit() const { return host_->random_unit(turn_); }
  // Uniform integer in [0, n), n > 0, from the allocator's stream.
  [[nodiscard]] std::size_t random_below(std::size_t n) const {
    // The modulo bias is below n / 2^64: negligible for the small n used here.
    return static_cast<std::size_t>(random_u64() % n);
  }

 private:
  template <class Fill>
  static std::vector<mrta_task> collect(Fill fill) {
    std::vector<mrta_task> tasks(32);
    for (;;) {
      const std::size_t count = fill(tasks.data(), tasks.size());
      if (count <= tasks.size()) {
        tasks.resize(count);
        return tasks;
      }
      tasks.resize(count);
    }
  }

  // Keeps the buffer's size at its high-water mark, so that refilling it
  // neither allocates nor clears; the span says how much is this call's.
  template <class T, class Fill>
  static std::span<const T> collect_into(std::vector<T>& buffer, Fill fill) {
    if (buffer.size() < 32) {
      buffer.resize(32);
    }
    std::size_t count = fill(buffer.data(), buffer.size());
    if (count > buffer.size()) {
      buffer.resize(count);
      count = fill(buffer.data(), buffer.size());
    }
    return {buffer.data(), std::min(count, buffer.size())};
  }

  const mrta_host* host_;
  mrta_turn* turn_;
  mutable int robot_ = -1;  // robot(), once asked
  mrta_status last_status_ = MRTA_OK;
};

namespace detail {

template <class T>
struct Instance {
  const mrta_host* host;
  std::unique_ptr<T> impl;
  std::string error;
  // Set when a void hook (on_event / end_cycle, called by a host that
  // predates their checked variants) failed: it cannot return the error,
  // so the next call that returns a status reports it.
  bool deferred = false;
};

template <class T>
constexpr std::size_t param_count() {
  if constexpr (requires { T::params; }) {
    return std::size(T::params);
  } else {
    return 0;
  }
}

// Whether T declares `static constexpr mrta::Parameter params[]`.
template <class T>
constexpr bool has_rich_params() {
  if constexpr (requires { T::params[0]; }) {
    return std::is_same_v<std::remove_cvref_t<decltype(T::params[0])>, Parameter>;
  } else {
    return false;
  }
}

// The C arrays of a `mrta::Parameter params[]` declaration.
template <class T>
struct ParamArrays {
  static constexpr std::size_t n = std::size(T::params);
  static constexpr std::array<mrta_param_spec, n> specs = [] {
    std::array<mrta_param_spec, n> out{};
    for (std::size_t i = 0; i < n; ++i) {
      out[i] = T::params[i].spec;
    }
    return out;
  }();
  static constexpr std::array<mrta_param_limits, n> limits = [] {
    std::array<mrta_param_limits, n> out{};
    for (std::size_t i = 0; i < n; ++i) {
      out[i] = T::params[i].limits;
    }
    return out;
  }();
};

template <class T>
constexpr const mrta_param_spec* param_table() {
  if constexpr (has_rich_params<T>()) {
    return ParamArrays<T>::specs.data();
  } else if constexpr (requires { T::params; }) {
    return T::params;
  } else {
    return nullptr;
  }
}

template <class T>
constexpr const mrta_param_limits* param_limits_table() {
  if constexpr (has_rich_params<T>()) {
    return ParamArrays<T>::limits.data();
  } else if constexpr (requires { T::param_limits; }) {
    static_assert(std::size(T::param_limits) == param_count<T>(),
                  "param_limits[] must have one entry per entry of params[]");
    return T::param_limits;
  } else {
    return nullptr;
  }
}

// Runs body; turns any exception into MRTA_ERROR with its message.
template <class T, class Body>
mrta_status guarded(void* self, Body body) noexcept {
  auto* instance = static_cast<Instance<T>*>(self);
  if (instance->deferred) {
    return MRTA_ERROR;
  }
  try {
    body(*instance->impl, instance->host);
    return MRTA_OK;
  } catch (const std::exception& error) {
    instance->error = error.what();
  } catch (...) {
    instance->error = "unknown exception";
  }
  return MRTA_ERROR;
}

// The same for the void hooks: a failure is reported by the next call.
template <class T, class Body>
void guarded_void(void* self, Body body) noexcept {
  if (guarded<T>(self, body) != MRTA_OK) {
    static_cast<Instance<T>*>(self)->deferred = true;
  }
}

// Whether T has a member called NAME at all, whatever its kind, signature,
// overloads or access: in a class deriving from T and from one holding an
// `int NAME`, the name is ambiguous exactly when T declares (or inherits) it
// too. A final T cannot be derived from; then only a unique, accessible
// member is seen.
#define MRTA_DETAIL_MEMBER_PROBE(NAME)           \
  struct NAME##_probe_base {                     \
    int NAME;                                    \
  };                                             \
  template <class T>                             \
  struct NAME##_probe : T, NAME##_probe_base {}; \
  template <class T>                             \
  constexpr bool has_member_##NAME() {           \
    if constexpr (std::is_final_v<T>) {          \
      return requires {                          \
        &T::NAME;                                \
      };                                         \
    } else {                                     \
      return !requires {                         \
        &NAME##_probe<T>::NAME;                  \
      };                                         \
    }                                            \
  }
MRTA_DETAIL_MEMBER_PROBE(robot_turn)
MRTA_DETAIL_MEMBER_PROBE(answer)
MRTA_DETAIL_MEMBER_PROBE(coordinator_turn)
MRTA_DETAIL_MEMBER_PROBE(on_event)
MRTA_DETAIL_MEMBER_PROBE(end_cycle)
MRTA_DETAIL_MEMBER_PROBE(save_state)
MRTA_DETAIL_MEMBER_PROBE(load_state)
#undef MRTA_DETAIL_MEMBER_PROBE

// The signatures the layer accepts: what the table's functions call. Each
// capability is registered exactly when its test holds.
template <class T>
concept accepts_robot_turn = requires(T& t, Turn& turn) {
  t.robot_turn(turn);
};
template <class T>
concept accepts_answer = requires(T& t, const Turn& turn, const mrta_task& task, int from) {
  { t.answer(turn, task, from) } -> std::same_as<mrta_answer>;
};
template <class T>
concept accepts_coordinator_turn = requires(T& t, Turn& turn) {
  t.coordinator_turn(turn);
};
template <class T>
concept accepts_on_event = requires(T& t, const mrta_event& event) {
  t.on_event(event);
};
template <class T>
concept accepts_end_cycle = requires(T& t, std::int64_t time) {
  t.end_cycle(time);
};
template <class T>
concept accepts_save_state = requires(T& t, const std::string& path) {
  t.save_state(path);
};
template <class T>
concept accepts_load_state = requires(T& t, const std::string& path) {
  t.load_state(path);
};

// A member named like a capability but not accepted would silently leave the
// capability out (every offer unanswered, every event lost): refuse it here.
template <class T>
constexpr bool check_capabilities() {
  static_assert(accepts_robot_turn<T>,
                "mrta: the allocator class needs a public member "
                "`void robot_turn(mrta::Turn& turn)`");
  static_assert(accepts_answer<T> || !has_member_answer<T>(),
                "mrta: a member named `answer` must be public with the signature "
                "`mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int from)`; "
                "otherwise the allocator would never answer an offer");
  static_assert(accepts_coordinator_turn<T> || !has_member_coordinator_turn<T>(),
                "mrta: a member named `coordinator_turn` must be public with the signature "
                "`void coordinator_turn(mrta::Turn& turn)`");
  static_assert(accepts_on_event<T> || !has_member_on_event<T>(),
                "mrta: a member named `on_event` must be public with the signature "
                "`void on_event(const mrta_event& event)`");
  static_assert(accepts_end_cycle<T> || !has_member_end_cycle<T>(),
                "mrta: a member named `end_cycle` must be public with the signature "
                "`void end_cycle(std::int64_t time)`");
  static_assert(accepts_save_state<T> || !has_member_save_state<T>(),
                "mrta: a member named `save_state` must be public with the signature "
                "`void save_state(const std::string& path)`");
  static_assert(accepts_load_state<T> || !has_member_load_state<T>(),
                "mrta: a member named `load_state` must be public with the signature "
                "`void load_state(const std::string& path)`");
  return true;
}

template <class T>
void* create(const mrta_host* host, const mrta_params* params, const mrta_run_info* info, char* err,
             std::size_t cap) noexcept {
  try {
    auto instance = std::make_unique<Instance<T>>();
    instance->host = host;
    instance->impl = std::make_unique<T>(Config(host, params, info));
    return instance.release();
  } catch (const std::exception& error) {
    if (err != nullptr && cap > 0) {
      std::strncpy(err, error.what(), cap - 1);
      err[cap - 1] = '\0';
    }
  } catch (...) {
    if (err != nullptr && cap > 0) {
      std::strncpy(err, "unknown exception", cap - 1);
      err[cap - 1] = '\0';
    }
  }
  return nullptr;
}

template <class T>
constexpr mrta_policy make_table() {
  static_assert(check_capabilities<T>());
  mrta_policy table{};
  table.abi_version = MRTA_ABI_VERSION;
  table.struct_size = sizeof(mrta_policy);
  table.name = T::info.name;
  table.description = T::info.description;
  table.version = T::info.version;
  table.params = param_table<T>();
  table.n_params = param_count<T>();
  table.param_limits = param_limits_table<T>();
  table.create = &create<T>;
  table.destroy = [](void* self) noexcept { delete static_cast<Instance<T>*>(self); };
  table.last_error = [](void* self) noexcept {
    return static_cast<Instance<T>*>(self)->error.c_str();
  };
  if constexpr (accepts_robot_turn<T>) {  // else the static_assert above says why
    table.robot_turn = [](void* self, mrta_turn* turn) noexcept {
      return guarded<T>(self, [turn](T& impl, const mrta_host* host) {
        Turn wrapped(host, turn);
        impl.robot_turn(wrapped);
      });
    };
  }
  if constexpr (accepts_answer<T>) {
    table.answer = [](void* self, const mrta_turn* turn, const mrta_task* task, std::int32_t from,
                      mrta_answer* out) noexcept {
      return guarded<T>(self, [=](T& impl, const mrta_host* host) {
        const Turn wrapped(host, const_cast<mrta_turn*>(turn));
        *out = impl.answer(wrapped, *task, from);
      });
    };
  }
  if constexpr (accepts_coordinator_turn<T>) {
    table.coordinator_turn = [](void* self, mrta_turn* turn) noexcept {
      return guarded<T>(self, [turn](T& impl, const mrta_host* host) {
        Turn wrapped(host, turn);
        impl.coordinator_turn(wrapped);
      });
    };
  }
  // Both forms of the event hooks: the checked ones for this host, the void
  // ones for a host that predates them.
  if constexpr (accepts_on_event<T>) {
    table.on_event = [](void* self, const mrta_event* event) noexcept {
      guarded_void<T>(self, [event](T& impl, const mrta_host*) { impl.on_event(*event); });
    };
    table.on_event_checked = [](void* self, const mrta_event* event) noexcept {
      return guarded<T>(self, [event](T& impl, const mrta_host*) { impl.on_event(*event); });
    };
  }
  if constexpr (accepts_end_cycle<T>) {
    table.end_cycle = [](void* self, std::int64_t time) noexcept {
      guarded_void<T>(self, [time](T& impl, const mrta_host*) { impl.end_cycle(time); });
    };
    table.end_cycle_checked = [](void* self, std::int64_t time) noexcept {
      return guarded<T>(self, [time](T& impl, const mrta_host*) { impl.end_cycle(time); });
    };
  }
  if constexpr (accepts_save_state<T>) {
    table.save_state = [](void* self, const char* path) noexcept {
      return guarded<T>(self, [path](T& impl, const mrta_host*) { impl.save_state(path); });
    };
  }
  if constexpr (accepts_load_state<T>) {
    table.load_state = [](void* self, const char* path) noexcept {
      return guarded<T>(self, [path](T& impl, const mrta_host*) { impl.load_state(path); });
    };
  }
  return table;
}

}  // namespace detail
}  // namespace mrta

#if defined(_WIN32)
#define MRTA_EXPORT __declspec(dllexport)
#else
#define MRTA_EXPORT __attribute__((visibility("default")))
#endif

// Exports the single entry point of the plugin for Class.
#define MRTA_REGISTER_ALLOCATOR(Class)                                    \
  extern "C" MRTA_EXPORT const mrta_policy* mrta_policy_entry(void) {     \
    static const mrta_policy table = ::mrta::detail::make_table<Class>(); \
    return &table;                                                        \
  }

#endif  // MRTA_POLICY_HPP
