// mrtasim._core._Environment: the C++ half of mrtasim.env.parallel_env.
//
// Steps (docs/python.md, "How a cycle maps to steps"). The model's decide
// phase is sequential (model 1: robots decide one after another; each
// robot's queue in order; an offer's answers one robot after another), so
// every step has exactly one acting agent with a decision: a task of its
// own queue (observation[8] = 0), or an offer it answers (observation[8] = 1, `run`
// accepts). The others observe zeros with an all-zero mask, and their
// actions are ignored. The dqn plugin's decisions come in the same order,
// with the same features, masks, rewards and acceptor draw.
#include "environment.hpp"

#include <mrta/mrtasim.hpp>
#include <mrta/policy.hpp>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <array>
#include <boost/context/fiber.hpp>
#include <boost/context/fixedsize_stack.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dqn_features.hpp"
#include "nn/random.hpp"
#include "summary_dict.hpp"

namespace py = pybind11;
namespace context = boost::context;

namespace mrtasim_python {
namespace {

using mrta::dqn::kPostpone;
using mrta::dqn::kRun;
using mrta::dqn::kTransfer;

// An action given to step() that is none of run, transfer or postpone.
constexpr int kNoAction = mrta::dqn::kActions;

// The engine's stack on the fiber: the experiment, the cycle driver and the
// host services, never the interpreter.
constexpr std::size_t kFiberStack = std::size_t{1} << 20;

struct Decision {
  int robot = -1;
  bool offered = false;
  mrta::dqn::State state{};
  std::array<std::int8_t, 3> mask{};
  std::uint64_t task = 0;
  std::int64_t cycle = 0;
};

class Environment {
 public:
  Environment(mrta::Scenario scenario, std::string name, mrta::dqn::Rewards rewards,
              std::int64_t max_steps);
  ~Environment() { close(); }
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

  py::tuple reset(const std::optional<std::uint64_t>& seed);
  py::tuple step(const py::dict& actions);
  void close();

  [[nodiscard]] int agents() const { return n_robots_; }
  [[nodiscard]] const std::vector<std::string>& agent_names() const { return names_; }
  [[nodiscard]] bool done() const { return done_; }
  [[nodiscard]] const py::str& acting_agent() const {
    return keys_.at(static_cast<std::size_t>(decision_.robot));
  }
  [[nodiscard]] std::int64_t steps() const { return steps_; }
  [[nodiscard]] std::int64_t invalid_actions() const { return invalid_; }
  [[nodiscard]] py::object summary() const;

  // ---- Called by the allocator, on the fiber ----
  // Suspends the run until step() brings the action; -1 when the episode
  // is being abandoned (reset or close).
  int decide(const Decision& decision);
  void reward(int robot, double value) { rewards_.at(static_cast<std::size_t>(robot)) += value; }
  const mrta::dqn::Rewards& reward_rules() const { return rules_; }
  const mrta::dqn::RunFacts& facts() const { return facts_; }
  void count_invalid() { ++invalid_; }
  [[nodiscard]] bool abandoning() const { return abandoning_; }

 private:
  void start_episode(std::uint64_t seed);
  void run_episode();
  void resume();
  void switch_to_run();
  void abandon();
  py::dict observations();
  py::dict infos();

  mrta::Scenario scenario_;
  std::string name_;
  mrta::dqn::Rewards rules_;
  mrta::dqn::RunFacts facts_;
  std::int64_t max_steps_;
  int n_robots_;
  std::vector<std::string> names_;
  std::vector<py::str> keys_;
  mrta::PluginRegistry registry_;
  mrta_policy table_{};

