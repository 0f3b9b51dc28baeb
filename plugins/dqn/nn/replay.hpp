// Experience replay (Mnih et al., "Human-level control through deep
// reinforcement learning", Nature 518, 2015): a bounded ring of transitions
// (s, a, r, s'); once full, a new transition overwrites the oldest. A batch is
// a uniform sample *without replacement*, drawn from the caller's random
// source with Floyd's algorithm (Bentley & Floyd, "A sample of brilliance",
// CACM 30(9), 1987), so it costs O(batch^2) and never touches the whole ring.
#ifndef MRTA_NN_REPLAY_HPP
#define MRTA_NN_REPLAY_HPP

#include "eigen.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "random.hpp"

namespace mrta::nn {

template <class T>
class BasicReplay {
 public:
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  // The rings are left unwritten: only the first size() transitions are ever
  // read, and each is written by push() first. Zeroing them would touch every
  // page of a buffer that a short run (or `mrtasim check`) never fills.
  BasicReplay(int state_size, int capacity)
      : states_(checked(state_size), checked(capacity)),
        next_(state_size, capacity),
        actions_(static_cast<std::size_t>(capacity), 0),
        rewards_(Vector::Zero(capacity)) {}

  [[nodiscard]] int capacity() const { return static_cast<int>(states_.cols()); }
  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] int state_size() const { return static_cast<int>(states_.rows()); }

  void push(const T* s, int action, T reward, const T* s_next) {
    // A plain copy: Eigen's packet copy of a caller's array of a few floats
    // makes GCC 12 warn (array-bounds) about the packet path that the size
    // rules out.
    std::copy_n(s, state_size(), states_.col(head_).data());
    std::copy_n(s_next, state_size(), next_.col(head_).data());
    actions_[static_cast<std::size_t>(head_)] = action;
    rewards_(head_) = reward;
    head_ = (head_ + 1) % capacity();
    size_ = std::min(size_ + 1, capacity());
  }

  // Draws n distinct stored transitions (1 <= n <= size()) into the first n
  // columns / entries of the outputs, which must already have room for them.
  // `picked` is scratch of at least n entries. No heap allocation.
  template <RandomSource R>
  void sample(int n, R& rng, std::vector<int>& picked, Matrix& states, std::vector<int>& actions,
              Vector& rewards, Matrix& next) const {
    if (states.rows() != state_size() || next.rows() != state_size() || states.cols() < n ||
        next.cols() < n || static_cast<int>(actions.size()) < n || rewards.size() < n) {
      throw std::invalid_argument("replay: sample larger than the buffer or the outputs");
    }
    sample(n, rng, picked, states.data(), next.data(), actions.data(), rewards.data());
  }

  // The same draws into raw outputs: transition i's state in the column
  // states + i * state_size(), its next state in next + i * state_size()
  // (so a network's input batch can be filled in place), its action and
  // reward in actions[i], rewards[i].
  template <RandomSource R>
  void sample(int n, R& rng, std::vector<int>& picked, T* states, T* next, int* actions,
              T* rewards) const {
    if (n < 1 || n > size_ || static_cast<int>(picked.size()) < n) {
      throw std::invalid_argument("replay: sample larger than the buffer or the outputs");
    }
    // Floyd: for j = N-n .. N-1 draw t in [0, j]; take t unless already
    // taken, else take j. Every n-subset is equally likely.
    int count = 0;
    for (int j = size_ - n; j < size_; ++j) {
      const int t = static_cast<int>(uniform_below(rng, static_cast<std::uint64_t>(j) + 1));
      const auto end = picked.begin() + count;
      const bool taken = std::find(picked.begin(), end, t) != end;
      picked[static_cast<std::size_t>(count)] = taken ? j : t;
      ++count;
    }
    const Eigen::Index d = state_size();
    for (int i = 0; i < n; ++i) {
      const int k = picked[static_cast<std::size_t>(i)];
      // Eigen's inline vector copy: a library call per 9-float state cost
      // more than the copy.
      Eigen::Map<Vector>(states + i * d, d) = states_.col(k);
      Eigen::Map<Vector>(next + i * d, d) = next_.col(k);
      actions[i] = actions_[static_cast<std::size_t>(k)];
      rewards[i] = rewards_(k);
    }
  }

  // Stored transition k (0 <= k < size(), storage order), for tests.
  [[nodiscard]] auto state(int k) const { return states_.col(k); }
  [[nodiscard]] auto next_state(int k) const { return next_.col(k); }
  [[nodiscard]] int action(int k) const { return actions_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] T reward(int k) const { return rewards_(k); }

  void clear() {
    size_ = 0;
    head_ = 0;
  }

 private:
  static int checked(int n) {
    if (n < 1) {
      throw std::invalid_argument("replay: state size and capacity must be >= 1");
    }
    return n;
  }

  Matrix states_, next_;
  std::vector<int> actions_;
  Vector rewards_;
  int size_ = 0;
  int head_ = 0;
};

using Replay = BasicReplay<float>;

}  // namespace mrta::nn

#endif  // MRTA_NN_REPLAY_HPP
