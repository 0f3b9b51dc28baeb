// DQN (`dqn`), model sections 6.5 and 10: learning, decentralised, no
// preemption. Every robot has its own Q-network (9 inputs, two hidden ReLU
// layers of 32, 3 linear outputs: Q of run, transfer, postpone) and learns
// online from its own experience only (docs/allocators-dqn.md).
//
// A decision (a task of the robot's own queue, or an answer to another
// robot's offer):
//   1. build the state s (dqn_features.hpp);
//   2. the robot's previous decision (s_prev, a_prev, r_prev) gets s as its
//      next state and enters the robot's replay buffer;
//   3. epsilon-greedy over the valid actions (run only if it fits, transfer
//      only if the task may move);
//   4. act and compute the reward (known at once: a run always starts, an
//      offer returns its answers before the turn goes on);
//   5. one training step once the buffer holds a batch.
// A transfer offers the task through the host to the robots in range; each
// answers with its own network (transfer flag 1): *run* = accept, anything
// else = decline. One acceptor is drawn uniformly; none: the transfer failed
// and the task is postponed.
//
// Randomness: network initialisation from std::mt19937_64 seeded with the
// allocator's stream seed (run().seed), robot after robot; every other draw
// (epsilon-greedy, replay sampling, acceptor) from the host's allocator
// stream of the current turn. Same scenario and seed, same results.
#include <mrta/policy.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dqn_features.hpp"
#include "nn/dqn_agent.hpp"
#include "nn/model_file.hpp"

namespace {

using mrta::dqn::Features;
using mrta::dqn::State;

// The host's allocator stream of one turn, as a random source.
struct HostStream {
  const mrta::Turn* turn;
  std::uint64_t operator()() const { return turn->random_u64(); }
};

[[noreturn]] void bad(const std::string& key, const std::string& rule, const std::string& got) {
  throw std::invalid_argument("dqn: parameter '" + key + "' " + rule + " (got " + got + ")");
}

double real(const mrta::Config& c, const char* key, double fallback, double lo, double hi,
            const char* rule) {
  const double v = c.get(key, fallback);
  if (!(v >= lo && v <= hi)) {
    bad(key, rule, std::to_string(v));
  }
  return v;
}

int integer(const mrta::Config& c, const char* key, std::int64_t fallback, std::int64_t lo,
            std::int64_t hi, const char* rule) {
  const std::int64_t v = c.get(key, fallback);
  if (v < lo || v > hi) {
    bad(key, rule, std::to_string(v));
  }
  return static_cast<int>(v);
}

class Dqn {
 public:
  static constexpr mrta::PluginInfo info{
      "dqn", "DQN: one Q-network per robot, learning online to run, transfer or postpone", "1.0"};
  // The ranges are the ones the constructor enforces (it still does, for a
  // host that does not check); the host refuses a value outside them first,
  // naming the key. replay_capacity >= batch is checked by the constructor.
  static constexpr const char* kLosses[] = {"mse", "huber"};
  static constexpr double kMaxReward = 1e12;
  using P = mrta::Parameter;
  static constexpr mrta::Parameter params[] = {
      P::boolean("learn", "true",
                 "learn online (true) or evaluate frozen weights (false: no replay, no training)"),
      P::real("gamma", "0.5", "discount factor of the target").in(0.0, 1.0),
      P::real("learning_rate", "0.001", "Adam learning rate").in(1e-12, 1e6),
      P::real("adam_beta1", "0.9", "Adam beta1").in(0.0, 0.999999999),
      P::real("adam_beta2", "0.999", "Adam beta2").in(0.0, 0.999999999),
      P::real("adam_epsilon", "1e-07", "Adam epsilon").in(1e-30, 1.0),
      P::text("loss", "mse", "loss of the target (mse: model 6.5)").one_of(kLosses),
      P::real("huber_delta", "1", "Huber loss threshold").in(1e-12, 1e12),
      P::real("epsilon_start", "1", "initial exploration rate of each robot").in(0.0, 1.0),
      P::real("epsilon_min", "0.01", "floor of the exploration rate").in(0.0, 1.0),
      P::real("epsilon_decay", "0.995", "factor applied to epsilon after each training step")
          .in(1e-12, 1.0),
      P::real("epsilon_eval", "0", "exploration rate when learn = false (0: greedy)").in(0.0, 1.0),
      P::integer("batch", "24", "replay batch size").in(1, 1 << 16),
      P::integer("replay_capacity", "2000", "transitions kept per robot, >= batch").in(1, 1 << 24),
      P::integer("hidden", "32", "width of each hidden layer").in(1, 4096),
      P::integer("hidden_layers", "2", "number of hidden ReLU layers").in(1, 16),
      P::integer("target_sync", "1",
                 "training steps between target-network synchronisations (1: the previous "
                 "weights)")
          .in(1, INT32_MAX),
      P::real("alpha1", "1", "reward V_1 of a performed priority-1 task")
          .in(-kMaxReward, kMaxReward),
      P::real("alpha2", "0.3", "reward V_2 of a performed priority-2 task")
          .in(-kMaxReward, kMaxReward),
      P::real("alpha3", "0.05", "reward V_3 of a performed priority-3 task")
          .in(-kMaxReward, kMaxReward),
      P::real("beta", "-0.2", "added to the reward of a failed transfer")
          .in(-kMaxReward, kMaxReward),
      P::boolean("gpu_features", "false",
                 "add two GPU features (the robot's free GPU share, the task's GPU share) to "
                 "the published 9: 11 network inputs"),
      P::text(
          "decision_log", "",
          "a CSV file that receives every decision of the run: cycle, robot, task, offered, "
          "action, reward and the 9 (or 11) features (\"\": none); {seed} in it becomes the run's "
          "allocator seed, one file per run"),
  };

