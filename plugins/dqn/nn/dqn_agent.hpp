// A DQN agent (Mnih et al., "Human-level control through deep reinforcement
// learning", Nature 518, 2015): an online Q-network, a target network
// synchronised every `target_sync` training steps, experience replay, and an
// epsilon-greedy policy over the valid actions whose epsilon decays after
// every training step.
//
// One training step: sample `batch` transitions (s, a, r, s') without
// replacement, y = r + gamma max_a' Q_target(s', a') (the max over every
// action), loss = batch mean of loss(Q(s, a) - y) on the taken action only,
// backward, one Adam step; then maybe sync the target, then decay epsilon.
// The task is continuing (no terminal states), so every target bootstraps.
#ifndef MRTA_NN_DQN_AGENT_HPP
#define MRTA_NN_DQN_AGENT_HPP

#include "eigen.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "adam.hpp"
#include "loss.hpp"
#include "mlp.hpp"
#include "random.hpp"
#include "replay.hpp"

namespace mrta::nn {

struct DqnOptions {
  std::vector<int> sizes{9, 32, 32, 3};  // inputs, hidden..., actions
  double gamma = 0.5;
  AdamOptions adam{};
  LossKind loss = LossKind::Mse;
  double huber_delta = 1.0;
  int batch = 24;
  int replay_capacity = 2000;
  int target_sync = 1;  // 1: the target is the weights before the last step
  double epsilon_start = 1.0;
  double epsilon_min = 0.01;
  double epsilon_decay = 0.995;
};

// Throws std::invalid_argument naming the first bad option.
inline void validate(const DqnOptions& o) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (o.sizes.size() < 2) {
    fail("sizes: needs inputs and actions");
  }
  if (o.sizes.back() < 1 || o.sizes.back() > 32) {
    fail("sizes: the number of actions must be in 1..32 (valid actions are a 32-bit mask)");
  }
  if (!(o.gamma >= 0.0 && o.gamma <= 1.0)) {
    fail("gamma must be in [0, 1]");
  }
  if (!(o.adam.learning_rate > 0.0)) {
    fail("learning_rate must be > 0");
  }
  if (!(o.adam.beta1 >= 0.0 && o.adam.beta1 < 1.0)) {
    fail("adam_beta1 must be in [0, 1)");
  }
  if (!(o.adam.beta2 >= 0.0 && o.adam.beta2 < 1.0)) {
    fail("adam_beta2 must be in [0, 1)");
  }
  if (!(o.adam.epsilon > 0.0)) {
    fail("adam_epsilon must be > 0");
  }
  if (!(o.huber_delta > 0.0)) {
    fail("huber_delta must be > 0");
  }
  if (o.batch < 1) {
    fail("batch must be >= 1");
  }
  if (o.replay_capacity < o.batch) {
    fail("replay_capacity must be >= batch");
  }
  if (o.target_sync < 1) {
    fail("target_sync must be >= 1");
  }
  if (!(o.epsilon_start >= 0.0 && o.epsilon_start <= 1.0)) {
    fail("epsilon_start must be in [0, 1]");
  }
  if (!(o.epsilon_min >= 0.0 && o.epsilon_min <= 1.0)) {
    fail("epsilon_min must be in [0, 1]");
  }
  if (!(o.epsilon_decay > 0.0 && o.epsilon_decay <= 1.0)) {
    fail("epsilon_decay must be in (0, 1]");
  }
}

template <class T>
class BasicDqnAgent {
 public:
  using Net = BasicMlp<T>;
  using Matrix = typename Net::Matrix;
  using Vector = typename Net::Vector;

  explicit BasicDqnAgent(const DqnOptions& options)
      : options_(checked(options)),
        online_(options.sizes, 2 * options.batch),  // states and next states: train()
        target_(options.sizes, options.batch),
        adam_(online_.parameter_count(), options.adam),
        replay_(online_.inputs(), options.replay_capacity),
        loss_{options.loss, static_cast<T>(options.huber_delta)},
        epsilon_(options.epsilon_start),
        q_(Vector::Zero(online_.outputs())),
        rewards_(Vector::Zero(options.batch)),
        actions_(static_cast<std::size_t>(options.batch), 0),
        picked_(static_cast<std::size_t>(options.batch), 0),
        dout_(Matrix::Zero(online_.outputs(), options.batch)),
        grad_(Vector::Zero(online_.parameter_count())) {}

  // Glorot-uniform online network; the target starts as its copy.
  template <RandomSource R>
  void init(R& rng) {
    online_.init_glorot(rng);
    sync_target();
  }

  [[nodiscard]] int actions() const { return online_.outputs(); }
  [[nodiscard]] int state_size() const { return online_.inputs(); }
  [[nodiscard]] const DqnOptions& options() const { return options_; }
  [[nodiscard]] Net& online() { return online_; }
  [[nodiscard]] const Net& online() const { return online_; }
  [[nodiscard]] Net& target() { return target_; }
  [[nodiscard]] const BasicReplay<T>& replay() const { return replay_; }
  [[nodiscard]] double epsilon() const { return epsilon_; }
  void set_epsilon(double epsilon) { epsilon_ = epsilon; }
  [[nodiscard]] std::int64_t training_steps() const { return steps_; }
  [[nodiscard]] T last_loss() const { return last_loss_; }

