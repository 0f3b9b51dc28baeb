#!/usr/bin/env python3
"""The scaling figures of docs/performance.md: time and memory against the
fleet and against the horizon, log-log, with their fitted slopes.

Both come from one call of Google Benchmark's BM_Fleet/<allocator>/<robots>
and BM_Horizon/<allocator>/<cycles> (bench/bench_main.cpp), medians of
--repetitions: time is the run's CPU time in process, memory the counter
`run_peak_mib`, the resident memory the runs add at their peak over what
the process held before them (the scenario and the trace drawn once;
bench/resident.hpp). So memory is what a run holds: the tasks alive, the
robots and areas, the per-cycle records.

Writes OUT/scaling.csv (one row per benchmark) and OUT/scaling.png, and
prints the slopes. Pin it to one core for figures
that compare:

    taskset -c 1 /usr/bin/python3 bench/scaling.py --out docs/performance

Exit status: 0 done, 1 the benchmark failed, 2 bad arguments, a missing
binary or no matplotlib (nothing measured).
"""

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
ALLOCATORS = ("local", "auction", "central")
FLEET = (7, 70, 700, 7_000, 70_000)
FLEET_CYCLES = 100  # bench/bench_main.cpp, kFleetCycles
FLEET_CACHED = 7_000  # the largest fleet whose tasks alive stay near the caches' size
CYCLE_RECORD_BYTES = 208  # sizeof(mrta::CycleRecord), core/include/mrta/results.hpp