  explicit Dqn(const mrta::Config& config)
      : run_{config.run().n_areas, config.run().laxity, config.run().transfer_at_deadline != 0},
        learn_(config.get("learn", true)),
        gpu_features_(config.get("gpu_features", false)),
        n_features_(gpu_features_ ? mrta::dqn::kMaxStateSize : mrta::dqn::kStateSize) {
    mrta::nn::DqnOptions o;
    o.gamma = real(config, "gamma", 0.5, 0.0, 1.0, "must be in [0, 1]");
    o.adam.learning_rate = real(config, "learning_rate", 0.001, 1e-12, 1e6, "must be > 0");
    o.adam.beta1 = real(config, "adam_beta1", 0.9, 0.0, 0.999999999, "must be in [0, 1)");
    o.adam.beta2 = real(config, "adam_beta2", 0.999, 0.0, 0.999999999, "must be in [0, 1)");
    o.adam.epsilon = real(config, "adam_epsilon", 1e-7, 1e-30, 1.0, "must be in (0, 1]");
    try {
      o.loss = mrta::nn::parse_loss(config.get("loss", "mse"));
    } catch (const std::invalid_argument&) {
      bad("loss", "must be \"mse\" or \"huber\"", "\"" + config.get("loss", "mse") + "\"");
    }
    o.huber_delta = real(config, "huber_delta", 1.0, 1e-12, 1e12, "must be > 0");
    o.epsilon_start = real(config, "epsilon_start", 1.0, 0.0, 1.0, "must be in [0, 1]");
    o.epsilon_min = real(config, "epsilon_min", 0.01, 0.0, 1.0, "must be in [0, 1]");
    o.epsilon_decay = real(config, "epsilon_decay", 0.995, 1e-12, 1.0, "must be in (0, 1]");
    const double epsilon_eval = real(config, "epsilon_eval", 0.0, 0.0, 1.0, "must be in [0, 1]");
    o.batch = integer(config, "batch", 24, 1, 1 << 16, "must be in 1..65536");
    o.replay_capacity =
        integer(config, "replay_capacity", 2000, o.batch, 1 << 24, "must be in batch..2^24");
    const int hidden = integer(config, "hidden", 32, 1, 4096, "must be in 1..4096");
    const int layers = integer(config, "hidden_layers", 2, 1, 16, "must be in 1..16");
    o.target_sync = integer(config, "target_sync", 1, 1, INT32_MAX, "must be >= 1");
    rewards_.value = {real(config, "alpha1", 1.0, -1e12, 1e12, "must be finite"),
                      real(config, "alpha2", 0.3, -1e12, 1e12, "must be finite"),
                      real(config, "alpha3", 0.05, -1e12, 1e12, "must be finite")};
    rewards_.beta = real(config, "beta", -0.2, -1e12, 1e12, "must be finite");
    rewards_.laxity = run_.laxity;
    if (std::string log = config.get("decision_log", ""); !log.empty()) {
      // Several runs (replications, sweep points) each write their own
      // file when the name holds {seed}; the file is made at the first
      // decision, so an instance that never decides (the host's probe
      // before anything runs) writes nothing.
      const std::string placeholder = "{seed}";
      if (const auto at = log.find(placeholder); at != std::string::npos) {
        log.replace(at, placeholder.size(), std::to_string(config.run().seed));
      }
      decision_log_ = log;
      if (const std::filesystem::path dir = std::filesystem::path(log).parent_path();
          !dir.empty() && !std::filesystem::is_directory(dir)) {
        throw std::invalid_argument("dqn: decision_log: the directory " + dir.string() +
                                    " does not exist");
      }
    }
    o.sizes = {n_features_};
    o.sizes.insert(o.sizes.end(), static_cast<std::size_t>(layers), hidden);
    o.sizes.push_back(mrta::dqn::kActions);

    // Glorot-uniform weights, robot after robot, from the allocator's seed.
    std::mt19937_64 init(config.run().seed);
    robots_.reserve(static_cast<std::size_t>(config.run().n_robots));
    for (int r = 0; r < config.run().n_robots; ++r) {
      robots_.emplace_back(o);
      robots_.back().agent.init(init);
      if (!learn_) {
        robots_.back().agent.set_epsilon(epsilon_eval);
      }
    }
  }

