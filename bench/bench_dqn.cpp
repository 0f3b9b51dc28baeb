// Speed of the DQN building blocks (docs/performance.md): one inference of
// the published 9-32-32-3 network, and one replay training step (sample 24
// from a full buffer of 2000, forward the target and the online network,
// backward, Adam). bench/torch_reference.py measures the same in PyTorch.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <random>

#include "nn/dqn_agent.hpp"
#include "nn/random.hpp"

namespace {

std::array<float, 9> random_state(std::mt19937_64& rng) {
  std::array<float, 9> s{};
  for (float& x : s) {
    x = static_cast<float>(mrta::nn::uniform_unit(rng));
  }
  return s;
}

void BM_DqnInference(benchmark::State& state) {
  std::mt19937_64 rng(1);
  mrta::nn::Mlp net({9, 32, 32, 3});
  net.init_glorot(rng);
  std::array<float, 9> s = random_state(rng);
  std::array<float, 3> q{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.data());
    net.forward(s.data(), q.data());
    benchmark::DoNotOptimize(q.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DqnInference);

void BM_DqnTrainStep(benchmark::State& state) {
  std::mt19937_64 rng(2);
  mrta::nn::DqnAgent agent(mrta::nn::DqnOptions{});  // the published defaults
  agent.init(rng);
  for (int i = 0; i < agent.options().replay_capacity; ++i) {
    const std::array<float, 9> s = random_state(rng);
    const std::array<float, 9> next = random_state(rng);
    agent.remember(s.data(), static_cast<int>(mrta::nn::uniform_below(rng, 3)),
                   static_cast<float>(mrta::nn::uniform_unit(rng)), next.data());
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(agent.train(rng));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DqnTrainStep);

}  // namespace
