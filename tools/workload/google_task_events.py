#!/usr/bin/env python3
"""Converts Google cluster-data 2011 `task_events` tables into an mrtasim
workload CSV (docs/scenarios.md, "Workload files").

Usage: google_task_events.py PART.csv[.gz] [PART.csv[.gz] ...] > workload.csv

Input: the `task_events` table of the public trace ClusterData2011_2, in the
layout of "Google cluster-usage traces: format + schema" (C. Reiss,
J. Wilkes, J. L. Hellerstein, 2011, revised 2014): CSV without a header
row, 13 columns per event:

  1 timestamp (us)   2 missing info   3 job ID   4 task index   5 machine ID
  6 event type (0 SUBMIT, 1 SCHEDULE, 2 EVICT, 3 FAIL, 4 FINISH, 5 KILL,
    6 LOST, 7 UPDATE_PENDING, 8 UPDATE_RUNNING)
  7 user   8 scheduling class   9 priority (0..11)
  10 CPU request   11 memory request   12 disk space request
  13 different-machines restriction

The files are read in the order given (the trace's part files are in
timestamp order, and so must the events be). A task is (job ID, task
index). Output: one row per task that FINISHed, with

  arrival_us     its SUBMIT time, less the earliest such time of the output
                 (so the first task arrives at 0)
  cpu_request    the CPU request of that SUBMIT (or of an UPDATE_PENDING
                 after it), as the trace writes it (normalized units)
  memory_request the same for memory
  duration_us    FINISH time - the SCHEDULE time before it
  priority       the trace's priority, 0..11
  scheduling_class  0..3

sorted by arrival (then job ID, task index). A task that was evicted and
submitted again arrives at its last SUBMIT. Left out, and counted on
standard error: events of timestamp 0 (before the window) or 2^63 - 1
(after it), which make a task's arrival or duration unknown; lives of a
task that end in FAIL, KILL or LOST (counted per life: a task submitted
again may still finish, and is then kept), tasks that do not finish in the
files; tasks with a
missing or zero CPU or memory request (an mrtasim task needs both > 0).
Standard library only.
"""

import csv
import gzip
import sys

SUBMIT, SCHEDULE, EVICT, FAIL, FINISH, KILL, LOST, UPDATE_PENDING, UPDATE_RUNNING = range(9)
OUTSIDE = {0, 2 ** 63 - 1}  # before and after the trace window
HEADER = "arrival_us,cpu_request,memory_request,duration_us,priority,scheduling_class"


def open_table(path):
    if path.endswith(".gz"):
        return gzip.open(path, "rt", newline="")
    return open(path, newline="")


def convert(paths, out, err):
    tasks = {}  # (job, index) -> state of the task's current life
    done = []
    dropped = {"outside the window": 0, "lives ended by FAIL, KILL or LOST": 0,
               "missing or zero request": 0, "unfinished": 0}
    last_time = None
    for path in paths:
        with open_table(path) as table:
            for number, fields in enumerate(csv.reader(table), start=1):
                if len(fields) != 13:
                    raise SystemExit(f"{path}:{number}: expected 13 columns, found {len(fields)}")
                time, kind = int(fields[0]), int(fields[5])
                if time not in OUTSIDE:
                    if last_time is not None and time < last_time:
                        raise SystemExit(f"{path}:{number}: timestamp {time} is before {last_time}"
                                         " (the events must be in timestamp order)")
                    last_time = time
                key = (int(fields[2]), int(fields[3]))
                task = tasks.get(key)
                if kind == SUBMIT:
                    tasks[key] = {"submit": time, "schedule": None, "cpu": fields[9],
                                  "mem": fields[10], "priority": fields[8],
                                  "class": fields[7]}
                elif task is None:
                    continue  # submitted before these files
                elif kind == UPDATE_PENDING and task["schedule"] is None:
                    task["cpu"], task["mem"] = fields[9] or task["cpu"], fields[10] or task["mem"]
                    task["priority"] = fields[8] or task["priority"]
                elif kind == SCHEDULE:
                    task["schedule"] = time
                elif kind == EVICT:
                    task["schedule"] = None  # submitted again, or never finishes
                elif kind in (FAIL, KILL, LOST):
                    dropped["lives ended by FAIL, KILL or LOST"] += 1  # it may be submitted again
                    del tasks[key]
                elif kind == FINISH:
                    del tasks[key]
                    if task["schedule"] is None or OUTSIDE & {task["submit"], task["schedule"],
                                                             time}:
                        dropped["outside the window"] += 1
                        continue
                    try:
                        positive = float(task["cpu"]) > 0 and float(task["mem"]) > 0
                    except ValueError:
                        positive = False
                    if not positive:
                        dropped["missing or zero request"] += 1
                        continue
                    done.append((task["submit"], key, task["cpu"], task["mem"],
                                 time - task["schedule"], task["priority"], task["class"]))
    dropped["unfinished"] = len(tasks)
    done.sort(key=lambda t: (t[0], t[1]))
    origin = done[0][0] if done else 0
    out.write(f"# mrtasim workload from Google cluster-data 2011 task_events: {len(done)} tasks\n")
    out.write(HEADER + "\n")
    for submit, _, cpu, mem, duration, priority, klass in done:
        out.write(f"{submit - origin},{cpu},{mem},{duration},{priority},{klass}\n")
    err.write(f"{len(done)} tasks; left out: " +
              ", ".join(f"{count} {why}" for why, count in dropped.items()) + "\n")


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        sys.stdout.write(__doc__)
        return 0 if len(sys.argv) >= 2 else 2
    convert(sys.argv[1:], sys.stdout, sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