  void robot_turn(mrta::Turn& turn) {
    Learner& me = learner(turn.robot());
    const HostStream rng{&turn};
    const std::int64_t now = turn.now();
    // Transfers and runs never add to the queue, so the list is stable.
    const std::vector<mrta_task> tasks = turn.pending();
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const mrta_task& task = tasks[i];
      const mrta_robot_state self = turn.state();
      const Features s =
          features(turn, task,
                   mrta::dqn::make_state(self, task, run_, now,
                                         static_cast<int>(tasks.size() - 1 - i), false));
      const int action = decide(me, s, mrta::Turn::fits(self, task) && turn.gpu_allows(task),
                                mrta::dqn::may_transfer(task, now, run_), rng);
      double reward = 0.0;
      switch (action) {
        case mrta::dqn::kRun:
          require(turn.run(task), "run", task);
          reward = rewards_.performed(task);
          break;
        case mrta::dqn::kTransfer:
          reward = transfer(turn, task, rng) ? rewards_.performed(task)
                                             : rewards_.otherwise(task, /*failed_transfer=*/true);
          break;
        default:
          require(turn.postpone(task), "postpone", task);
          reward = rewards_.otherwise(task, false);
          break;
      }
      log_decision(turn, task, false, s, action, reward);
      finish(me, s, action, reward, rng);
    }
  }

  // Another robot offers `task`: decide with this robot's own network, the
  // transfer flag set. Accept = the chosen action is run.
  mrta_answer answer(const mrta::Turn& turn, const mrta_task& task, int /*from*/) {
    Learner& me = learner(turn.robot());
    const HostStream rng{&turn};
    const std::int64_t now = turn.now();
    const mrta_robot_state self = turn.state();
    const Features s =
        features(turn, task, mrta::dqn::make_state(self, task, run_, now, self.queued, true));
    const int action = decide(me, s, mrta::Turn::fits(self, task) && turn.gpu_allows(task),
                              mrta::dqn::may_transfer(task, now, run_), rng);
    // Every acceptor is paid V_i, drawn or not; a decliner the "otherwise"
    // reward of its chosen action (a chosen transfer counts as failed).
    const double reward = action == mrta::dqn::kRun
                              ? rewards_.performed(task)
                              : rewards_.otherwise(task, action == mrta::dqn::kTransfer);
    log_decision(turn, task, true, s, action, reward);
    finish(me, s, action, reward, rng);
    mrta_answer out{};
    out.kind = action == mrta::dqn::kRun ? MRTA_ANSWER_ACCEPT : MRTA_ANSWER_DECLINE;
    return out;
  }

  void save_state(const std::string& path) {
    std::vector<const mrta::nn::Mlp*> nets;
    for (const Learner& l : robots_) {
      nets.push_back(&l.agent.online());
    }
    mrta::nn::save_model(path, nets);
  }

  // Validates the whole file before touching any network.
  void load_state(const std::string& path) {
    if (robots_.empty()) {
      throw std::logic_error("dqn: no robot to load weights into");
    }
    const std::vector<mrta::nn::Mlp::Vector> nets =
        mrta::nn::load_model(path, robots_.front().agent.online().sizes(), robots_.size());
    for (std::size_t r = 0; r < robots_.size(); ++r) {
      robots_[r].agent.set_parameters(nets[r]);
    }
  }

 private:
  struct Learner {
    explicit Learner(const mrta::nn::DqnOptions& options) : agent(options) {}
    mrta::nn::DqnAgent agent;
    // The last decision, waiting for its next state.
    bool has_previous = false;
    Features s{};
    int action = 0;
    float reward = 0.0F;
  };

