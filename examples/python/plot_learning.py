#!/usr/bin/python3
"""The figure of docs/python.md ("Learning in PyTorch"): the learning curves of the C++ `dqn`
plugin, train_dqn_torch.py and train_pg_torch.py on the same traces of a
scenario (the baseline by default), beside each other, with the training
wall time of each.

Episode k of the PyTorch learners is replication k of the scenario's seed,
so it is the trace of the C++ runs' replication k: the C++ `dqn` learns
from scratch in every replication (one episode each), the PyTorch learners
keep learning from one episode to the next. L-Bound (`local`) on the same
traces is the reference. The PyTorch scripts run as subprocesses, one
after the other (their times are not shared with anything else this script
runs); their curves can be kept (--keep DIR) and drawn again without
running anything (--from DIR).

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/plot_learning.py \\
        --out docs/figures/python-learning.svg
"""
import argparse
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = HERE.parents[1]
# The colours of tools/plot (mrtasim report) for the plugins; the PyTorch
# learners take two of its spare ones.
COLOURS = {"local": "#4c72b0", "dqn": "#8172b3", "torch_dqn": "#dd8452", "torch_pg": "#55a868"}
LABELS = {"local": "local (L-Bound), C++", "dqn": "dqn plugin, C++ (from scratch each run)",
          "torch_dqn": "train_dqn_torch (per-robot DQN)",
          "torch_pg": "train_pg_torch (shared REINFORCE)"}
