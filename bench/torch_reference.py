#!/usr/bin/env python3
"""PyTorch reference for the two DQN benchmarks of mrtasim_bench.

Measures, on one thread, the same two operations as BM_DqnInference and
BM_DqnTrainStep (bench/bench_dqn.cpp):

  inference   one 9-input state through the 9-32-32-3 network -> 3 Q-values
  train step  one replay step: sample 24 of a full buffer of 2000 without
              replacement, forward the target and the online network,
              y = r + gamma * max Q_target(s'), MSE on the taken action,
              backward, one Adam step (lr 0.001, betas 0.9/0.999, eps 1e-7),
              target synchronised after every step (target_sync = 1)

and prints the median of several repetitions in microseconds, like the
figures docs/performance.md compares. Run it with `taskset -c 0` for one core.
Exits with status 2 and a message when PyTorch is not installed (Debian:
python3-torch).
"""

import argparse
import statistics
import sys
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0,
                        help="minimum time of one repetition")
    args = parser.parse_args()

    try:
        import torch
    except ImportError:
        print("torch_reference.py: PyTorch is not installed (Debian package python3-torch); "
              "nothing measured", file=sys.stderr)
        return 2

    torch.set_num_threads(1)
    torch.manual_seed(1)

    def network() -> "torch.nn.Module":
        net = torch.nn.Sequential(
            torch.nn.Linear(9, 32), torch.nn.ReLU(),
            torch.nn.Linear(32, 32), torch.nn.ReLU(),
            torch.nn.Linear(32, 3))
        for layer in net:
            if isinstance(layer, torch.nn.Linear):  # Glorot-uniform, zero biases
                torch.nn.init.xavier_uniform_(layer.weight)
                torch.nn.init.zeros_(layer.bias)
        return net

    online = network()
    target = network()
    target.load_state_dict(online.state_dict())
    optimiser = torch.optim.Adam(online.parameters(), lr=0.001, betas=(0.9, 0.999), eps=1e-7)
    gamma = 0.5
    capacity, batch = 2000, 24
    states = torch.rand(capacity, 9)
    next_states = torch.rand(capacity, 9)
    actions = torch.randint(0, 3, (capacity,))
    rewards = torch.rand(capacity)
    one_state = torch.rand(1, 9)

    def infer() -> None:
        with torch.no_grad():
            online(one_state)

    def train_step() -> None:
        index = torch.randperm(capacity)[:batch]  # without replacement
        with torch.no_grad():
            y = rewards[index] + gamma * target(next_states[index]).max(dim=1).values
        q = online(states[index]).gather(1, actions[index].unsqueeze(1)).squeeze(1)
        loss = torch.mean((q - y) ** 2)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        target.load_state_dict(online.state_dict())

    def measure(operation) -> float:
        for _ in range(100):  # warm up
            operation()
        samples = []
        for _ in range(args.repetitions):
            count, start = 0, time.perf_counter()
            while True:
                operation()
                count += 1
                elapsed = time.perf_counter() - start
                if elapsed >= args.seconds:
                    break
            samples.append(elapsed / count * 1e6)
        return statistics.median(samples)

    print(f"torch {torch.__version__}, 1 thread, median of {args.repetitions}")
    print(f"inference   {measure(infer):10.2f} us")
    print(f"train step  {measure(train_step):10.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
