#!/usr/bin/env python3
"""Throughput of the PettingZoo environment (mrtasim.env.parallel_env).

A random policy (uniform over the acting agent's action mask) plays whole
episodes of scenarios/baseline.toml at each fleet size of --robots; the
arrival wave is the baseline's 2..12 tasks per cycle scaled by robots / 7,
so that 70 robots see 20..120. Every step has exactly one acting agent (the
environment's docstring), so:

  steps/s        env.step() calls per second (resets included in the time)
  agent-steps/s  steps/s x agents (PettingZoo's convention: every live
                 agent takes part in every step)
  decisions/s    actions that reached the simulation per second; one per
                 step, so the same figure as steps/s

The rates are per second of wall-clock time, the medians of the
repetitions; "cpu" is the process's CPU time over the wall time (below 1:
the machine gave the core to someone else) and "agent-steps/cpu s" the rate
per second of CPU time, the steadier figure on a shared machine. Run it on one core:

  PYTHONPATH=build/release/python taskset -c 0 /usr/bin/python3 bench/python_env.py

Exits with status 2 when mrtasim cannot be imported.
"""

import argparse
import random
import time

from bench_common import BASELINE, shown, import_mrtasim, median, print_rows

BASE_ROBOTS, BASE_MIN, BASE_MAX = 7, 2, 12  # scenarios/baseline.toml


def overrides(robots, cycles):
    scale = robots / BASE_ROBOTS
    values = {"robots": robots, "tasks.min_per_cycle": round(BASE_MIN * scale),
              "tasks.max_per_cycle": round(BASE_MAX * scale)}
    if cycles is not None:
        values["cycles"] = cycles
        values["warmup"] = min(cycles - 1, cycles // 3)
    return values


def play(env, seed, all_actions):
    """One episode under the random policy; returns its steps."""
    rng = random.Random(seed)
    observations, _ = env.reset(seed=seed)
    steps = 0
    while env.agents:
        agent = env.acting_agent()
        mask = observations[agent]["action_mask"].tolist()
        valid = [a for a in (0, 1, 2) if mask[a]]  # postpone (2) is always valid
        action = valid[int(rng.random() * len(valid))]
        if all_actions:  # a generic PettingZoo loop: every live agent acts
            actions = dict.fromkeys(env.agents, 2)
            actions[agent] = action
        else:  # the others' actions are ignored anyway
            actions = {agent: action}
        observations = env.step(actions)[0]
        steps += 1
    return steps


def measure(mrtasim, args, robots):
    env = mrtasim.env.parallel_env(args.scenario, set=overrides(robots, args.cycles),
                                   max_steps=args.max_steps or None)
    agents = len(env.possible_agents)
    play(env, args.seed, args.all_actions)  # warm the caches and the allocator
    walls, cpus, steps = [], [], None
    for _ in range(args.repetitions):
        wall, cpu = time.perf_counter(), time.process_time()
        n = sum(play(env, args.seed, args.all_actions) for _ in range(args.episodes))
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
        if steps is not None and n != steps:
            raise RuntimeError(f"the same episodes took {steps} and then {n} steps")
        steps = n
    env.close()
    wall, cpu = median(walls), median(cpus)
    return {"robots": robots, "agents": agents, "steps": steps, "wall_s": wall,
            "cpu_share": cpu / wall, "us_per_step": 1e6 * wall / steps,
            "cpu_us_per_step": 1e6 * cpu / steps, "steps_per_s": steps / wall,
            "agent_steps_per_s": steps * agents / wall, "decisions_per_s": steps / wall,
            "agent_steps_per_cpu_s": steps * agents / cpu, "walls_s": walls, "cpus_s": cpus}


def main():
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="Figures and how to read them: docs/performance.md, \"The Python front door\".")
    parser.add_argument("--scenario", default=str(BASELINE),
                        help="default: the repository's scenarios/baseline.toml")
    parser.add_argument("--robots", default="7,70",
                        help="comma-separated fleet sizes (default: %(default)s)")
    parser.add_argument("--repetitions", type=int, default=5, help="default: %(default)s")
    parser.add_argument("--episodes", type=int, default=1,
                        help="episodes per repetition (default: %(default)s)")
    parser.add_argument("--cycles", type=int, default=None,
                        help="cycles of an episode (default: the scenario's)")
    parser.add_argument("--max-steps", type=int, default=300_000,
                        help="truncate an episode after this many steps, 0: never (default: "
                             "%(default)s; a 7-robot baseline episode has about 38,000, a "
                             "70-robot one about 2.5 million)")
    parser.add_argument("--seed", type=int, default=1,
                        help="the episodes' seed and the policy's (default: %(default)s)")
    parser.add_argument("--all-actions", action="store_true",
                        help="give every live agent an action, not only the acting one")
    parser.add_argument("--json", action="store_true", help="JSON instead of a table")
    args = parser.parse_args()
    if args.repetitions < 1 or args.episodes < 1 or args.max_steps < 0:
        parser.error("--repetitions and --episodes must be at least 1, --max-steps at least 0")
    mrtasim = import_mrtasim("python_env.py")
    rows = [measure(mrtasim, args, int(r)) for r in args.robots.split(",")]
    columns = [("agents", "agents", "{}"), ("steps", "steps", "{}"),
               ("wall_s", "wall s", "{:.3f}"), ("cpu_share", "cpu", "{:.2f}"),
               ("us_per_step", "us/step", "{:.2f}"),
               ("cpu_us_per_step", "cpu us/step", "{:.2f}"), ("steps_per_s", "steps/s", "{:,.0f}"),
               ("agent_steps_per_s", "agent-steps/s", "{:,.0f}"),
               ("decisions_per_s", "decisions/s", "{:,.0f}"),
               ("agent_steps_per_cpu_s", "agent-steps/cpu s", "{:,.0f}")]
    meta = {"scenario": shown(args.scenario), "max_steps": args.max_steps,
            "repetitions": args.repetitions, "episodes": args.episodes, "seed": args.seed,
            "all_actions": args.all_actions,
            "statistic": "median wall time of the repetitions"}
    print_rows(rows, columns, args.json, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