def slope(points):
    """Least-squares slope of log(y) against log(x)."""
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def run_benchmarks(bench, repetitions, max_robots):
    """{(kind, allocator, size): median CPU seconds} and the same of the
    median added peak resident MiB, from one benchmark call."""
    sizes = "|".join(str(r) for r in FLEET if r <= max_robots)
    pattern = f"^BM_(Fleet/({'|'.join(ALLOCATORS)})/({sizes})|Horizon/({'|'.join(ALLOCATORS)})/[0-9]+)$"
    command = [str(bench), f"--benchmark_filter={pattern}", "--benchmark_format=json",
               f"--benchmark_repetitions={repetitions}", "--benchmark_report_aggregates_only=true"]
    print("running:", " ".join(command), file=sys.stderr, flush=True)
    done = subprocess.run(command, stdout=subprocess.PIPE, check=False, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{bench.name} exited with {done.returncode}")
    medians, memory = {}, {}
    entries = json.loads(done.stdout)["benchmarks"]
    # One repetition reports no aggregates: its single run is the median.
    wanted = "median" if repetitions > 1 else None
    for entry in entries:
        if entry.get("aggregate_name") != wanted:
            continue
        kind, allocator, size = entry["run_name"].split("/")
        unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[entry["time_unit"]]
        key = (kind.removeprefix("BM_").lower(), allocator, int(size))
        medians[key] = entry["cpu_time"] * unit
        if "run_peak_mib" in entry:
            memory[key] = entry["run_peak_mib"]
    return medians, memory


def write_csv(path, times, memory):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(["kind", "allocator", "size", "cpu_s", "run_peak_mib"])
        for key in sorted(times):
            writer.writerow([*key, f"{times[key]:.6g}", f"{memory.get(key, float('nan')):.4g}"])


def read_csv(path):
    times, memory = {}, {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["kind"], row["allocator"], int(row["size"]))
            times[key] = float(row["cpu_s"])
            if not math.isnan(float(row["run_peak_mib"])):
                memory[key] = float(row["run_peak_mib"])
    return times, memory


def series(values, kind, allocator):
    """(size, value) in size order; a value of 0 (less than a page added)
    has no place on a log scale."""
    return sorted((size, value) for (k, a, size), value in values.items()
                  if k == kind and a == allocator and value > 0)


def draw(out, times, memory):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rss = memory
    panels = [("fleet", times, "CPU time per run (s)", f"robots ({FLEET_CYCLES} cycles, 1 task per robot per cycle)"),
              ("fleet", rss, "resident memory added at the peak (MiB)", f"robots ({FLEET_CYCLES} cycles, 1 task per robot per cycle)"),
              ("horizon", times, "CPU time per run (s)", "cycles (baseline, 7 robots)"),
              ("horizon", rss, "resident memory added at the peak (MiB)", "cycles (baseline, 7 robots)")]
    figure, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    slopes = []
    for axis, (kind, values, ylabel, xlabel) in zip(axes.flat, panels):
        for allocator, marker in zip(ALLOCATORS, "osD"):
            points = series(values, kind, allocator)
            if len(points) < 2:
                continue
            fitted = slope(points)
            what = "time" if values is times else "memory"
            slopes.append((kind, what, allocator, fitted, points[0][0], points[-1][0]))
            label = f"{allocator} (slope {fitted:.2f}"
            below = [p for p in points if p[0] <= FLEET_CACHED]
            if kind == "fleet" and 2 <= len(below) < len(points):
                part = slope(below)
                slopes.append((kind, what, allocator, part, below[0][0], below[-1][0]))
                label += f"; {part:.2f} up to {below[-1][0]:,}"
            axis.plot([p[0] for p in points], [p[1] for p in points], marker=marker,
                      label=label + ")")
        if values is times:
            # Linear for reference, through the smallest `local` point.
            points = series(values, kind, "local")
            if points:
                x0, y0 = points[0]
                xs = [p[0] for p in points]
                axis.plot(xs, [y0 * x / x0 for x in xs], color="grey", linestyle=":",
                          label="slope 1")
        if kind == "horizon" and values is not times:
            # What the per-cycle records take (kept for the outputs): the
            # whole of a run's added memory at this fleet size.
            points = series(values, kind, "local")
            xs = [p[0] for p in points]
            axis.plot(xs, [x * CYCLE_RECORD_BYTES / 2**20 for x in xs], color="grey",
                      linestyle=":", label=f"per-cycle records ({CYCLE_RECORD_BYTES} B a cycle)")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel(xlabel)
        axis.set_ylabel(ylabel)
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
    axes[0][0].set_title("time against the fleet (BM_Fleet)")
    axes[0][1].set_title("memory against the fleet (BM_Fleet)")
    axes[1][0].set_title("time against the horizon (BM_Horizon)")
    axes[1][1].set_title("memory against the horizon (BM_Horizon)")
    figure.tight_layout()
    figure.savefig(out / "scaling.png", dpi=110)
    plt.close(figure)
    return slopes


def main():
    parser = argparse.ArgumentParser(
        description="Time and memory against robots and cycles (docs/performance.md).")
    parser.add_argument("--bench", default=ROOT / "build/release/bin/mrtasim_bench", type=pathlib.Path,
                        help="the benchmark binary (default: %(default)s)")
    parser.add_argument("--repetitions", type=int, default=3,
                        help="benchmark repetitions per size, the median kept (default: 3)")
    parser.add_argument("--max-robots", type=int, default=FLEET[-1],
                        help="the largest fleet measured (default: %(default)s)")
    parser.add_argument("--out", default=ROOT / "docs/performance", type=pathlib.Path,
                        help="where scaling.csv and the figures go (default: %(default)s)")
    parser.add_argument("--plot-only", action="store_true",
                        help="draw the figures from OUT/scaling.csv without measuring")
    args = parser.parse_args()
    try:
        import matplotlib  # noqa: F401 - drawn with it at the end
    except ImportError:
        print("scaling.py: matplotlib is not installed for this Python (Debian: "
              "python3-matplotlib, /usr/bin/python3); nothing measured", file=sys.stderr)
        return 2
    if args.repetitions < 1:
        parser.error("--repetitions must be at least 1")
    if args.max_robots < FLEET[1]:
        parser.error(f"--max-robots must be at least {FLEET[1]} (two fleet sizes)")
    if not args.plot_only:
        if not args.bench.is_file():
            print(f"scaling.py: {args.bench} not found (build the release tree first); nothing "
                  "measured", file=sys.stderr)
            return 2
    args.out.mkdir(parents=True, exist_ok=True)
    table = args.out / "scaling.csv"
    if args.plot_only:
        if not table.is_file():
            print(f"scaling.py: {table} not found; nothing drawn", file=sys.stderr)
            return 2
        times, memory = read_csv(table)
    else:
        try:
            times, memory = run_benchmarks(args.bench, args.repetitions, args.max_robots)
        except RuntimeError as error:
            print(f"scaling.py: {error}", file=sys.stderr)
            return 1
        write_csv(table, times, memory)
    for kind, what, allocator, fitted, low, high in draw(args.out, times, memory):
        print(f"{kind:8} {what:7} {allocator:8} slope {fitted:.3f} over {low}..{high}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