  void sync_target() { target_.parameters() = online_.parameters(); }
  // New online weights (e.g. loaded from a file): the target follows, the
  // optimiser starts afresh.
  void set_parameters(const Vector& parameters) {
    online_.parameters() = parameters;
    sync_target();
    adam_.reset();
  }

  // Q-values of one state, from the online network; the pointer is valid
  // until the next call. No heap allocation.
  const T* q_values(const T* state) {
    online_.forward(state, q_.data());
    return q_.data();
  }

  // The valid action with the highest Q (ties: the lowest index).
  int greedy(const T* state, std::uint32_t valid) {
    require_valid(valid);
    const T* q = q_values(state);
    int best = -1;
    for (int a = 0; a < actions(); ++a) {
      if ((valid >> a & 1U) != 0 && (best < 0 || q[a] > q[best])) {
        best = a;
      }
    }
    return best;
  }

  // Epsilon-greedy over the valid actions (bit a of `valid` set = action a
  // allowed): with probability epsilon a uniformly drawn valid action, else
  // the greedy one. Always draws one number for the coin, and one more for
  // an exploring choice.
  template <RandomSource R>
  int act(const T* state, std::uint32_t valid, R& rng) {
    require_valid(valid);
    if (uniform_unit(rng) < epsilon_) {
      int count = 0;
      for (int a = 0; a < actions(); ++a) {
        count += static_cast<int>(valid >> a & 1U);
      }
      auto k = static_cast<int>(uniform_below(rng, static_cast<std::uint64_t>(count)));
      for (int a = 0; a < actions(); ++a) {
        if ((valid >> a & 1U) != 0 && k-- == 0) {
          return a;
        }
      }
    }
    return greedy(state, valid);
  }

  void remember(const T* state, int action, T reward, const T* next_state) {
    if (action < 0 || action >= actions()) {
      throw std::invalid_argument("dqn: action out of range");
    }
    replay_.push(state, action, reward, next_state);
  }

  // One training step once the replay holds a batch; returns whether it
  // trained. No heap allocation.
  template <RandomSource R>
  bool train(R& rng) {
    const int n = options_.batch;
    if (replay_.size() < n) {
      return false;
    }
    // The batch goes straight into the online network's input columns:
    // the states in 0..n-1, the next states in n..2n-1.
    T* inputs = online_.batch_inputs();
    const Eigen::Index d = online_.inputs();
    const Eigen::Index na = online_.outputs();
    replay_.sample(n, rng, picked_, inputs, inputs + n * d, actions_.data(), rewards_.data());
    // Q(s, .) and Q_target(s', .). While the target holds the online
    // network's very weights (target_sync = 1: always), one forward pass of
    // the 2n columns gives both: every column is computed on its own, in the
    // same operations, so the bits are those of two passes.
    const T* q = nullptr;
    const T* q_next = nullptr;
    const Vector& theta = online_.parameters();
    if (std::memcmp(theta.data(), target_.parameters().data(),
                    static_cast<std::size_t>(theta.size()) * sizeof(T)) == 0) {
      q = online_.forward_inputs(2 * n);
      q_next = q + n * na;
    } else {
      std::copy_n(inputs + n * d, n * d, target_.batch_inputs());
      q_next = target_.forward_inputs(n);
      q = online_.forward_inputs(n);
    }
    // Targets: y = r + gamma max_a' Q_target(s', a').
    const T gamma = static_cast<T>(options_.gamma);
    for (int i = 0; i < n; ++i) {
      rewards_(i) += gamma * Eigen::Map<const Vector>(q_next + i * na, na).maxCoeff();
    }
    // Loss on the taken action only: the batch mean of loss(Q(s, a) - y).
    dout_.setZero();
    T total = T(0);
    const T inv_n = T(1) / static_cast<T>(n);
    for (int i = 0; i < n; ++i) {
      const int a = actions_[static_cast<std::size_t>(i)];
      const T r = q[a + i * na] - rewards_(i);
      total += loss_.value(r);
      dout_(a, i) = loss_.derivative(r) * inv_n;
    }
    last_loss_ = total * inv_n;
    online_.backward(dout_, grad_);
    adam_.step(online_.parameters(), grad_);
    ++steps_;
    if (steps_ % options_.target_sync == 0) {
      sync_target();
    }
    epsilon_ = std::max(options_.epsilon_min, epsilon_ * options_.epsilon_decay);
    return true;
  }

 private:
  static const DqnOptions& checked(const DqnOptions& options) {
    validate(options);
    return options;
  }
  void require_valid(std::uint32_t valid) const {
    if ((valid & ((actions() >= 32 ? 0U : (1U << actions())) - 1U)) == 0) {
      throw std::invalid_argument("dqn: no valid action");
    }
  }

  DqnOptions options_;
  Net online_, target_;
  BasicAdam<T> adam_;
  BasicReplay<T> replay_;
  Loss<T> loss_;
  double epsilon_;
  std::int64_t steps_ = 0;
  T last_loss_ = T(0);
  // Preallocated buffers.
  Vector q_;
  Vector rewards_;
  std::vector<int> actions_;
  std::vector<int> picked_;
  Matrix dout_;
  Vector grad_;
};

using DqnAgent = BasicDqnAgent<float>;

}  // namespace mrta::nn

#endif  // MRTA_NN_DQN_AGENT_HPP
