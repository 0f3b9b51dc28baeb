// The learning library's DQN pieces (plugins/dqn/nn): replay buffer,
// epsilon-greedy over valid actions, epsilon decay, target network, and a
// DQN converging to the Bellman Q-values of a tiny MDP.
#define EIGEN_RUNTIME_NO_MALLOC  // every test file that includes nn/ sets it
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "nn/dqn_agent.hpp"

using namespace mrta::nn;

namespace {

DqnOptions small_options() {
  DqnOptions o;
  o.sizes = {2, 8, 3};
  o.batch = 2;
  o.replay_capacity = 8;
  return o;
}

}  // namespace

TEST_CASE("nn: uniform draws are in range and unbiased") {
  std::mt19937_64 rng(1);
  std::array<int, 5> counts{};
  for (int i = 0; i < 50000; ++i) {
    const auto k = uniform_below(rng, 5);
    REQUIRE(k < 5);
    ++counts[k];
  }
  for (const int c : counts) {
    CHECK(c == doctest::Approx(10000).epsilon(0.05));
  }
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform_unit(rng);
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
  }
}

TEST_CASE("nn: the replay buffer is a bounded ring that overwrites the oldest") {
  Replay replay(1, 3);
  for (int i = 0; i < 5; ++i) {
    const float s = static_cast<float>(i);
    const float next = s + 0.5F;
    replay.push(&s, i % 3, 10.0F * s, &next);
  }
  CHECK(replay.size() == 3);
  CHECK(replay.capacity() == 3);
  // Slots 0, 1 hold transitions 3, 4 (overwritten); slot 2 still holds 2.
  CHECK(replay.state(0)(0) == 3.0F);
  CHECK(replay.state(1)(0) == 4.0F);
  CHECK(replay.state(2)(0) == 2.0F);
  CHECK(replay.next_state(1)(0) == 4.5F);
  CHECK(replay.action(1) == 1);
  CHECK(replay.reward(2) == 20.0F);
}

TEST_CASE("nn: replay batches are uniform samples without replacement") {
  Replay replay(1, 10);
  for (int i = 0; i < 10; ++i) {
    // Padded to one SSE register: GCC 12 -O3 cannot see that Eigen reads
    // just `dim` floats here and warns (-Warray-bounds) on a lone float.
    const std::array<float, 4> s{static_cast<float>(i), 0.0F, 0.0F, 0.0F};
    replay.push(s.data(), 0, s[0], s.data());
  }
  std::mt19937_64 rng(9);
  std::vector<int> picked(4), actions(4);
  Eigen::MatrixXf states(1, 4), next(1, 4);
  Eigen::VectorXf rewards(4);
  std::array<int, 10> counts{};
  for (int draw = 0; draw < 20000; ++draw) {
    replay.sample(4, rng, picked, states, actions, rewards, next);
    std::set<int> seen;
    for (int i = 0; i < 4; ++i) {
      const int k = static_cast<int>(states(0, i));
      seen.insert(k);
      ++counts[static_cast<std::size_t>(k)];
      REQUIRE(rewards(i) == states(0, i));  // the fields travel together
    }
    REQUIRE(seen.size() == 4);  // no transition twice in a batch
  }
  for (const int c : counts) {
    CHECK(c == doctest::Approx(20000 * 4 / 10).epsilon(0.05));
  }
  CHECK_THROWS_AS(replay.sample(11, rng, picked, states, actions, rewards, next),
                  std::invalid_argument);
}

