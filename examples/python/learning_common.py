"""What the PyTorch examples (train_dqn_torch.py, train_pg_torch.py) share:
the command line, the episode's scenario, seeding, the per-robot reward
bookkeeping and the learning-curve CSV.

An episode is one run of the scenario through mrtasim.env.parallel_env.
Episode k (from 0) is replication k of the scenario's seed (`--seed`), so
with the default seed the episodes see the traces of `mrtasim run`'s
replications 0, 1, ... and can be compared with the C++ plugins run by
mrtasim.run on the same traces.
"""
import argparse
import csv
import math
import os
import pathlib
import sys
import time

# A shortened baseline for --quick: long enough for every robot's buffer to
# fill and train, short enough for the tests.
QUICK_SET = {"cycles": 60, "warmup": 20}
QUICK_EPISODES = 2

# The learning-curve columns every script writes; each adds its own after.
CURVE_COLUMNS = ("episode", "replication", "cycles", "decisions", "updates", "reward",
                 "completed_window", "failed_window", "invalid_actions", "learn_s", "cpu_s",
                 "wall_s", "total_s")


def default_scenario():
    """scenarios/baseline.toml of the source tree this file is in."""
    return str(pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "baseline.toml")


def parser(description, episodes):
    """The options both scripts take; each adds its learner's own."""
    p = argparse.ArgumentParser(description=description,
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--scenario", default=default_scenario(),
                   help="the scenario file whose runs are the episodes")
    p.add_argument("--episodes", type=positive, default=episodes,
                   help="episodes (runs of the scenario) to learn over; the learner keeps its "
                        "weights from one episode to the next")
    p.add_argument("--seed", type=int, default=1,
                   help="seed of the traces (episode k is replication k of this seed) and of "
                        "the learner (torch.manual_seed, numpy Generator)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario override, as `mrtasim run --set` (repeatable)")
    p.add_argument("--quick", action="store_true",
                   help=f"a short run for the tests: {QUICK_EPISODES} episodes of "
                        f"{QUICK_SET['cycles']} cycles (warm-up {QUICK_SET['warmup']})")
    p.add_argument("--threads", type=positive, default=1,
                   help="torch intra-op threads (the networks are tiny: more threads only add "
                        "synchronisation)")
    p.add_argument("--out", metavar="CSV", help="write the learning curve (one row per episode)")
    return p


def positive(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer (got {text})")
    return value


def import_torch():
    """torch, or an exit with a message that says how to get it."""
    try:
        import torch
    except ImportError as error:
        sys.exit(f"error: this example needs PyTorch ({error}); Debian: apt-get install "
                 "python3-torch")
    return torch


def make_env(args):
    """The environment of the episodes, the number of episodes and the
    cycles of one."""
    import mrtasim
    from mrtasim.env import parallel_env

    overrides = list(args.set)
    episodes = args.episodes
    if args.quick:
        overrides = [f"{k}={v}" for k, v in QUICK_SET.items()] + overrides
        episodes = QUICK_EPISODES
    scenario = mrtasim.Scenario.load(args.scenario, set=overrides or None)
    return parallel_env(scenario), episodes, scenario.cycles


def seed_everything(torch, seed, threads):
    """The learner's randomness: torch for the initial weights, a numpy
    Generator for every draw after (exploration, sampling, replay)."""
    import numpy as np

    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    return np.random.default_rng(seed)


class Rewards:
    """Each robot's reward since its last decision. The environment gives a
    reward in the step where its outcome is known (a transfer's after the
    answers), always before the robot's next decision, so the sum since the
    last decision is that decision's reward."""

    def __init__(self, agents):
        self.agents = list(agents)
        self.since = [0.0] * len(self.agents)
        self.total = 0.0

    def add(self, rewards):
        for i, agent in enumerate(self.agents):
            value = rewards[agent]
            if value:
                self.since[i] += value
                self.total += value

    def take(self, robot):
        value = self.since[robot]
        self.since[robot] = 0.0
        return value


class Clock:
    """An episode's times: wall clock, and this process's CPU time (what the
    episode cost when other work shares the cores)."""

    def __init__(self):
        self.wall = time.perf_counter()
        self.cpu = time.process_time()

    def times(self):
        return {"wall_s": time.perf_counter() - self.wall, "cpu_s": time.process_time() - self.cpu}


class Curve:
    """The learning curve: one row per episode, printed on stderr and kept
    for --out."""

    def __init__(self, extra_columns):
        self.columns = CURVE_COLUMNS + tuple(extra_columns)
        self.rows = []
        self.start = time.perf_counter()

    def add(self, row):
        row = dict(row, total_s=time.perf_counter() - self.start)
        missing = [c for c in self.columns if c not in row]
        if missing:
            raise KeyError(f"learning-curve row without {missing}")
        self.rows.append(row)
        print(f"episode {row['episode']}: {row['decisions']} decisions, "
              f"{row['updates']} updates, completed_window {row['completed_window']:g}, "
              f"failed_window {row['failed_window']:g}, reward {row['reward']:.1f}, "
              f"{row['wall_s']:.1f} s ({row['learn_s']:.1f} s learning, {row['cpu_s']:.1f} s CPU)",
              file=sys.stderr, flush=True)

    def write(self, path):
        if path is None:
            return
        tmp = f"{path}.tmp"
        with open(tmp, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(self.columns)
            for row in self.rows:
                out.writerow([format_value(row[c]) for c in self.columns])
        os.replace(tmp, path)


def format_value(value):
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a learning-curve value is not finite ({value})")
        return f"{value:.6g}"
    return str(value)


def summary_of(env, episode):
    """The finished episode's metrics (the environment's summary)."""
    summary = env.episode_summary()
    if summary is None:
        raise RuntimeError(f"episode {episode} did not finish (no summary)")
    return summary


def main_guard(run):
    """Runs `run()`; an error becomes one line on stderr and exit status 1."""
    try:
        run()
    except KeyboardInterrupt:
        sys.exit(130)
    except Exception as error:  # noqa: BLE001 - one line, non-zero exit
        print(f"error: {type(error).__name__}: {error}", file=sys.stderr)
        sys.exit(1)


def network(torch, inputs, hidden, outputs):
    """inputs-hidden...-outputs, ReLU between layers, linear outputs;
    Glorot-uniform weights and zero biases, as the dqn plugin's (drawn from
    torch's generator, seeded by torch.manual_seed)."""
    sizes = (inputs,) + tuple(hidden) + (outputs,)
    layers = []
    for i in range(len(sizes) - 1):
        linear = torch.nn.Linear(sizes[i], sizes[i + 1])
        torch.nn.init.xavier_uniform_(linear.weight)
        torch.nn.init.zeros_(linear.bias)
        layers += [linear, torch.nn.ReLU()]
    return torch.nn.Sequential(*layers[:-1])