CPP_FILE, DQN_FILE, PG_FILE = "cpp.csv", "torch_dqn.csv", "torch_pg.csv"


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--scenario", default=str(SOURCE / "scenarios" / "baseline.toml"))
    p.add_argument("--seed", type=int, default=1, help="the traces' seed (the baseline's)")
    p.add_argument("--replications", type=int, default=20,
                   help="runs of the C++ dqn and local (replications 0..R-1)")
    p.add_argument("--dqn-episodes", type=int, default=5, help="episodes of train_dqn_torch")
    p.add_argument("--pg-episodes", type=int, default=20, help="episodes of train_pg_torch")
    p.add_argument("--out", default=str(SOURCE / "docs" / "figures" / "python-learning.svg"),
                   help="the figure (SVG; .png: a PNG preview)")
    p.add_argument("--keep", metavar="DIR", help="keep the curves' CSV files in DIR")
    p.add_argument("--from", dest="source", metavar="DIR",
                   help="draw the curves kept in DIR (by --keep) instead of running anything")
    args = p.parse_args()
    for name in ("replications", "dqn_episodes", "pg_episodes"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def cpp_curves(args, path):
    """The C++ dqn and local on replications 0..R-1, one job, in this
    process: per run, completed_window; the wall time is the mean of the R
    runs (all of them timed together, one after the other)."""
    import mrtasim

    scenario = mrtasim.Scenario.load(args.scenario)
    scenario.seed = args.seed
    rows = []
    # local is the reference of every episode of every learner.
    runs = {"dqn": args.replications,
            "local": max(args.replications, args.dqn_episodes, args.pg_episodes)}
    for allocator, replications in runs.items():
        wall, cpu = time.perf_counter(), time.process_time()
        result = mrtasim.run(scenario, allocators=[allocator], replications=replications,
                             jobs=1, contain_failures=False)
        wall = (time.perf_counter() - wall) / replications
        cpu = (time.process_time() - cpu) / replications
        for replication in range(replications):
            summary = result.summary(allocator, replication)
            rows.append({"allocator": allocator, "episode": replication,
                         "completed_window": summary["completed_window"], "cpu_s": cpu,
                         "wall_s": wall})
        print(f"{allocator}: {replications} runs, {wall:.3f} s each ({cpu:.3f} s CPU)",
              file=sys.stderr, flush=True)
    write_csv(path, ("allocator", "episode", "completed_window", "cpu_s", "wall_s"), rows)


def write_csv(path, columns, rows):
    with open(path, "w", newline="") as f:
        out = csv.DictWriter(f, columns)
        out.writeheader()
        out.writerows(rows)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def torch_curve(script, episodes, args, path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH"), str(HERE)) if p)
    command = [sys.executable, str(HERE / script), "--scenario", args.scenario,
               "--seed", str(args.seed), "--episodes", str(episodes), "--out", str(path)]
    print(" ".join(command[1:]), file=sys.stderr, flush=True)
    subprocess.run(command, env=env, check=True)


def draw(folder, args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np

    matplotlib.rcParams.update({"svg.hashsalt": "mrtasim", "font.size": 9,
                                "axes.titlesize": 10, "figure.facecolor": "white"})
    cpp = read_csv(os.path.join(folder, CPP_FILE))
    curves = {name: ([int(r["episode"]) for r in cpp if r["allocator"] == name],
                     [float(r["completed_window"]) for r in cpp if r["allocator"] == name],
                     [float(r["cpu_s"]) for r in cpp if r["allocator"] == name])
              for name in ("local", "dqn")}
    for name, file in (("torch_dqn", DQN_FILE), ("torch_pg", PG_FILE)):
        rows = read_csv(os.path.join(folder, file))
        curves[name] = ([int(r["episode"]) for r in rows],
                        [float(r["completed_window"]) for r in rows],
                        [float(r["cpu_s"]) for r in rows])

    fig = plt.figure(figsize=(11, 4.6), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=(1.7, 1))
    left, right = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    # The difference to local on the same trace: the traces' own variation
    # (local: about +-15 tasks) cancels out.
    reference = dict(zip(curves["local"][0], curves["local"][1]))
    left.axhline(0.0, color=COLOURS["local"], ls="--", lw=1.2, zorder=2,
                 label=f"{LABELS['local']}, n = {len(reference)}")
    for name in ("dqn", "torch_dqn", "torch_pg"):
        x, y, _ = curves[name]
        missing = [e for e in x if e not in reference]
        if missing:
            raise ValueError(f"{name}: no local run for episode {missing[0]}")
        gap = [v - reference[e] for e, v in zip(x, y)]
        left.plot(np.array(x) + 1, gap, marker="o", ms=3.5, lw=1.8, color=COLOURS[name],
                  label=f"{LABELS[name]}, n = {len(x)}", zorder=3)
    left.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    left.set_xlabel("episode = replication k of the seed (the same trace for every allocator)")
    left.set_ylabel("tasks completed in the window (cycles 300..799)\nminus local's on the "
                    "same trace")
    left.set_title("completions per episode, against L-Bound", fontsize=10)
    left.legend(fontsize=8, frameon=False, loc="lower right")

    names = ("dqn", "torch_pg", "torch_dqn")
    means = [float(np.mean(curves[n][2])) for n in names]
    bars = right.bar(range(len(names)), means, color=[COLOURS[n] for n in names], zorder=3)
    for bar, mean in zip(bars, means):
        right.annotate(f"{mean:.2f} s" if mean < 10 else f"{mean:.1f} s",
                       (bar.get_x() + bar.get_width() / 2, mean), ha="center", va="bottom",
                       fontsize=8, xytext=(0, 2), textcoords="offset points")
    right.set_yscale("log")
    right.set_xticks(range(len(names)), ["dqn plugin\n(C++)", "train_pg_torch", "train_dqn_torch"])
    right.set_ylabel("CPU time of one episode, learning included (s, log)")
    right.set_title("training time per episode (one thread), mean", fontsize=10)
    for ax in (left, right):
        ax.grid(color="#e5e5e5", zorder=0)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    fig.suptitle(f"{pathlib.Path(args.scenario).stem}: learning allocators in C++ and PyTorch",
                 fontsize=11)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = f"{args.out}.tmp"
    if args.out.endswith(".png"):  # a preview
        fig.savefig(tmp, format="png", dpi=120, metadata={"Software": None})
    else:
        fig.savefig(tmp, format="svg", metadata={"Date": None, "Creator": None})
    os.replace(tmp, args.out)
    plt.close(fig)
    print(f"wrote {args.out}", file=sys.stderr)


def main():
    args = parse()
    if args.source:
        draw(args.source, args)
        return
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.keep or scratch
        os.makedirs(folder, exist_ok=True)
        cpp_curves(args, os.path.join(folder, CPP_FILE))
        torch_curve("train_dqn_torch.py", args.dqn_episodes, args, os.path.join(folder, DQN_FILE))
        torch_curve("train_pg_torch.py", args.pg_episodes, args, os.path.join(folder, PG_FILE))
        draw(folder, args)


if __name__ == "__main__":
    try:
        main()
    except (OSError, subprocess.CalledProcessError, KeyError, ValueError) as error:
        sys.exit(f"error: {error}")