TEST_CASE("nn: epsilon-greedy chooses only valid actions") {
  std::mt19937_64 rng(4);
  DqnAgent agent(small_options());
  agent.init(rng);
  // Zero weights, output biases Q = (1, 3, 2): greedy is action 1.
  agent.online().parameters().setZero();
  agent.online().bias(1) << 1.0F, 3.0F, 2.0F;
  const std::array<float, 2> s{0.5F, 0.5F};
  agent.set_epsilon(0.0);
  CHECK(agent.greedy(s.data(), 0b111) == 1);
  CHECK(agent.act(s.data(), 0b111, rng) == 1);
  CHECK(agent.act(s.data(), 0b101, rng) == 2);  // 1 masked: the best valid
  CHECK(agent.act(s.data(), 0b001, rng) == 0);
  // Exploring (epsilon 1): uniform over the valid actions, never another.
  agent.set_epsilon(1.0);
  std::array<int, 3> counts{};
  for (int i = 0; i < 6000; ++i) {
    ++counts[static_cast<std::size_t>(agent.act(s.data(), 0b101, rng))];
  }
  CHECK(counts[1] == 0);
  CHECK(counts[0] == doctest::Approx(3000).epsilon(0.06));
  CHECK(counts[2] == doctest::Approx(3000).epsilon(0.06));
  CHECK_THROWS_AS(agent.act(s.data(), 0, rng), std::invalid_argument);
}

TEST_CASE("nn: epsilon decays after each training step, down to its floor") {
  DqnOptions o = small_options();
  o.epsilon_start = 1.0;
  o.epsilon_decay = 0.5;
  o.epsilon_min = 0.1;
  std::mt19937_64 rng(2);
  DqnAgent agent(o);
  agent.init(rng);
  const std::array<float, 2> s{0.0F, 1.0F};
  agent.remember(s.data(), 0, 1.0F, s.data());
  CHECK_FALSE(agent.train(rng));  // one transition: no batch of 2 yet
  CHECK(agent.epsilon() == 1.0);
  agent.remember(s.data(), 2, 0.0F, s.data());
  const std::array<double, 5> expected{0.5, 0.25, 0.125, 0.1, 0.1};
  for (const double e : expected) {
    CHECK(agent.train(rng));
    CHECK(agent.epsilon() == doctest::Approx(e));
  }
  CHECK(agent.training_steps() == 5);
}

TEST_CASE("nn: the target network follows the online one every target_sync steps") {
  DqnOptions o = small_options();
  o.target_sync = 3;
  std::mt19937_64 rng(8);
  DqnAgent agent(o);
  agent.init(rng);
  CHECK(agent.target().parameters() == agent.online().parameters());
  const std::array<float, 2> s{0.3F, 0.7F};
  for (int i = 0; i < 4; ++i) {
    agent.remember(s.data(), i % 3, 1.0F, s.data());
  }
  for (int step = 1; step <= 6; ++step) {
    const Mlp::Vector before = agent.target().parameters();
    REQUIRE(agent.train(rng));
    CAPTURE(step);
    if (step % 3 == 0) {
      CHECK(agent.target().parameters() == agent.online().parameters());
    } else {
      CHECK(agent.target().parameters() == before);
      CHECK(agent.target().parameters() != agent.online().parameters());
    }
  }
}

TEST_CASE("nn: a training step does not allocate") {
  std::mt19937_64 rng(6);
  DqnAgent agent(DqnOptions{});
  agent.init(rng);
  std::array<float, 9> s{};
  for (int i = 0; i < 30; ++i) {
    s[static_cast<std::size_t>(i % 9)] = static_cast<float>(i) / 30.0F;
    agent.remember(s.data(), i % 3, 0.5F, s.data());
  }
  Eigen::internal::set_is_malloc_allowed(false);
  const bool trained = agent.train(rng);
  const int action = agent.act(s.data(), 0b111, rng);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(trained);
  CHECK(action >= 0);
  CHECK(std::isfinite(agent.last_loss()));
}

