#!/usr/bin/env python3
"""Cost per robot turn of allocators written in Python against the C++
plugins they rewrite: examples/python/local.py against `local`, and
examples/python/auction.py against `auction`.

Each repetition runs the scenario once with the C++ plugin and once with
the Python class under the plugin's name (so the same random streams, and
the same summary: checked), in this process, one thread:

  mrtasim.run(scenario, allocators=[(name, Class)], replications=1, jobs=1,
              contain_failures=False)

The cost per robot turn is the run's wall time over cycles x robots (every
robot has one turn per cycle; an auction's answers are inside the turn of
the robot that offers); "extra" is the Python run's cost minus the C++
run's, the allocator's share alone, since the rest of the run (the trace,
the world, the metrics) is the same work; "extra cpu" is the same from the
process's CPU time, the steadier figure on a shared machine. Run it on one
core:

  PYTHONPATH=build/release/python taskset -c 0 /usr/bin/python3 bench/python_allocators.py

Exits with status 2 when mrtasim cannot be imported.
"""

import argparse
import sys
import time

from bench_common import BASELINE, shown, ROOT, import_mrtasim, median, print_rows

# name of the C++ plugin -> (module of examples/python, class)
PAIRS = {"local": ("local", "Local"), "auction": ("auction", "Auction")}


def timed_run(mrtasim, scenario, allocator):
    """(wall s, CPU s of the process, summary) of one run."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = mrtasim.run(scenario, allocators=[allocator], replications=1, jobs=1,
                         contain_failures=False)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    if result.failures:
        raise RuntimeError(f"{allocator}: {result.failures[0]['message']}")
    return wall, cpu, result.summary(result.allocators[0], 0)


def measure(mrtasim, scenario, name, repetitions):
    sys.path.insert(0, str(ROOT / "examples" / "python"))
    module_name, class_name = PAIRS[name]
    python_class = getattr(__import__(module_name), class_name)
    turns = scenario.cycles * scenario.robots
    native, python, native_cpu, python_cpu = [], [], [], []
    for allocator in (name, (name, python_class)):  # warm-up
        timed_run(mrtasim, scenario, allocator)
    for _ in range(repetitions):  # alternated: both see the machine's same periods
        wall, cpu, native_summary = timed_run(mrtasim, scenario, name)
        native.append(wall)
        native_cpu.append(cpu)
        wall, cpu, python_summary = timed_run(mrtasim, scenario, (name, python_class))
        python.append(wall)
        python_cpu.append(cpu)
        if python_summary != native_summary:
            raise RuntimeError(f"{module_name}.{class_name} did not give {name}'s summary")
    native_s, python_s = median(native), median(python)
    return {"allocator": name, "python": f"{module_name}.{class_name}", "turns": turns,
            "native_ms": 1e3 * native_s, "python_ms": 1e3 * python_s,
            "native_us_per_turn": 1e6 * native_s / turns,
            "python_us_per_turn": 1e6 * python_s / turns,
            "extra_us_per_turn": 1e6 * (python_s - native_s) / turns,
            "ratio": python_s / native_s,
            "extra_cpu_us_per_turn": 1e6 * (median(python_cpu) - median(native_cpu)) / turns,
            "native_walls_s": native, "python_walls_s": python, "native_cpus_s": native_cpu,
            "python_cpus_s": python_cpu}


def main():
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="Figures and how to read them: docs/performance.md, \"The Python front door\".")
    parser.add_argument("--scenario", default=str(BASELINE),
                        help="default: the repository's scenarios/baseline.toml")
    parser.add_argument("--allocators", default="local,auction",
                        help="comma-separated, of " + ", ".join(PAIRS) + " (default: %(default)s)")
    parser.add_argument("--repetitions", type=int, default=5, help="default: %(default)s")
    parser.add_argument("--json", action="store_true", help="JSON instead of a table")
    args = parser.parse_args()
    names = args.allocators.split(",")
    unknown = [n for n in names if n not in PAIRS]
    if unknown or args.repetitions < 1:
        parser.error(f"unknown allocator {unknown[0]}" if unknown else "--repetitions >= 1")
    mrtasim = import_mrtasim("python_allocators.py")
    scenario = mrtasim.Scenario.load(args.scenario)
    rows = [measure(mrtasim, scenario, name, args.repetitions) for name in names]
    columns = [("allocator", "allocator", "{}"), ("python", "python", "{}"),
               ("turns", "turns", "{}"), ("native_ms", "C++ ms", "{:.1f}"),
               ("python_ms", "Python ms", "{:.1f}"),
               ("native_us_per_turn", "C++ us/turn", "{:.2f}"),
               ("python_us_per_turn", "Python us/turn", "{:.2f}"),
               ("extra_us_per_turn", "extra us/turn", "{:.2f}"), ("ratio", "ratio", "{:.1f}"),
               ("extra_cpu_us_per_turn", "extra cpu us/turn", "{:.2f}")]
    meta = {"scenario": shown(args.scenario), "repetitions": args.repetitions,
            "statistic": "median wall time of the repetitions, one run each"}
    print_rows(rows, columns, args.json, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