  Learner& learner(int robot) {
    if (robot < 0 || static_cast<std::size_t>(robot) >= robots_.size()) {
      throw std::out_of_range("dqn: robot " + std::to_string(robot) + " out of range");
    }
    return robots_[static_cast<std::size_t>(robot)];
  }

  // One line of the decision log: the reward as the learner stores it
  // (float), every number exact (%.9g round-trips a float).
  // The state the network sees: the published features, and the GPU's
  // when gpu_features is set (the GPU services are asked only then).
  [[nodiscard]] Features features(const mrta::Turn& turn, const mrta_task& task,
                                  const State& published) const {
    if (!gpu_features_) {
      return mrta::dqn::with_features(published, false, {}, {});
    }
    return mrta::dqn::with_features(published, true, turn.gpu_state(), turn.task_gpu(task));
  }

  void log_decision(const mrta::Turn& turn, const mrta_task& task, bool offered, const Features& s,
                    int action, double reward) {
    if (decision_log_.empty()) {
      return;
    }
    if (!decisions_.is_open()) {
      decisions_.open(decision_log_, std::ios::trunc);
      if (!decisions_) {
        throw std::runtime_error("dqn: decision_log: cannot write " + decision_log_);
      }
      decisions_ << "cycle,robot,task,offered,action,reward";
      for (int f = 0; f < n_features_; ++f) {
        decisions_ << ",s" << f;
      }
      decisions_ << '\n';
    }
    std::array<char, 64> number{};
    decisions_ << turn.now() << ',' << turn.robot() << ',' << task.id << ',' << (offered ? 1 : 0)
               << ',' << action;
    std::snprintf(number.data(), number.size(), ",%.9g",
                  static_cast<double>(static_cast<float>(reward)));
    decisions_ << number.data();
    for (int f = 0; f < n_features_; ++f) {
      std::snprintf(number.data(), number.size(), ",%.9g",
                    static_cast<double>(s[static_cast<std::size_t>(f)]));
      decisions_ << number.data();
    }
    decisions_ << '\n';
    if (!decisions_) {
      throw std::runtime_error("dqn: decision_log: a write failed");
    }
  }

  // Steps 2 and 3: close the previous transition, choose the action.
  int decide(Learner& me, const Features& s, bool fits, bool transferable, const HostStream& rng) {
    if (learn_ && me.has_previous) {
      me.agent.remember(me.s.data(), me.action, me.reward, s.data());
    }
    return me.agent.act(s.data(), mrta::dqn::valid_actions(fits, transferable), rng);
  }

  // Step 5: keep the decision for its next state, train once.
  void finish(Learner& me, const Features& s, int action, double reward, const HostStream& rng) {
    me.has_previous = true;
    me.s = s;
    me.action = action;
    me.reward = static_cast<float>(reward);
    if (learn_) {
      me.agent.train(rng);
    }
  }

  // Offer, draw one acceptor, award; on failure postpone. True when the task
  // found a receiver.
  bool transfer(mrta::Turn& turn, const mrta_task& task, const HostStream& rng) {
    const std::vector<mrta_answer> answers = turn.offer(task);
    require(turn.last_offer_status(), "offer", task);
    std::vector<int> acceptors;
    for (const mrta_answer& a : answers) {
      if (a.kind == MRTA_ANSWER_ACCEPT) {
        acceptors.push_back(a.robot);
      }
    }
    if (!acceptors.empty()) {
      const auto k = mrta::nn::uniform_below(rng, acceptors.size());
      require(turn.award(task, acceptors[static_cast<std::size_t>(k)]), "award", task);
      return true;
    }
    require(turn.postpone(task), "postpone", task);
    return false;
  }

  // The mask makes every request valid; a refusal is a bug worth stopping on.
  static void require(mrta_status status, const char* what, const mrta_task& task) {
    if (status != MRTA_OK) {
      throw std::logic_error("dqn: the host refused " + std::string(what) + " of task " +
                             std::to_string(task.id) + " (status " + std::to_string(status) + ")");
    }
  }

  mrta::dqn::RunFacts run_;
  std::string decision_log_;  // the decision_log's file, when set
  std::ofstream decisions_;   // open from the first decision on
  bool learn_;
  bool gpu_features_;
  int n_features_;  // the network's inputs: 9, or 11 with gpu_features
  mrta::dqn::Rewards rewards_;
  std::vector<Learner> robots_;
};

}  // namespace

MRTA_REGISTER_ALLOCATOR(Dqn)
