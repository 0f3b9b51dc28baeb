#!/usr/bin/env python3
"""A SYNTHETIC stand-in for a Google cluster-data 2011 `task_events` table.

No real trace is shipped with mrtasim. This script writes a small table of
*made-up* task events in the layout of the public trace (ClusterData2011_2,
described in "Google cluster-usage traces: format + schema", C. Reiss,
J. Wilkes, J. L. Hellerstein, 2011, revised 2014), so that the converter
(google_task_events.py) can be run and tested on it exactly as on a part
file of the real trace. Nothing in it is measured: the distributions below
are chosen to load a 7-robot fleet of mrtasim to about the published
baseline's level. docs/scenarios.md, "A real task set", describes it.

Usage: synthetic_task_events.py [--seed N] [--seconds S] [--rate R] > part.csv

The 13 columns, no header row, as in the real files:
  1 timestamp (microseconds; 0 = before the trace window)
  2 missing info        3 job ID        4 task index     5 machine ID
  6 event type (0 SUBMIT, 1 SCHEDULE, 2 EVICT, 3 FAIL, 4 FINISH, 5 KILL,
    6 LOST, 7 UPDATE_PENDING, 8 UPDATE_RUNNING)
  7 user (hashed)       8 scheduling class (0..3)      9 priority (0..11)
  10 CPU request, 11 memory request, 12 disk space request (normalized to
     the largest machine)   13 different-machines restriction (0/1)

What it draws (every draw from random.Random(seed).random(), the one
generator whose sequence Python keeps stable across versions):
  - jobs arrive as a Poisson process of `rate` / 2 jobs per second over
    `seconds` seconds, from the real trace's start offset of 600 s;
  - a job has 1 + a geometric number of tasks (mean 2), one priority band
    (production 9..11: 20 %, middle 2..8: 50 %, free 0..1: 30 %), one
    scheduling class and one user;
  - a task's CPU request is one of 0.0125 .. 0.1 and its memory request one
    of 0.0078 .. 0.0932 (normalized units, as the trace's); it is
    scheduled 0..1 s after its submission (uniform) and runs a log-normal
    time (median 4 s, sigma 0.8, at most 60 s);
  - 90 % of tasks FINISH, 4 % FAIL, 4 % are KILLed, 2 % are EVICTed once,
    submitted again 0.5 s later and then finish;
  - a few tasks were submitted and scheduled before the window
    (timestamp 0) and finish inside it.
"""

import argparse
import math
import random
import sys

START_US = 600 * 1000 * 1000  # the real trace's events start 600 s in
CPU_REQUESTS = ["0.0125", "0.025", "0.03125", "0.05", "0.0625", "0.075", "0.1"]
MEM_REQUESTS = ["0.007774", "0.01553", "0.03106", "0.06213", "0.09319"]
SUBMIT, SCHEDULE, EVICT, FAIL, FINISH, KILL = 0, 1, 2, 3, 4, 5


class Draws:
    """Every distribution from random(): the only method whose sequence
    Python guarantees for a given seed."""

    def __init__(self, seed):
        self.rng = random.Random(seed)

    def unit(self):
        return self.rng.random()

    def below(self, n):
        return min(int(self.unit() * n), n - 1)

    def pick(self, items):
        return items[self.below(len(items))]

    def exponential(self, mean):
        return -mean * math.log(1.0 - self.unit())

    def lognormal(self, median, sigma):
        u1, u2 = self.unit(), self.unit()
        z = math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)
        return median * math.exp(sigma * z)


def user_name(draws):
    alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/"
    return "".join(draws.pick(alphabet) for _ in range(43)) + "="


def generate(seed, seconds, rate):
    draws = Draws(seed)
    events = []
    users = [user_name(draws) for _ in range(12)]
    job_id = 6000000000 + draws.below(100000000)
    end_us = START_US + seconds * 1000000

    def row(t, job, index, machine, kind, user, klass, priority, cpu, mem):
        disk = f"{draws.unit() * 0.001:.6f}" if kind == SUBMIT else ""
        constraint = "0" if kind == SUBMIT else ""
        events.append((t, job, index, kind,
                       [str(t), "", str(job), str(index), machine, str(kind), user,
                        str(klass), str(priority), cpu, mem, disk, constraint]))

    def job_tasks(first_us, before_window):
        nonlocal job_id
        job_id += 1 + draws.below(50)
        band = draws.unit()
        priority = (9 + draws.below(3) if band < 0.2 else
                    2 + draws.below(7) if band < 0.7 else draws.below(2))
        klass = draws.below(4)
        user = draws.pick(users)
        count = 1
        while draws.unit() < 0.5:
            count += 1
        for index in range(count):
            cpu = draws.pick(CPU_REQUESTS)
            mem = draws.pick(MEM_REQUESTS)
            machine = str(1000000 + draws.below(12500) * 317)
            duration = min(60.0, draws.lognormal(4.0, 0.8))
            if before_window:
                row(0, job_id, index, "", SUBMIT, user, klass, priority, cpu, mem)
                row(0, job_id, index, machine, SCHEDULE, user, klass, priority, cpu, mem)
                finish = first_us + int(duration * 1e6)
                row(finish, job_id, index, machine, FINISH, user, klass, priority, cpu, mem)
                continue
            submit = first_us + int(draws.unit() * 200000)
            scheduled = submit + int(draws.unit() * 1e6)
            row(submit, job_id, index, "", SUBMIT, user, klass, priority, cpu, mem)
            row(scheduled, job_id, index, machine, SCHEDULE, user, klass, priority, cpu, mem)
            outcome = draws.unit()
            ends = scheduled + int(duration * 1e6)
            if outcome < 0.90:
                row(ends, job_id, index, machine, FINISH, user, klass, priority, cpu, mem)
            elif outcome < 0.94:
                row(ends, job_id, index, machine, FAIL, user, klass, priority, cpu, mem)
            elif outcome < 0.98:
                row(ends, job_id, index, machine, KILL, user, klass, priority, cpu, mem)
            else:
                evicted = scheduled + int(duration * 0.5e6)
                again = evicted + 500000
                rescheduled = again + int(draws.unit() * 1e6)
                row(evicted, job_id, index, machine, EVICT, user, klass, priority, cpu, mem)
                row(again, job_id, index, "", SUBMIT, user, klass, priority, cpu, mem)
                other = str(1000000 + draws.below(12500) * 317)
                row(rescheduled, job_id, index, other, SCHEDULE, user, klass, priority, cpu, mem)
                finish = rescheduled + int(duration * 1e6)
                row(finish, job_id, index, other, FINISH, user, klass, priority, cpu, mem)

    for _ in range(5):
        job_tasks(START_US + int(draws.unit() * 5e6), True)
    t = START_US
    while True:
        t += int(draws.exponential(2.0 / rate) * 1e6)
        if t >= end_us:
            break
        job_tasks(t, False)
    # The real files are in timestamp order.
    events.sort(key=lambda e: (e[0], e[1], e[2], e[3]))
    return [e[4] for e in events]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--seconds", type=int, default=600, help="span of submissions")
    parser.add_argument("--rate", type=float, default=6.0, help="tasks per second (mean)")
    args = parser.parse_args()
    out = sys.stdout
    for fields in generate(args.seed, args.seconds, args.rate):
        out.write(",".join(fields) + "\n")


if __name__ == "__main__":
    main()