  std::uint64_t base_seed_;
  std::size_t episode_ = 0;
  context::fiber run_;   // the episode's run, while suspended
  context::fiber back_;  // step()'s side, while the run goes on
  bool started_ = false;
  bool waiting_ = false;  // the run waits for the action of `decision_`
  bool finished_ = false;
  bool abandoning_ = false;
  bool done_ = true;
  Decision decision_;
  int action_ = kPostpone;
  std::vector<double> rewards_;
  std::int64_t steps_ = 0;
  std::int64_t invalid_ = 0;
  std::optional<mrta::ExperimentResult> result_;
  std::string failure_;
  mrta::CancellationToken cancel_;
  py::array idle_observation_;
  py::array idle_mask_;
  // What every step's dicts are made of, made once (building them took
  // about half of a step's time): interned keys, whose hashes are computed
  // once, and the per-agent dicts that are copied (PyDict_Copy clones the
  // table at once; every step still returns dicts of its own).
  py::str observation_key_, action_mask_key_, acting_key_, offered_key_, cycle_key_, task_key_;
  py::dict zero_rewards_;  // {agent: 0.0}
  py::dict all_false_;     // {agent: False}
};

py::str interned(const char* text) {
  return py::reinterpret_steal<py::str>(PyUnicode_InternFromString(text));
}

py::dict copy_of(const py::dict& dict) {
  PyObject* copy = PyDict_Copy(dict.ptr());
  if (copy == nullptr) {
    throw py::error_already_set();
  }
  return py::reinterpret_steal<py::dict>(copy);
}

void put(const py::dict& dict, const py::handle& key, const py::handle& value) {
  if (PyDict_SetItem(dict.ptr(), key.ptr(), value.ptr()) != 0) {
    throw py::error_already_set();
  }
}

// ---- The in-process allocator whose decisions are the steps ----

struct Bridge {
  Environment* env = nullptr;
  const mrta_host* host = nullptr;
  std::string error;
};

const char* const kAbandoned = "the episode was abandoned (reset or close)";

Environment* environment_of(const mrta_host* host, const mrta_params* params) {
  return static_cast<Environment*>(host->create_context(params));
}

void* bridge_create(const mrta_host* host, const mrta_params* params, const mrta_run_info* /*info*/,
                    char* err, std::size_t cap) {
  if (host->struct_size < offsetof(mrta_host, create_context) + sizeof(void*)) {
    std::snprintf(err, cap, "the environment needs a host with create_context");
    return nullptr;
  }
  auto* bridge = new Bridge();
  bridge->env = environment_of(host, params);
  bridge->host = host;
  return bridge;
}

void bridge_destroy(void* self) {
  delete static_cast<Bridge*>(self);
}

const char* bridge_last_error(void* self) {
  return static_cast<Bridge*>(self)->error.c_str();
}

// The one action of a decision: an invalid one (its mask bit 0) is counted
// and postpones, as model 6.5's policy never chooses it.
int chosen_action(Environment& env, const Decision& d, int action) {
  if (action < 0 || action > 2 || d.mask[static_cast<std::size_t>(action)] == 0) {
    env.count_invalid();
    return kPostpone;
  }
  return action;
}

// One decision of the turn's robot on `task`, as the dqn plugin makes it
// (plugins/dqn/dqn.cpp): its state (`remaining` tasks after it, or the
// receiver's whole queue for an offer), its valid actions, and the action
// step() brings, an invalid one counted and made a postponement. Nullopt
// when the episode is abandoned.
std::optional<int> ask(Environment& env, const mrta::Turn& turn, const mrta_robot_state& state,
                       const mrta_task& task, int remaining, bool offered) {
  const std::int64_t now = turn.now();
  Decision d;
  d.robot = turn.robot();
  d.offered = offered;
  d.state = mrta::dqn::make_state(state, task, env.facts(), now, remaining, offered);
  d.mask = {static_cast<std::int8_t>(mrta::Turn::fits(state, task) ? 1 : 0),
            static_cast<std::int8_t>(mrta::dqn::may_transfer(task, now, env.facts()) ? 1 : 0), 1};
  d.task = task.id;
  d.cycle = now;
  const int given = env.decide(d);
  if (given < 0) {
    return std::nullopt;
  }
  return chosen_action(env, d, given);
}

// The dqn plugin's transfer (plugins/dqn/dqn.cpp): offer, draw one acceptor
// uniformly from the allocator's stream, award; none: postpone. True when
// the task found a receiver; nullopt when the episode is abandoned.
std::optional<bool> transfer(mrta::Turn& turn, const mrta_task& task, Environment& env) {
  const std::vector<mrta_answer> answers = turn.offer(task);
  if (env.abandoning()) {
    return std::nullopt;
  }
  if (turn.last_offer_status() != MRTA_OK) {
    throw std::logic_error("the host refused the offer of task " + std::to_string(task.id));
  }
  std::vector<int> acceptors;
  for (const mrta_answer& a : answers) {
    if (a.kind == MRTA_ANSWER_ACCEPT) {
      acceptors.push_back(a.robot);
    }
  }
  if (!acceptors.empty()) {
    auto stream = [&turn] { return turn.random_u64(); };
    const auto k = mrta::nn::uniform_below(stream, acceptors.size());
    if (turn.award(task, acceptors[static_cast<std::size_t>(k)]) != MRTA_OK) {
      throw std::logic_error("the host refused the award of task " + std::to_string(task.id));
    }
    return true;
  }
  if (turn.postpone(task) != MRTA_OK) {
    throw std::logic_error("the host refused to postpone task " + std::to_string(task.id));
  }
  return false;
}

mrta_status bridge_robot_turn(void* self, mrta_turn* handle) {
  auto& bridge = *static_cast<Bridge*>(self);
  Environment& env = *bridge.env;
  try {
    mrta::Turn turn(bridge.host, handle);
    // Transfers and runs never add to the queue: the list is stable.
    const std::vector<mrta_task> tasks = turn.pending();
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const mrta_task& task = tasks[i];
      const std::optional<int> decided =
          ask(env, turn, turn.state(), task, static_cast<int>(tasks.size() - 1 - i), false);
      if (!decided) {
        bridge.error = kAbandoned;
        return MRTA_ERROR;
      }
      const int action = *decided;
      const mrta::dqn::Rewards& rules = env.reward_rules();
      double reward = 0.0;
      if (action == kRun) {
        if (turn.run(task) != MRTA_OK) {
          throw std::logic_error("the host refused to run task " + std::to_string(task.id));
        }
        reward = rules.performed(task);
      } else if (action == kTransfer) {
        const std::optional<bool> moved = transfer(turn, task, env);
        if (!moved) {
          bridge.error = kAbandoned;
          return MRTA_ERROR;
        }
        reward = *moved ? rules.performed(task) : rules.otherwise(task, true);
      } else {
        if (turn.postpone(task) != MRTA_OK) {
          throw std::logic_error("the host refused to postpone task " + std::to_string(task.id));
        }
        reward = rules.otherwise(task, false);
      }
      env.reward(turn.robot(), reward);
    }
    return MRTA_OK;
  } catch (const std::exception& error) {
    bridge.error = error.what();
    return MRTA_ERROR;
  }
}

// Another robot's offer: the answering robot's decision, observation[8] = 1;
// `run` accepts, anything else declines (model 6.5, as the dqn plugin).
mrta_status bridge_answer(void* self, const mrta_turn* handle, const mrta_task* task,
                          std::int32_t /*from*/, mrta_answer* out) {
  auto& bridge = *static_cast<Bridge*>(self);
  Environment& env = *bridge.env;
  try {
    const mrta::Turn turn(bridge.host, const_cast<mrta_turn*>(handle));
    const mrta_robot_state state = turn.state();
    const std::optional<int> decided = ask(env, turn, state, *task, state.queued, true);
    if (!decided) {
      bridge.error = kAbandoned;
      return MRTA_ERROR;
    }
    const int action = *decided;
    const mrta::dqn::Rewards& rules = env.reward_rules();
    env.reward(turn.robot(), action == kRun ? rules.performed(*task)
                                            : rules.otherwise(*task, action == kTransfer));
    mrta_answer answer{};
    answer.kind = action == kRun ? MRTA_ANSWER_ACCEPT : MRTA_ANSWER_DECLINE;
    *out = answer;
    return MRTA_OK;
  } catch (const std::exception& error) {
    bridge.error = error.what();
    return MRTA_ERROR;
  }
}

// ---- The environment ----

Environment::Environment(mrta::Scenario scenario, std::string name, mrta::dqn::Rewards rewards,
                         std::int64_t max_steps)
    : scenario_(std::move(scenario)),
      name_(std::move(name)),
      rules_(rewards),
      max_steps_(max_steps),
      n_robots_(static_cast<int>(scenario_.robots.size())),
      base_seed_(scenario_.seed),
      observation_key_(interned("observation")),
      action_mask_key_(interned("action_mask")),
      acting_key_(interned("acting")),
      offered_key_(interned("offered")),
      cycle_key_(interned("cycle")),
      task_key_(interned("task")) {
  if (name_.empty()) {
    throw py::value_error("the environment's allocator name must not be empty");
  }
  facts_.n_areas = scenario_.n_areas;
  facts_.laxity = scenario_.laxity;
  facts_.transfer_at_deadline = scenario_.transfer_at_deadline;
  rules_.laxity = facts_.laxity;
  for (int r = 0; r < n_robots_; ++r) {
    names_.push_back("robot_" + std::to_string(r));
    keys_.emplace_back(names_.back());
  }
  rewards_.assign(static_cast<std::size_t>(n_robots_), 0.0);
  // The idle agents' arrays are shared by every step: read-only views of
  // read-only arrays, so that NumPy refuses to make them writeable again.
  const auto read_only_zeros = [](py::array base) {
    std::memset(base.mutable_data(), 0, static_cast<std::size_t>(base.nbytes()));
    py::detail::array_proxy(base.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    py::array view = base.attr("view")();
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return view;
  };
  idle_observation_ = read_only_zeros(py::array_t<float>(mrta::dqn::kStateSize));
  idle_mask_ = read_only_zeros(py::array_t<std::int8_t>(mrta::dqn::kActions));
  const py::float_ zero(0.0);
  for (const py::str& key : keys_) {
    put(zero_rewards_, key, zero);
    put(all_false_, key, py::bool_(false));
  }
  table_.abi_version = MRTA_ABI_VERSION;
  table_.struct_size = sizeof(mrta_policy);
  table_.name = name_.c_str();
  table_.description = "the decisions of mrtasim.env.parallel_env";
  table_.version = "1";
  table_.create = bridge_create;
  table_.destroy = bridge_destroy;
  table_.last_error = bridge_last_error;
  table_.robot_turn = bridge_robot_turn;
  table_.answer = bridge_answer;
  // The context is this object, which outlives every episode's run.
  registry_.add(table_, std::shared_ptr<void>(this, [](void*) {}));
  // The scenario runs this allocator alone, once per episode.
  mrta::AllocatorSpec spec;
  spec.name = name_;
  spec.plugin = name_;
  scenario_.allocators = {spec};
  scenario_.unlisted_allocators.clear();
  scenario_.replications = 1;
}

int Environment::decide(const Decision& decision) {
  if (abandoning_) {
    return -1;
  }
  decision_ = decision;
  waiting_ = true;
  // Another environment's run may use this thread while this one waits.
  const mrta::HostCallState call = mrta::HostCallState::current();
  back_ = std::move(back_).resume();  // to step(); back here with the action
  call.make_current();
  waiting_ = false;
  return abandoning_ ? -1 : action_;
}

void Environment::run_episode() {
  try {
    mrta::ExperimentOptions options;
    options.jobs = 1;
    options.contain_failures = false;
    const mrta::Experiment experiment(scenario_, registry_, options);
    mrta::RunSettings settings;
    settings.timing = false;
    settings.cancel = cancel_;
    result_ = experiment.run(settings);
    if (!result_->failures.empty() && !abandoning_) {
      failure_ = result_->failures.front().message;
    }
  } catch (const std::exception& error) {
    if (!abandoning_) {
      failure_ = error.what();
    }
  }
  finished_ = true;
}

void Environment::start_episode(std::uint64_t seed) {
  abandon();
  scenario_.seed = seed;
  cancel_ = mrta::CancellationToken();
  result_.reset();
  failure_.clear();
  finished_ = false;
  abandoning_ = false;
  started_ = true;
  done_ = false;
  steps_ = 0;
  invalid_ = 0;
  std::fill(rewards_.begin(), rewards_.end(), 0.0);
  run_ = context::fiber(std::allocator_arg, context::fixedsize_stack(kFiberStack),
                        [this](context::fiber&& back) {
                          back_ = std::move(back);
                          run_episode();
                          return std::move(back_);
                        });
  resume();
}

// Runs the episode until its next decision, or its end.
void Environment::resume() {
  switch_to_run();
  if (finished_) {
    done_ = true;
    if (!failure_.empty()) {
      throw std::runtime_error("the episode's run failed: " + failure_);
    }
  }
}

// Ends a suspended run: every decision it still asks for is refused, so the
// run stops with the allocator's error, and its fiber returns.
void Environment::abandon() {
  if (!started_ || finished_) {
    return;
  }
  abandoning_ = true;
  cancel_.cancel();
  while (!finished_ && run_) {
    switch_to_run();
  }
  done_ = true;
}

// The run's host calls find their simulation in a thread-local state that a
// suspended run leaves set: the caller's own (a Python allocator's run that
// steps an environment, on this thread) is taken before and put back after.
void Environment::switch_to_run() {
  const mrta::HostCallState call = mrta::HostCallState::current();
  run_ = std::move(run_).resume();
  call.make_current();
}

void Environment::close() {
  abandon();
}

py::tuple Environment::reset(const std::optional<std::uint64_t>& seed) {
  if (seed) {
    base_seed_ = *seed;
    episode_ = 0;
  }
  start_episode(mrta::replication_seed(base_seed_, episode_++));
  return py::make_tuple(observations(), infos());
}

py::tuple Environment::step(const py::dict& actions) {
  if (done_) {
    throw py::value_error(started_ ? "the episode is over: call reset()"
                                   : "call reset() before step()");
  }
  const py::str& acting = keys_.at(static_cast<std::size_t>(decision_.robot));
  if (!actions.contains(acting)) {
    throw py::value_error("step(): no action for " + std::string(acting) +
                          ", the agent whose decision it is");
  }
  const py::object given = actions[acting];
  const Py_ssize_t action =
      PyNumber_AsSsize_t(py::reinterpret_borrow<py::object>(given).ptr(), PyExc_OverflowError);
  if (action == -1 && PyErr_Occurred() != nullptr) {
    throw py::error_already_set();
  }
  // Anything but run, transfer or postpone is an invalid action (counted,
  // and the task postponed); a negative one must not read as "abandoned".
  action_ = action >= 0 && action < mrta::dqn::kActions ? static_cast<int>(action) : kNoAction;
  std::fill(rewards_.begin(), rewards_.end(), 0.0);
  ++steps_;
  resume();
  bool truncated = false;
  if (!done_ && max_steps_ > 0 && steps_ >= max_steps_) {
    abandon();
    truncated = true;
  }
  // Most agents get no reward in a step, and the flags are all False but
  // at the end: copies of the templates, the differences written over.
  py::dict rewards = copy_of(zero_rewards_);
  py::dict terminations = copy_of(all_false_);
  py::dict truncations = copy_of(all_false_);
  const bool terminated = done_ && !truncated;
  for (std::size_t r = 0; r < keys_.size(); ++r) {
    if (rewards_[r] != 0.0 || std::signbit(rewards_[r])) {
      put(rewards, keys_[r], py::float_(rewards_[r]));
    }
    if (terminated) {
      put(terminations, keys_[r], py::bool_(true));
    }
    if (truncated) {
      put(truncations, keys_[r], py::bool_(true));
    }
  }
  return py::make_tuple(observations(), rewards, terminations, truncations, infos());
}

py::dict Environment::observations() {
  py::dict all;
  const int acting = done_ ? -1 : decision_.robot;
  for (int r = 0; r < n_robots_; ++r) {
    const py::str& key = keys_[static_cast<std::size_t>(r)];
    if (r == acting) {
      py::array_t<float> observation(mrta::dqn::kStateSize);
      std::copy(decision_.state.begin(), decision_.state.end(), observation.mutable_data());
      py::array_t<std::int8_t> mask(mrta::dqn::kActions);
      std::copy(decision_.mask.begin(), decision_.mask.end(), mask.mutable_data());
      py::dict one;
      put(one, observation_key_, observation);
      put(one, action_mask_key_, mask);
      put(all, key, one);
    } else {
      py::dict one;
      put(one, observation_key_, idle_observation_);
      put(one, action_mask_key_, idle_mask_);
      put(all, key, one);
    }
  }
  return all;
}

py::dict Environment::infos() {
  py::dict all;
  const int acting = done_ ? -1 : decision_.robot;
  for (int r = 0; r < n_robots_; ++r) {
    const py::str& key = keys_[static_cast<std::size_t>(r)];
    if (r == acting) {
      py::dict one;
      put(one, acting_key_, py::bool_(true));
      put(one, offered_key_, py::bool_(decision_.offered));
      put(one, cycle_key_, py::int_(decision_.cycle));
      put(one, task_key_, py::int_(decision_.task));
      put(all, key, one);
    } else {
      py::dict one;
      put(one, acting_key_, py::bool_(false));
      put(all, key, one);
    }
  }
  return all;
}

py::object Environment::summary() const {
  if (!result_ || !finished_ || abandoning_ || result_->runs.empty() || !result_->runs[0][0]) {
    return py::none();
  }
  return summary_dict(*result_->runs[0][0], mrta::active_extensions(scenario_));
}

}  // namespace

void bind_environment(py::module_& m) {
  py::class_<Environment>(m, "_Environment")
      .def(py::init([](const mrta::Scenario& scenario, const std::string& name, double alpha1,
                       double alpha2, double alpha3, double beta, std::int64_t max_steps) {
             mrta::dqn::Rewards rewards;
             rewards.value = {alpha1, alpha2, alpha3};
             rewards.beta = beta;
             return std::make_unique<Environment>(scenario, name, rewards, max_steps);
           }),
           py::arg("scenario"), py::arg("name"), py::arg("alpha1"), py::arg("alpha2"),
           py::arg("alpha3"), py::arg("beta"), py::arg("max_steps"))
      .def("reset", &Environment::reset, py::arg("seed"))
      .def("step", &Environment::step, py::arg("actions"))
      .def("close", &Environment::close)
      .def_property_readonly("agents", &Environment::agent_names)
      .def_property_readonly("done", &Environment::done)
      .def_property_readonly("acting", &Environment::acting_agent)
      .def_property_readonly("steps", &Environment::steps)
      .def_property_readonly("invalid_actions", &Environment::invalid_actions)
      .def("summary", &Environment::summary);
}

}  // namespace mrtasim_python