// Two states, two actions, deterministic:
//   state 0: action 0 stays (r = 0), action 1 goes to state 1 (r = 1);
//   state 1: action 0 stays (r = 2), action 1 goes to state 0 (r = 0).
// With gamma = 0.5, Bellman: V1 = max(2 + V1/2, 0 + V0/2) = 4 (staying),
// V0 = max(0 + V0/2, 1 + V1/2) = 3 (moving), so
//   Q(0, 0) = 0 + 3/2 = 1.5, Q(0, 1) = 1 + 4/2 = 3,
//   Q(1, 0) = 2 + 4/2 = 4,   Q(1, 1) = 0 + 3/2 = 1.5.
TEST_CASE("nn: a DQN on a two-state MDP converges to the Bellman Q-values") {
  DqnOptions o;
  o.sizes = {2, 16, 2};
  o.gamma = 0.5;
  o.adam.learning_rate = 0.005;
  o.batch = 8;
  o.replay_capacity = 400;
  o.target_sync = 10;
  o.epsilon_min = 0.5;  // keep visiting every (state, action)
  o.epsilon_decay = 0.99;
  std::mt19937_64 rng(3);
  DqnAgent agent(o);
  agent.init(rng);
  const std::array<std::array<float, 2>, 2> encode{{{1.0F, 0.0F}, {0.0F, 1.0F}}};
  int state = 0;
  for (int step = 0; step < 2500; ++step) {
    const int action = agent.act(encode[static_cast<std::size_t>(state)].data(), 0b11, rng);
    const float reward = state == 0 ? (action == 1 ? 1.0F : 0.0F) : (action == 0 ? 2.0F : 0.0F);
    const int next = action == 1 ? 1 - state : state;
    agent.remember(encode[static_cast<std::size_t>(state)].data(), action, reward,
                   encode[static_cast<std::size_t>(next)].data());
    agent.train(rng);
    state = next;
  }
  const std::array<std::array<double, 2>, 2> bellman{{{1.5, 3.0}, {4.0, 1.5}}};
  for (std::size_t s = 0; s < 2; ++s) {
    const float* q = agent.q_values(encode[s].data());
    for (std::size_t a = 0; a < 2; ++a) {
      CAPTURE(s);
      CAPTURE(a);
      CHECK(std::abs(q[a] - bellman[s][a]) < 0.05);
    }
  }
  CHECK(agent.greedy(encode[0].data(), 0b11) == 1);
  CHECK(agent.greedy(encode[1].data(), 0b11) == 0);
}

TEST_CASE("nn: the same seed trains the same agent, bit for bit") {
  auto train = [](std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    DqnAgent agent(small_options());
    agent.init(rng);
    // Two features, padded to four floats (see the replay test above).
    std::array<float, 4> s{0.1F, 0.2F, 0.0F, 0.0F};
    for (int i = 0; i < 50; ++i) {
      const int a = agent.act(s.data(), 0b111, rng);
      const std::array<float, 4> next{s[1], static_cast<float>(uniform_unit(rng)), 0.0F, 0.0F};
      agent.remember(s.data(), a, static_cast<float>(a) - 1.0F, next.data());
      agent.train(rng);
      s = next;
    }
    return agent.online().parameters();
  };
  CHECK(train(5) == train(5));
  CHECK(train(5) != train(6));
}

TEST_CASE("nn: bad DQN options are refused, naming the option") {
  DqnOptions o;
  o.batch = 0;
  CHECK_THROWS_WITH_AS(DqnAgent{o}, doctest::Contains("batch"), std::invalid_argument);
  o = DqnOptions{};
  o.replay_capacity = 10;
  CHECK_THROWS_WITH_AS(DqnAgent{o}, doctest::Contains("replay_capacity"), std::invalid_argument);
  o = DqnOptions{};
  o.gamma = 1.5;
  CHECK_THROWS_WITH_AS(DqnAgent{o}, doctest::Contains("gamma"), std::invalid_argument);
  o = DqnOptions{};
  o.target_sync = 0;
  CHECK_THROWS_WITH_AS(DqnAgent{o}, doctest::Contains("target_sync"), std::invalid_argument);
}
