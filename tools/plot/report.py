#!/usr/bin/python3
"""Figures and an HTML page from an mrtasim result directory.

    report.py DIR [--compare OTHER_DIR] [--out OUT_DIR] [--scenario FILE] [--x KEY]

DIR holds what `mrtasim run` wrote: summary.json and cycles.csv, and, for a
replicated run, aggregate.csv (means and 95 % confidence intervals over the
runs). Or it is what `mrtasim sweep` wrote (it has sweep.toml, and
aggregate.csv per point, allocator and metric): then each main metric is
drawn against a varied key (--x), one line per allocator with its 95 %
confidence band. The figures (PNG and SVG) and index.html are written into
OUT_DIR (default DIR), each atomically (a temporary file renamed into place).

Exit status: 0 success, 1 bad or missing input or a write failure (the
message names the file, and the key or column), 2 bad command line.
Only the standard library, numpy and matplotlib are used (Debian:
python3-matplotlib). See docs/figures.md.
"""

import argparse
import csv
import html
import json
import math
import os
import sys
import tempfile

PROG = "report.py"

PRIORITIES = ("1", "2", "3")
PRIORITY_NAMES = {"1": "priority 1 (high)", "2": "priority 2", "3": "priority 3 (low)"}

# Metrics the figures need, with where a single run's value is in
# summary.json (under allocators.<name>.window).
SUMMARY_PATHS = {
    "completed_1": ("completed", "1"),
    "completed_2": ("completed", "2"),
    "completed_3": ("completed", "3"),
    "failed_1": ("failed", "1"),
    "failed_2": ("failed", "2"),
    "failed_3": ("failed", "3"),
    "cpu_payload": ("load", "cpu_payload"),
    "cpu_overhead": ("load", "cpu_overhead"),
    "mem_payload": ("load", "mem_payload"),
    "mem_overhead": ("load", "mem_overhead"),
    "transfers_succeeded": ("transfers", "succeeded"),
    "transfers_failed": ("transfers", "failed"),
}
# Shown in the table when present; never required.
OPTIONAL_SUMMARY_PATHS = {
    "own_wins": ("transfers", "own_wins"),
    "preemptions": ("preemptions",),
    "messages": ("messages",),
    "invalid_actions": ("invalid_actions",),
}
REQUIRED_METRICS = tuple(SUMMARY_PATHS)
OPTIONAL_METRICS = tuple(OPTIONAL_SUMMARY_PATHS)

CYCLE_COLUMNS = ("allocator", "cycle", "completed_1", "completed_2", "completed_3",
                 "transfers_succeeded", "transfers_failed")
CYCLE_NUMERIC = ("completed_1", "completed_2", "completed_3", "transfers_succeeded",
                 "transfers_failed")
AGGREGATE_COLUMNS = ("allocator", "metric", "n", "mean", "ci95_low", "ci95_high")

# Fixed colours for the known allocators, so that a name has the same colour
# in every figure and every report; other names take the remaining ones.
KNOWN_COLOURS = {
    "local": "#4c72b0",
    "auction": "#dd8452",
    "pauction": "#55a868",
    "central": "#c44e52",
    "dqn": "#8172b3",
}
SPARE_COLOURS = ("#937860", "#da8bc3", "#8c8c8c", "#ccb974", "#64b5cd", "#1f77b4",
                 "#ff7f0e", "#2ca02c", "#d62728", "#9467bd")
DIRECTORY_COLOURS = ("#4c72b0", "#dd8452")


class ReportError(Exception):
    """Bad input or a failed write: the message names the file."""


# ---------------------------------------------------------------- reading


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except FileNotFoundError:
        raise ReportError(f"{path}: not found (is this an mrtasim result directory?)")
    except json.JSONDecodeError as e:
        raise ReportError(f"{path}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}")
    except (OSError, UnicodeDecodeError) as e:
        raise ReportError(f"{path}: cannot read: {e}")


def get_key(obj, keys, path, where):
    """obj[keys[0]][keys[1]]...; a missing key is an error naming it."""
    for i, key in enumerate(keys):
        if not isinstance(obj, dict) or key not in obj:
            dotted = ".".join(([where] if where else []) + list(keys[:i + 1]))
            raise ReportError(f"{path}: missing key '{dotted}'")
        obj = obj[key]
    return obj


def as_number(value, path, what):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ReportError(f"{path}: '{what}' is not a number: {value!r}")
    return float(value)


def parse_float(text, path, line, column, allow_empty=False):
    text = (text or "").strip()
    if text == "" and allow_empty:
        return None
    try:
        value = float(text)
    except ValueError:
        raise ReportError(f"{path}:{line}: column '{column}' is not a number: {text!r}")
    if math.isnan(value):
        if allow_empty:
            return None
        raise ReportError(f"{path}:{line}: column '{column}' is not a number: {text!r}")
    return value


def open_csv(path, required):
    """(rows iterator, file, header) with every required column present."""
    try:
        f = open(path, encoding="utf-8", newline="")
    except FileNotFoundError:
        raise ReportError(f"{path}: not found")
    except OSError as e:
        raise ReportError(f"{path}: cannot read: {e}")
    reader = csv.reader(f)
    try:
        header = next(reader)
    except StopIteration:
        f.close()
        raise ReportError(f"{path}: empty file (no header line)")
    except (csv.Error, UnicodeDecodeError) as e:
        f.close()
        raise ReportError(f"{path}:1: cannot parse the header: {e}")
    header = [h.strip() for h in header]
    missing = [c for c in required if c not in header]
    if missing:
        f.close()
        raise ReportError(f"{path}: missing column{'s' if len(missing) > 1 else ''} "
                          + ", ".join(f"'{c}'" for c in missing))
    return reader, f, header


def read_rows(path, required):
    """Every row of a CSV file as a dict, with its line number."""
    reader, f, header = open_csv(path, required)
    rows = []
    with f:
        try:
            for row in reader:
                if not row or (len(row) == 1 and not row[0].strip()):
                    continue
                if len(row) != len(header):
                    raise ReportError(f"{path}:{reader.line_num}: {len(row)} fields, "
                                      f"the header has {len(header)}")
                rows.append((reader.line_num, dict(zip(header, row))))
        except (csv.Error, UnicodeDecodeError) as e:
            raise ReportError(f"{path}:{reader.line_num}: cannot parse: {e}")
    return rows


class Value:
    """A metric of an allocator: a mean and, when replicated, its 95 % CI."""

    def __init__(self, mean, low=None, high=None, n=1):
        self.mean = mean
        self.low = low
        self.high = high
        self.n = n

    @property
    def has_ci(self):
        return self.low is not None and self.high is not None


class Result:
    """One result directory."""

    def __init__(self, directory):
        self.directory = directory
        self.summary_path = os.path.join(directory, "summary.json")
        self.cycles_path = os.path.join(directory, "cycles.csv")
        self.aggregate_path = os.path.join(directory, "aggregate.csv")
        # With several replications, cycles_all.csv has every replication's
        # rows (cycles.csv only replication 0's): the curves average them.
        all_cycles = os.path.join(directory, "cycles_all.csv")
        if os.path.exists(all_cycles):
            self.cycles_path = all_cycles
        if not os.path.isdir(directory):
            raise ReportError(f"{directory}: not a directory")
        self.summary = read_json(self.summary_path)
        if not isinstance(self.summary, dict):
            raise ReportError(f"{self.summary_path}: not a JSON object")
        self.meta = {k: self.summary.get(k) for k in
                     ("scenario", "seed", "cycles", "warmup", "robots", "areas", "range",
                      "mrtasim_version")}
        self.scenario = str(self.summary.get("scenario") or os.path.basename(
            os.path.normpath(directory)))
        self.errors = self.summary.get("errors") or {}
        if not isinstance(self.errors, dict):
            self.errors = {}
        allocators = get_key(self.summary, ("allocators",), self.summary_path, "")
        if not isinstance(allocators, dict):
            raise ReportError(f"{self.summary_path}: 'allocators' is not an object")
        self.timing = {}
        for name, entry in allocators.items():
            timing = entry.get("decision_time_us") if isinstance(entry, dict) else None
            if isinstance(timing, dict) and isinstance(timing.get("mean"), (int, float)):
                self.timing[name] = float(timing["mean"])
        if os.path.exists(self.aggregate_path):
            self.source = self.aggregate_path
            self.allocators, self.values = self._read_aggregate()
        elif isinstance(self.summary.get("aggregate"), dict):
            self.source = self.summary_path + " (aggregate)"
            self.allocators, self.values = self._read_summary_aggregate()
        else:
            self.source = self.summary_path
            self.allocators, self.values = self._read_summary(allocators)
        if not self.allocators:
            raise ReportError(f"{self.source}: no allocator results")
        self.replicated = any(v.has_ci for a in self.values.values() for v in a.values())
        self.runs = max((v.n for a in self.values.values() for v in a.values()), default=1)
        replications = self.summary.get("replications")
        if isinstance(replications, int) and not isinstance(replications, bool):
            self.runs = max(self.runs, replications)
        self.cycles = self._read_cycles()
        self.warmup = self.meta.get("warmup")
        if not isinstance(self.warmup, (int, float)) or isinstance(self.warmup, bool):
            self.warmup = None

    def _read_summary(self, allocators):
        names, values = [], {}
        for name, entry in allocators.items():
            where = f"allocators.{name}"
            window = get_key(entry, ("window",), self.summary_path, where)
            values[name] = {}
            for metric, keys in SUMMARY_PATHS.items():
                raw = get_key(window, keys, self.summary_path, where + ".window")
                values[name][metric] = Value(
                    as_number(raw, self.summary_path, ".".join((where, "window") + keys)))
            for metric, keys in OPTIONAL_SUMMARY_PATHS.items():
                try:
                    raw = get_key(window, keys, self.summary_path, where)
                    values[name][metric] = Value(as_number(raw, self.summary_path, metric))
                except ReportError:
                    pass
            names.append(name)
        return names, values

    def _read_summary_aggregate(self):
        block = self.summary["aggregate"]
        names, values = [], {}
        for name, metrics in block.items():
            if not isinstance(metrics, dict):
                raise ReportError(f"{self.summary_path}: 'aggregate.{name}' is not an object")
            values[name] = {}
            for metric, entry in metrics.items():
                where = f"aggregate.{name}.{metric}"
                mean = get_key(entry, ("mean",), self.summary_path, where)
                if mean is None:    # n = 0
                    continue
                mean = as_number(mean, self.summary_path, where + ".mean")
                low, high = entry.get("ci95_low"), entry.get("ci95_high")
                ok = all(isinstance(x, (int, float)) and not isinstance(x, bool)
                         and math.isfinite(x) for x in (low, high))
                n = entry.get("n", 2 if ok else 1)
                n = int(n) if isinstance(n, (int, float)) else 1
                ok = ok and n >= 2
                values[name][metric] = Value(mean, float(low) if ok else None,
                                             float(high) if ok else None, n)
            if values[name]:
                names.append(name)
        self._check_metrics(names, values, self.summary_path + " (aggregate block)")
        return names, values

    def _read_aggregate(self):
        path = self.aggregate_path
        rows = read_rows(path, AGGREGATE_COLUMNS)
        scenarios = {r.get("scenario") for _, r in rows if r.get("scenario")}
        names, values = [], {}
        for line, row in rows:
            if len(scenarios) > 1 and row.get("scenario") != self.scenario:
                continue
            name, metric = row["allocator"], row["metric"].strip()
            if name not in values:
                names.append(name)
                values[name] = {}
            # n = 0 (no finished run, or timing metrics of an untimed run):
            # empty fields, no value.
            mean = parse_float(row["mean"], path, line, "mean", allow_empty=True)
            if mean is None:
                continue
            low = parse_float(row["ci95_low"], path, line, "ci95_low", allow_empty=True)
            high = parse_float(row["ci95_high"], path, line, "ci95_high", allow_empty=True)
            n = parse_float(row["n"], path, line, "n")
            if low is None or high is None or n < 2:
                low = high = None
            values[name][metric] = Value(mean, low, high, int(n))
        if len(scenarios) > 1 and not names:
            raise ReportError(f"{path}: no rows for scenario '{self.scenario}' "
                              f"(it has {', '.join(sorted(scenarios))})")
        names = [n for n in names if values[n]]    # runs that all failed
        self._check_metrics(names, values, path)
        return names, values

    @staticmethod
    def _check_metrics(names, values, source):
        for name in names:
            missing = [m for m in REQUIRED_METRICS if m not in values[name]]
            if missing:
                raise ReportError(f"{source}: allocator '{name}' has no metric "
                                  + ", ".join(f"'{m}'" for m in missing))

    def _read_cycles(self):
        """Per allocator: cycle numbers and per-cycle series, averaged over
        the runs (seeds) when the file holds several."""
        import numpy as np
        path = self.cycles_path
        rows = read_rows(path, CYCLE_COLUMNS)
        has_arrived = bool(rows) and "arrived" in rows[0][1]
        columns = CYCLE_NUMERIC + (("arrived",) if has_arrived else ())
        sums = {}    # allocator -> cycle -> [count, sums...]
        order = []
        for line, row in rows:
            name = row["allocator"]
            cycle = parse_float(row["cycle"], path, line, "cycle")
            if cycle < 0 or cycle != int(cycle):
                raise ReportError(f"{path}:{line}: column 'cycle' is not a cycle number: "
                                  f"{row['cycle']!r}")
            numbers = [parse_float(row[c], path, line, c) for c in columns]
            per = sums.get(name)
            if per is None:
                per = sums[name] = {}
                order.append(name)
            acc = per.setdefault(int(cycle), [0] + [0.0] * len(columns))
            acc[0] += 1
            for i, x in enumerate(numbers):
                acc[i + 1] += x
        if not sums:
            raise ReportError(f"{path}: no rows")
        series = {}
        for name in order:
            cycles = sorted(sums[name])
            table = np.array([sums[name][c] for c in cycles], dtype=float)
            counts = table[:, 0]
            entry = {"cycle": np.array(cycles, dtype=float)}
            for i, column in enumerate(columns):
                entry[column] = table[:, i + 1] / counts
            entry["completed"] = entry["completed_1"] + entry["completed_2"] + entry["completed_3"]
            entry["runs"] = int(counts.max())
            series[name] = entry
        return series

    def arrival_period(self):
        """The period in cycles of the arrivals per cycle (the generator's
        sawtooth), or None when they are not periodic or not recorded.
        Binning and smoothing over whole periods removes the sawtooth."""
        import numpy as np
        for s in self.cycles.values():
            a = s.get("arrived")
            if a is None or len(a) < 4:
                return None
            for p in range(2, len(a) // 2 + 1):
                if np.allclose(a[p:], a[:-p]):
                    return p
            return None
        return None

    def range_text(self):
        rng = self.meta.get("range")
        if rng is None:
            return None
        if rng == 0:
            return "same area"
        if rng == 1:
            return "1 hop"
        if isinstance(rng, int) and not isinstance(rng, bool):
            return f"{rng} hops"
        return str(rng)

    def label(self):
        rng = self.range_text()
        return self.scenario if rng is None else f"{self.scenario} (range: {rng})"


# ---------------------------------------------------------------- sweeps

SWEEP_FILE = "sweep.toml"
# The figures of a sweep directory, in this order: (metric, label). The
# label is the axis label; capitalised, it is the figure's title.
SWEEP_METRICS = (
    ("completed_window", "tasks completed in the window"),
    ("failed_window", "tasks failed in the window"),
    ("failed_1", "priority-1 (high) tasks failed in the window"),
    ("cpu_payload", "CPU load of running tasks (% of capacity)"),
    ("cpu_overhead", "CPU transfer overhead (% of capacity)"),
    ("transfers_succeeded", "transfer requests succeeded in the window"),
    ("transfers_failed", "transfer requests failed in the window"),
    ("messages", "messages in the window"),
    ("preemptions", "preemptions in the window"),
)
# Drawn only when some point has a value (a sweep run with timing).
SWEEP_OPTIONAL_METRICS = (
    ("decision_mean_us", "mean decision time (\u00b5s)"),
)
SWEEP_AGGREGATE_COLUMNS = ("scenario", "point", "allocator", "metric", "n", "mean", "sd",
                           "ci95_low", "ci95_high")
SWEEP_TABLE_METRIC = "completed_window"
MAX_PANELS = 12
MAX_TICKS = 12


class UsageError(ReportError):
    """A bad combination of options and directories (exit status 2)."""


def warn(text):
    print(f"{PROG}: warning: {text}", file=sys.stderr)


def is_sweep(directory):
    """A directory written by `mrtasim sweep`: it has sweep.toml."""
    return os.path.isfile(os.path.join(directory, SWEEP_FILE))


def quoted_list(items):
    return ", ".join(f"'{x}'" for x in items)


def read_toml(path):
    try:
        import tomllib
    except ImportError:
        raise ReportError(f"{path}: reading it needs Python 3.11 or later (tomllib); "
                          f"{sys.executable} is {sys.version.split()[0]}")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        import re
        text = str(e)
        where = re.search(r"\s*\(at line (\d+), column (\d+)\)$", text)
        if where:
            raise ReportError(f"{path}:{where.group(1)}:{where.group(2)}: not valid TOML: "
                              f"{text[:where.start()]}")
        raise ReportError(f"{path}: not valid TOML: {text}")
    except FileNotFoundError:
        raise ReportError(f"{path}: not found")
    except (OSError, UnicodeDecodeError) as e:
        raise ReportError(f"{path}: cannot read: {e}")


class Sweep:
    """A result directory of `mrtasim sweep`: sweep.toml (the campaign and
    its points) and aggregate.csv (per point, allocator and metric: n, mean
    and the 95 % confidence interval over the replications)."""

    def __init__(self, directory):
        self.directory = directory
        self.toml_path = os.path.join(directory, SWEEP_FILE)
        self.aggregate_path = os.path.join(directory, "aggregate.csv")
        self._read_toml()
        # (point, allocator, metric) -> Value, or None when n = 0.
        self.values = {}
        self._read_aggregate()
        # Distinct values of each key over the points, in first-appearance order.
        self.distinct = {k: list(dict.fromkeys(p[i] for p in self.points))
                         for i, k in enumerate(self.keys)}

    def _get(self, table, key, kind, where="", required=True, default=None):
        name = f"{where}{key}"
        if key not in table:
            if required:
                raise ReportError(f"{self.toml_path}: missing key '{name}'")
            return default
        value = table[key]
        if kind == "string":
            ok = isinstance(value, str)
        elif kind == "strings":
            ok = isinstance(value, list) and all(isinstance(x, str) for x in value)
        elif kind == "count":
            ok = isinstance(value, int) and not isinstance(value, bool) and value >= 1
        else:    # "tables"
            ok = isinstance(value, list) and all(isinstance(x, dict) for x in value)
        if not ok:
            what = {"string": "a string", "strings": "a list of strings",
                    "count": "a whole number >= 1", "tables": "an array of tables"}[kind]
            raise ReportError(f"{self.toml_path}: '{name}' is not {what}: {value!r}")
        return value

    def _read_toml(self):
        path = self.toml_path
        doc = read_toml(path)
        self.scenario = self._get(doc, "scenario", "string")
        self.version = self._get(doc, "mrtasim_version", "string", required=False)
        self.fingerprint = self._get(doc, "fingerprint", "string", required=False)
        self.allocators = self._get(doc, "allocators", "strings")
        self.replications = self._get(doc, "replications", "count")
        self.keys = self._get(doc, "keys", "strings")
        self.where = self._get(doc, "where", "string", required=False, default="")
        for name, items in (("allocators", self.allocators), ("keys", self.keys)):
            if not items:
                raise ReportError(f"{path}: '{name}' is empty")
            twice = [x for i, x in enumerate(items) if x in items[:i]]
            if twice:
                raise ReportError(f"{path}: '{name}' lists {quoted_list(twice[:1])} twice")
        points = self._get(doc, "points", "tables")
        if not points:
            raise ReportError(f"{path}: no [[points]]")
        self.points = []    # per point: the display values, one per key
        self.ids = []
        for i, point in enumerate(points):
            where = f"points[{i}]."
            values = self._get(point, "values", "strings", where)
            if len(values) != len(self.keys):
                raise ReportError(f"{path}: 'points[{i}].values' has {len(values)} "
                                  f"value{'s' if len(values) != 1 else ''}, but 'keys' has "
                                  f"{len(self.keys)} ({', '.join(self.keys)})")
            self.points.append(tuple(values))
            self.ids.append(self._get(point, "id", "string", where, required=False))

    def _read_aggregate(self):
        path = self.aggregate_path
        if not os.path.exists(path):
            raise ReportError(f"{path}: not found (the directory has {SWEEP_FILE}, so it is "
                              "a sweep directory; did the sweep finish?)")
        reader, f, header = open_csv(path, SWEEP_AGGREGATE_COLUMNS)
        with f:
            missing = [k for k in self.keys if k not in header]
            if missing:
                raise ReportError(
                    f"{path}: missing column{'s' if len(missing) > 1 else ''} "
                    f"{quoted_list(missing)} (keys of {self.toml_path}: "
                    f"{', '.join(self.keys)})")
            between = header[header.index("point") + 1:header.index("allocator")]
            if between != self.keys:
                raise ReportError(
                    f"{path}: the key columns (between 'point' and 'allocator') are "
                    f"{quoted_list(between) or 'none'}, but the keys of {self.toml_path} "
                    f"are {quoted_list(self.keys)}")
            seen = {}
            try:
                for row in reader:
                    if not row or (len(row) == 1 and not row[0].strip()):
                        continue
                    line = reader.line_num
                    if len(row) != len(header):
                        raise ReportError(f"{path}:{line}: {len(row)} fields, the header has "
                                          f"{len(header)}")
                    self._read_row(path, line, dict(zip(header, row)), seen)
            except (csv.Error, UnicodeDecodeError) as e:
                raise ReportError(f"{path}:{reader.line_num}: cannot parse: {e}")
        if not seen:
            raise ReportError(f"{path}: no rows")
        required = [m for m, _ in SWEEP_METRICS]
        if SWEEP_TABLE_METRIC not in required:
            required.append(SWEEP_TABLE_METRIC)
        for p in range(len(self.points)):
            for name in self.allocators:
                for metric in required:
                    if (p, name, metric) not in self.values:
                        raise ReportError(
                            f"{path}: no row for point {p} ({self.point_text(p)}), "
                            f"allocator '{name}', metric '{metric}'")

    def _read_row(self, path, line, row, seen):
        text = row["point"].strip()
        if not text.isdigit():
            raise ReportError(f"{path}:{line}: column 'point' is not a point index: {text!r}")
        p = int(text)
        if p >= len(self.points):
            raise ReportError(f"{path}:{line}: column 'point' is {p}, out of range: "
                              f"{self.toml_path} has {len(self.points)} points "
                              f"(0..{len(self.points) - 1})")
        for key, want in zip(self.keys, self.points[p]):
            got = row[key].strip()
            if got != want.strip():
                raise ReportError(f"{path}:{line}: column '{key}' is {got!r}, but point {p} "
                                  f"of {self.toml_path} has {want!r}")
        name = row["allocator"].strip()
        if name not in self.allocators:
            raise ReportError(f"{path}:{line}: column 'allocator' is {name!r}, which is not "
                              f"one of the allocators of {self.toml_path} "
                              f"({', '.join(self.allocators)})")
        metric = row["metric"].strip()
        if not metric:
            raise ReportError(f"{path}:{line}: column 'metric' is empty")
        if (p, name, metric) in seen:
            raise ReportError(f"{path}:{line}: a second row for point {p}, allocator "
                              f"'{name}', metric '{metric}' (the first is line "
                              f"{seen[(p, name, metric)]})")
        seen[(p, name, metric)] = line
        n = parse_float(row["n"], path, line, "n")
        if n < 0 or n != int(n):
            raise ReportError(f"{path}:{line}: column 'n' is not a count: {row['n']!r}")
        n = int(n)
        numbers = {c: parse_float(row[c], path, line, c, allow_empty=True)
                   for c in ("mean", "sd", "ci95_low", "ci95_high")}
        if n == 0:    # no finished run: no value
            self.values[(p, name, metric)] = None
            return
        if numbers["mean"] is None:
            raise ReportError(f"{path}:{line}: column 'mean' is empty, but n is {n}")
        low, high = numbers["ci95_low"], numbers["ci95_high"]
        if n < 2 or low is None or high is None:
            low = high = None
        elif low > high:
            raise ReportError(f"{path}:{line}: column 'ci95_low' ({row['ci95_low'].strip()}) "
                              f"is above column 'ci95_high' ({row['ci95_high'].strip()})")
        self.values[(p, name, metric)] = Value(numbers["mean"], low, high, n)

    def point_text(self, p):
        return ", ".join(f"{k}={v}" for k, v in zip(self.keys, self.points[p]))

    def has_values(self, metric):
        return any(v is not None for (_, _, m), v in self.values.items() if m == metric)

    def label(self):
        return f"{self.scenario}: sweep over {', '.join(self.keys)}"


def as_finite_float(text):
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


class SweepLayout:
    """How the points are drawn: the x key, its positions and scale, and the
    panels (one per combination of the other varied keys)."""

    def __init__(self, sweep, x_key=None):
        keys = sweep.keys
        if x_key is None:
            x_key = next((k for k in keys if len(sweep.distinct[k]) >= 2), keys[0])
        elif x_key not in keys:
            raise ReportError(f"--x '{x_key}' is not a key of {sweep.toml_path} "
                              f"(its keys: {', '.join(keys)})")
        self.x = x_key
        xi = keys.index(x_key)
        self.x_values = sweep.distinct[x_key]
        numbers = [as_finite_float(v) for v in self.x_values]
        self.numeric = all(v is not None for v in numbers)
        if self.numeric:
            order = sorted(range(len(numbers)), key=lambda i: numbers[i])
            self.x_values = [self.x_values[i] for i in order]
            self.position = {v: as_finite_float(v) for v in self.x_values}
            low, high = min(self.position.values()), max(self.position.values())
            self.log = low > 0 and high / low >= 100
        else:
            self.position = {v: float(i) for i, v in enumerate(self.x_values)}
            self.log = False

        def follows_x(k):
            """k's value is a function of x's over the points (zipped with x)."""
            j = keys.index(k)
            seen = {}
            return all(seen.setdefault(p[xi], p[j]) == p[j] for p in sweep.points)

        varying = [k for k in keys if k != x_key and len(sweep.distinct[k]) >= 2]
        self.zipped = [k for k in varying if len(self.x_values) >= 2 and follows_x(k)]
        self.panel_keys = [k for k in varying if k not in self.zipped]
        self.fixed = [(k, sweep.distinct[k][0]) for k in keys
                      if k != x_key and len(sweep.distinct[k]) == 1]
        columns = [keys.index(k) for k in self.panel_keys]
        panels = {}    # combination -> point indices
        for p, values in enumerate(sweep.points):
            panels.setdefault(tuple(values[j] for j in columns), []).append(p)
        self.panels = []    # (title, [point indices in x order])
        self.duplicates = []
        for combination, members in panels.items():
            title = ", ".join(f"{k}={v}" for k, v in zip(self.panel_keys, combination))
            by_x = {}
            for p in members:
                if sweep.points[p][xi] in by_x:
                    self.duplicates.append((p, by_x[sweep.points[p][xi]]))
                else:
                    by_x[sweep.points[p][xi]] = p
            self.panels.append((title, sorted(by_x.values(),
                                              key=lambda p: self.position[sweep.points[p][xi]])))
        self.left_out = max(0, len(self.panels) - MAX_PANELS)
        self.panels = self.panels[:MAX_PANELS]
        self.xi = xi
        # Explicit ticks (the values as written, with those of the zipped
        # keys below them) when there are few values.
        self.ticks = None
        if not self.numeric or len(self.x_values) <= MAX_TICKS:
            follow = [keys.index(k) for k in self.zipped]
            first = {}
            for values in sweep.points:
                first.setdefault(values[xi], values)
            self.ticks = ([self.position[v] for v in self.x_values],
                          ["\n".join([v] + [first[v][j] for j in follow])
                           for v in self.x_values])

    def x_label(self):
        if not self.zipped:
            return self.x
        if self.ticks is not None:
            return " / ".join([self.x] + self.zipped)
        return f"{self.x} (zipped with {', '.join(self.zipped)})"


# ---------------------------------------------------------------- writing


def atomic_write(path, write):
    """Calls write(file object) on a temporary file next to path, then
    renames it into place."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                                     suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


class Figures:
    """Draws the figures; each is saved as STEM.png and STEM.svg."""

    def __init__(self, out_dir, plt):
        self.out_dir = out_dir
        self.plt = plt
        self.written = []    # (stem, title, caption)
        self.colours = {}

    def colour(self, name):
        if name not in self.colours:
            if name in KNOWN_COLOURS:
                self.colours[name] = KNOWN_COLOURS[name]
            else:
                used = set(self.colours.values())
                spare = [c for c in SPARE_COLOURS if c not in used]
                self.colours[name] = spare[0] if spare else SPARE_COLOURS[
                    len(self.colours) % len(SPARE_COLOURS)]
        return self.colours[name]

    def save(self, fig, stem, title, caption):
        for ext in ("png", "svg"):
            path = os.path.join(self.out_dir, f"{stem}.{ext}")
            if ext == "png":
                meta = {"Software": None}
                kwargs = {"dpi": 120}
            else:
                meta = {"Date": None, "Creator": None}
                kwargs = {}
            try:
                atomic_write(path, lambda f: fig.savefig(f, format=ext, metadata=meta,
                                                         **kwargs))
            except OSError as e:
                raise ReportError(f"{path}: cannot write: {e}")
        self.plt.close(fig)
        self.written.append((stem, title, caption))

    # -- helpers

    def two_panels(self, figsize, sharey):
        """A figure with two panels side by side and a strip below them for
        a shared legend (constrained layout keeps them apart)."""
        fig = self.plt.figure(figsize=figsize, layout="constrained")
        grid = fig.add_gridspec(2, 2, height_ratios=(1, 0.07))
        left = fig.add_subplot(grid[0, 0])
        right = fig.add_subplot(grid[0, 1], sharey=left if sharey else None)
        strip = fig.add_subplot(grid[1, :])
        strip.axis("off")
        return fig, (left, right), strip

    def grouped_bars(self, ax, groups, series):
        """groups: x tick labels; series: [(label, colour, [Value or None])]."""
        import numpy as np
        n = max(len(series), 1)
        width = 0.8 / n
        x = np.arange(len(groups), dtype=float)
        any_ci = False
        for i, (label, colour, values) in enumerate(series):
            positions = x - 0.4 + width * (i + 0.5)
            means = [v.mean if v is not None else np.nan for v in values]
            ax.bar(positions, means, width * 0.92, label=label, color=colour,
                          edgecolor="white", linewidth=0.5, zorder=2)
            lows = [max(v.mean - v.low, 0) if v is not None and v.has_ci else 0 for v in values]
            highs = [max(v.high - v.mean, 0) if v is not None and v.has_ci else 0
                     for v in values]
            with_ci = [v is not None and v.has_ci for v in values]
            if any(with_ci):
                any_ci = True
                idx = [j for j, c in enumerate(with_ci) if c]
                ax.errorbar(positions[idx], np.array(means)[idx],
                            yerr=[np.array(lows)[idx], np.array(highs)[idx]], fmt="none",
                            ecolor="#222222", elinewidth=1, capsize=3, zorder=3)
            labels = ["" if v is None else format_mean(v) for v in values]
            tops = [(v.high if v is not None and v.has_ci else (v.mean if v else 0))
                    for v in values]
            for pos, top, text in zip(positions, tops, labels):
                if text:
                    ax.annotate(text, (pos, top), xytext=(0, 2), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, color="#333333")
        ax.set_xticks(x)
        ax.set_xticklabels(groups)
        ax.grid(axis="y", color="#dddddd", zorder=0)
        ax.set_axisbelow(True)
        ax.margins(y=0.12)
        ax.set_ylim(bottom=0)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        return any_ci

    def subtitle(self, result):
        warmup = result.warmup
        cycles = result.meta.get("cycles")
        window = ""
        if warmup is not None and isinstance(cycles, (int, float)):
            window = f"window cycles {int(warmup)}..{int(cycles) - 1}"
        runs = (f"mean of {result.runs} runs, whiskers: 95 % CI" if result.replicated
                else "one run")
        return ", ".join(x for x in (window, runs) if x)

    # -- the figures

    def per_priority(self, result, kind):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        series = [(name, self.colour(name),
                   [result.values[name][f"{kind}_{p}"] for p in PRIORITIES])
                  for name in result.allocators]
        self.grouped_bars(ax, [PRIORITY_NAMES[p] for p in PRIORITIES], series)
        ax.set_ylabel(f"tasks {kind} in the window")
        ax.set_title(f"{result.scenario}: tasks {kind} per priority\n"
                     f"({self.subtitle(result)})", fontsize=11)
        ax.legend(title="allocator", fontsize=8, title_fontsize=8, ncols=min(
            len(series), 5), loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False)
        self.save(fig, kind, f"Tasks {kind} per priority",
                  f"Tasks {kind} in the measurement window, per priority (1 is the highest) "
                  f"and allocator" + (", mean over the runs with 95 % confidence intervals."
                                      if result.replicated else ", one run."))

    def load(self, result):
        import numpy as np
        from matplotlib.patches import Patch
        fig, axes, strip = self.two_panels((9, 4.8), sharey=True)
        names = result.allocators
        x = np.arange(len(names), dtype=float)
        top = 0.0
        for ax, resource, title in zip(axes, ("cpu", "mem"), ("CPU", "memory")):
            payload = [result.values[n][f"{resource}_payload"] for n in names]
            overhead = [result.values[n][f"{resource}_overhead"] for n in names]
            colours = [self.colour(n) for n in names]
            p = np.array([v.mean for v in payload])
            o = np.array([v.mean for v in overhead])
            ax.bar(x, p, 0.6, color=colours, edgecolor="white", zorder=2)
            ax.bar(x, o, 0.6, bottom=p, color=colours, alpha=0.45, hatch="///",
                   edgecolor="white", zorder=2)
            for i, (pv, ov) in enumerate(zip(payload, overhead)):
                upper = pv.mean + ov.mean
                if pv.has_ci:
                    ax.errorbar(x[i] - 0.08, pv.mean, yerr=[[max(pv.mean - pv.low, 0)],
                                                            [max(pv.high - pv.mean, 0)]],
                                fmt="none", ecolor="#222222", capsize=3, zorder=3)
                if ov.has_ci and ov.mean > 0:
                    ax.errorbar(x[i] + 0.08, upper, yerr=[[max(ov.mean - ov.low, 0)],
                                                          [max(ov.high - ov.mean, 0)]],
                                fmt="none", ecolor="#555555", capsize=3, zorder=3)
                    upper = max(upper, pv.mean + ov.high)
                text = f"{pv.mean:.1f}" + (f"\n+{ov.mean:.1f}" if ov.mean > 0 else "")
                ax.annotate(text, (x[i], upper), xytext=(0, 2), textcoords="offset points",
                            ha="center", va="bottom", fontsize=7, color="#333333")
                top = max(top, upper)
            ax.set_xticks(x)
            ax.set_xticklabels(names, rotation=20 if len(names) > 4 else 0)
            ax.set_title(title, fontsize=10)
            ax.grid(axis="y", color="#dddddd", zorder=0)
            ax.set_axisbelow(True)
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        axes[0].set_ylabel("load of the average robot (% of its capacity)")
        axes[0].set_ylim(0, max(100.0, top * 1.15))
        strip.legend(handles=[Patch(facecolor="#888888", label="payload (running tasks)"),
                              Patch(facecolor="#888888", alpha=0.45, hatch="///",
                                    label="transfer overhead (resources reserved for "
                                          "incoming transfers)")],
                     loc="center", ncols=2, fontsize=8, frameon=False)
        axes[1].tick_params(labelleft=False)
        fig.suptitle(f"{result.scenario}: average load of a robot\n({self.subtitle(result)})",
                     fontsize=11)
        self.save(fig, "load", "Average load of a robot",
                  "Load of the average robot over the window in % of its capacity, CPU and "
                  "memory: payload of running tasks (solid) and overhead of resources reserved "
                  "for incoming transfers (hatched) stacked on it"
                  + ("; whiskers are the 95 % confidence intervals of each part."
                     if result.replicated else "."))

    def shade_warmup(self, ax, result):
        if result.warmup:
            ax.axvspan(0, result.warmup, color="#eeeeee", zorder=0, lw=0)

    def transfers_over_time(self, result, bin_size):
        import numpy as np
        plt = self.plt
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, layout="constrained")
        active = [n for n in result.cycles
                  if result.cycles[n]["transfers_succeeded"].sum() > 0
                  or result.cycles[n]["transfers_failed"].sum() > 0]
        silent = [n for n in result.cycles if n not in active]
        for ax, column, title in zip(axes, ("transfers_succeeded", "transfers_failed"),
                                     ("successful transfer requests",
                                      "failed transfer requests")):
            self.shade_warmup(ax, result)
            for name in active:
                s = result.cycles[name]
                bins = np.floor(s["cycle"] / bin_size)
                keys = np.unique(bins)
                means = np.array([s[column][bins == k].mean() for k in keys])
                centres = np.array([s["cycle"][bins == k].mean() for k in keys])
                ax.plot(centres, means, drawstyle="default", marker="o", markersize=2.5,
                        lw=1.4, color=self.colour(name), label=name)
            for name in silent if active else ():
                ax.plot([], [], lw=1.4, ls=":", color=self.colour(name),
                        label=f"{name}: no requests")
            if not active:
                ax.text(0.5, 0.5, "no transfer requests in this run", ha="center",
                        va="center", transform=ax.transAxes, color="#666666")
            ax.set_ylabel("requests per cycle")
            ax.set_title(title, fontsize=10, loc="left")
            ax.set_ylim(bottom=0)
            ax.grid(color="#e5e5e5")
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        axes[-1].set_xlabel(f"cycle (mean per cycle over {bin_size}-cycle bins"
                            + (", and over the runs" if self._multi_run(result) else "")
                            + "; grey: warm-up)")
        if active:
            axes[0].legend(title="allocator", fontsize=8, title_fontsize=8, loc="upper left",
                           bbox_to_anchor=(1.0, 1.0), frameon=False)
        fig.suptitle(f"{result.scenario}: transfer requests over time", fontsize=11)
        self.save(fig, "transfers_time", "Transfer requests over time",
                  f"Successful (top) and failed (bottom) transfer requests per cycle, "
                  f"averaged over {bin_size}-cycle bins, per allocator"
                  + (" that made any" if silent else "") + ". The grey band is the warm-up, "
                  "outside the measurement window." + self._runs_note(result))

    @classmethod
    def _runs_note(cls, result):
        if not cls._multi_run(result):
            return ""
        runs = max(s["runs"] for s in result.cycles.values())
        return (f" Cycle by cycle, the mean over the {runs} runs in "
                f"{os.path.basename(result.cycles_path)}.")

    @staticmethod
    def _multi_run(result):
        return any(s["runs"] > 1 for s in result.cycles.values())

    def learning(self, result, window):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(9, 4.8), layout="constrained")
        self.shade_warmup(ax, result)
        reference = None
        for name, s in result.cycles.items():
            y = s["completed"]
            w = max(1, min(window, len(y)))
            smooth = trailing_mean(y, w)
            lw = 2.2 if "dqn" in name.lower() else 1.4
            ax.plot(s["cycle"], smooth, lw=lw, color=self.colour(name), label=name, zorder=3)
            if reference is None and "arrived" in s:
                reference = (s["cycle"], trailing_mean(s["arrived"], w))
        if reference is not None:
            ax.plot(*reference, lw=1, ls="--", color="#777777", label="arrived", zorder=2)
        w = max(1, min(window, max(len(s["completed"]) for s in result.cycles.values())))
        ax.set_xlabel("cycle (grey: warm-up)")
        ax.set_ylabel(f"tasks completed per cycle\n(trailing mean of {w} cycles)")
        ax.set_ylim(bottom=0)
        ax.grid(color="#e5e5e5")
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        ax.legend(title="allocator", fontsize=8, title_fontsize=8, loc="upper left",
                  bbox_to_anchor=(1.0, 1.0), frameon=False)
        ax.set_title(f"{result.scenario}: learning curve (completions per cycle)"
                     + (", mean over the runs" if self._multi_run(result) else ""),
                     fontsize=11)
        self.save(fig, "learning", "Learning curve",
                  f"Tasks completed per cycle (all priorities), trailing mean over {w} cycles, "
                  "per allocator; the dashed line is the arrivals, the same for every "
                  "allocator. A learning allocator (dqn) should rise over the run; the fixed "
                  "rules stay level." + self._runs_note(result))

    def compare_transfers(self, first, second):
        names = list(first.allocators) + [n for n in second.allocators
                                          if n not in first.allocators]
        labels = [first.label(), second.label()]
        if labels[0] == labels[1]:
            labels = [f"{labels[0]} [{os.path.basename(os.path.normpath(r.directory))}]"
                      for r in (first, second)]
        fig, axes, strip = self.two_panels((10, 4.8), sharey=False)
        for ax, metric, title in zip(axes, ("transfers_succeeded", "transfers_failed"),
                                     ("succeeded", "failed")):
            series = []
            for i, result in enumerate((first, second)):
                series.append((labels[i], DIRECTORY_COLOURS[i],
                               [result.values[n][metric] if n in result.values else None
                                for n in names]))
            self.grouped_bars(ax, names, series)
            ax.set_title(f"transfer requests {title}", fontsize=10)
            if len(names) > 4:
                ax.tick_params(axis="x", labelrotation=20)
        axes[0].set_ylabel("transfer requests in the window")
        handles, legend_labels = axes[0].get_legend_handles_labels()
        strip.legend(handles, legend_labels, loc="center", ncols=2, fontsize=8, frameon=False,
                     title="result directory", title_fontsize=8)
        ci = first.replicated or second.replicated
        fig.suptitle(f"Transfers by range: {labels[0]} vs {labels[1]}"
                     + ("\n(mean over the runs, whiskers: 95 % CI)" if ci else ""), fontsize=11)
        self.save(fig, "compare_transfers", "Transfers by range",
                  f"Transfer requests that succeeded (left) and failed (right) in the window, "
                  f"per allocator, for {labels[0]} and {labels[1]}"
                  + (", mean over the runs with 95 % confidence intervals." if ci else "."))

    def sweep_metric(self, sweep, layout, metric, label):
        """One metric of a sweep against the x key: a line per allocator (the
        means) with its 95 % confidence band, one panel per combination of
        the other keys."""
        import numpy as np
        from matplotlib.lines import Line2D
        from matplotlib.ticker import NullFormatter, NullLocator
        plt = self.plt
        count = len(layout.panels)
        ncols = {1: 1, 2: 2, 4: 2}.get(count, 3 if count <= 9 else 4)
        nrows = math.ceil(count / ncols)
        if count == 1:
            figsize = (8, 4.8)
        else:
            figsize = (3.5 * ncols + 0.6, 2.7 * nrows + 1.3)
        fig = plt.figure(figsize=figsize, layout="constrained")
        grid = fig.add_gridspec(nrows + 1, ncols, height_ratios=[1] * nrows + [0.09 * (
            1 if count == 1 else 1.5)])
        axes = []
        for i in range(count):
            share = axes[0] if axes else None
            axes.append(fig.add_subplot(grid[i // ncols, i % ncols], sharex=share,
                                        sharey=share))
        strip = fig.add_subplot(grid[nrows, :])
        strip.axis("off")
        xi = layout.xi
        any_data = False
        for ax, (title, members) in zip(axes, layout.panels):
            xs = np.array([layout.position[sweep.points[p][xi]] for p in members])
            drawn = False
            for name in sweep.allocators:
                colour = self.colour(name)
                values = [sweep.values.get((p, name, metric)) for p in members]
                means = np.array([v.mean if v is not None else np.nan for v in values])
                lows = np.array([v.low if v is not None and v.has_ci else np.nan
                                 for v in values])
                highs = np.array([v.high if v is not None and v.has_ci else np.nan
                                  for v in values])
                if np.isnan(means).all():
                    continue
                drawn = True
                ax.fill_between(xs, lows, highs, color=colour, alpha=0.2, lw=0, zorder=2)
                # A band point with no band neighbour would be a zero-width
                # band: a whisker instead.
                has = ~np.isnan(lows)
                alone = has & ~np.concatenate(([False], has[:-1])) \
                    & ~np.concatenate((has[1:], [False]))
                if alone.any():
                    ax.errorbar(xs[alone], means[alone],
                                yerr=[np.maximum(means[alone] - lows[alone], 0),
                                      np.maximum(highs[alone] - means[alone], 0)],
                                fmt="none", ecolor=colour, elinewidth=1, capsize=3,
                                alpha=0.6, zorder=2)
                ax.plot(xs, means, lw=1.5, color=colour, zorder=3, clip_on=False)
                full = np.array([v is not None and v.n >= sweep.replications for v in values])
                part = np.array([v is not None and v.n < sweep.replications for v in values])
                if full.any():
                    ax.plot(xs[full], means[full], ls="none", marker="o", markersize=4,
                            color=colour, zorder=4, clip_on=False)
                if part.any():
                    ax.plot(xs[part], means[part], ls="none", marker="o", markersize=4.5,
                            markerfacecolor="white", markeredgecolor=colour, zorder=4,
                            clip_on=False)
            if not drawn:
                ax.text(0.5, 0.5, "no finished run", ha="center", va="center",
                        transform=ax.transAxes, color="#666666")
            any_data = any_data or drawn
            if title:
                ax.set_title(title, fontsize=9)
            ax.grid(color="#e5e5e5", zorder=0)
            ax.set_axisbelow(True)
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        first = axes[0]
        if layout.log:
            first.set_xscale("log")
        if layout.ticks is not None:
            positions, labels = layout.ticks
            first.set_xticks(positions, labels)
            if layout.log:
                first.xaxis.set_minor_locator(NullLocator())
                first.xaxis.set_minor_formatter(NullFormatter())
        if not layout.numeric:
            first.set_xlim(-0.5, len(layout.x_values) - 0.5)
        if any_data:
            first.set_ylim(bottom=0)
        # Rotated tick labels when, side by side, they would not fit.
        rotate = layout.ticks is not None and sum(
            max(len(part) for part in t.split("\n")) + 2
            for t in layout.ticks[1]) > (70 if count == 1 else 28)
        for i, ax in enumerate(axes):
            bottom = i + ncols >= count    # no panel below this one
            ax.tick_params(labelbottom=bottom, labelleft=i % ncols == 0)
            if bottom:
                ax.set_xlabel(layout.x_label())
                if rotate:
                    ax.tick_params(axis="x", labelrotation=30)
            if i % ncols == 0:
                ax.set_ylabel(label, fontsize=8 if count > 1 else 9)
        handles = [Line2D([], [], color=self.colour(n), lw=1.5, marker="o", markersize=4,
                          label=n) for n in sweep.allocators]
        strip.legend(handles=handles, loc="center", ncols=min(len(handles), 6), fontsize=8,
                     frameon=False, title="allocator", title_fontsize=8)
        subtitle = [f"mean of {sweep.replications} runs per point, band: 95 % CI"]
        if layout.fixed:
            subtitle.append(", ".join(f"{k}={v}" for k, v in layout.fixed))
        if layout.left_out:
            subtitle.append(f"first {MAX_PANELS} of {MAX_PANELS + layout.left_out} panels")
        fig.suptitle(f"{sweep.scenario}: {label}\n({'; '.join(subtitle)})", fontsize=11)
        title = label[0].upper() + label[1:]
        caption = (f"{title} against {layout.x}"
                   + (f" (with {', '.join(layout.zipped)}, which vary with it)"
                      if layout.zipped else "")
                   + f", one line per allocator: the mean over the {sweep.replications} "
                   "replications of each point, shaded: its 95 % confidence interval")
        if layout.panel_keys:
            caption += (f"; one panel per value of {', '.join(layout.panel_keys)}"
                        + (f" (the first {MAX_PANELS}; {layout.left_out} left out)"
                           if layout.left_out else ""))
        if layout.log:
            caption += f"; {layout.x} on a log scale"
        caption += (". A point with no finished run is left out (a gap in the line); a "
                    "hollow marker has fewer finished runs than replications (with one, no "
                    "band).")
        self.save(fig, f"sweep_{metric}", title, caption)


def format_mean(v):
    """A bar's label: a whole count as is, a mean with one decimal."""
    if not v.has_ci and float(v.mean).is_integer():
        return f"{v.mean:.0f}"
    return f"{v.mean:.1f}"


def trailing_mean(y, window):
    """Mean of the last `window` values (fewer at the start)."""
    import numpy as np
    c = np.cumsum(np.concatenate(([0.0], y)))
    idx = np.arange(1, len(y) + 1)
    start = np.maximum(idx - window, 0)
    return (c[idx] - c[start]) / (idx - start)


# ---------------------------------------------------------------- html

CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.45em; }
div.wide { overflow-x: auto; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.meta th { text-align: left; }
.ci { color: #666; font-size: 0.85em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e5e5e5; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.3em; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
.error { color: #a00; }
"""


def esc(text):
    return html.escape(str(text), quote=True)


def fmt_value(v, digits):
    if v is None:
        return "&#8211;"
    text = esc(f"{v.mean:.{digits}f}")
    if v.has_ci:
        half = (v.high - v.low) / 2
        text += f' <span class="ci">&#177;&#160;{esc(f"{half:.{digits}f}")}</span>'
    return text


def results_table(result):
    digits_count = 1 if result.replicated else 0
    cols = ([(f"completed_{p}", digits_count) for p in PRIORITIES]
            + [(f"failed_{p}", digits_count) for p in PRIORITIES]
            + [("cpu_payload", 1), ("cpu_overhead", 1), ("mem_payload", 1),
               ("mem_overhead", 1), ("transfers_succeeded", digits_count),
               ("transfers_failed", digits_count)])
    extra = [m for m in ("preemptions", "messages")
             if any(m in result.values[n] for n in result.allocators)]
    # Mean decision time: from aggregate.csv when it has it, else summary.json.
    times = {n: result.values[n].get("decision_mean_us")
             or (Value(result.timing[n]) if n in result.timing else None)
             for n in result.allocators}
    timing = any(v is not None for v in times.values())
    out = ['<div class="wide"><table class="results">',
           '<thead><tr><th rowspan="2">allocator</th><th colspan="3">completed</th>'
           '<th colspan="3">failed</th><th colspan="2">CPU load %</th>'
           '<th colspan="2">memory load %</th><th colspan="2">transfer requests</th>'
           + "".join(f'<th rowspan="2">{esc(m)}</th>' for m in extra)
           + ('<th rowspan="2">decision time<br/>(&#181;s, mean)</th>' if timing else "")
           + "</tr>",
           "<tr>" + "".join(f"<th>P{p}</th>" for p in PRIORITIES) * 2
           + "<th>payload</th><th>overhead</th>" * 2
           + "<th>succeeded</th><th>failed</th></tr></thead>", "<tbody>"]
    for name in result.allocators:
        cells = [f"<th>{esc(name)}</th>"]
        for metric, digits in cols + [(m, digits_count) for m in extra]:
            value = fmt_value(result.values[name].get(metric), digits)
            cells.append(f'<td class="num">{value}</td>')
        if timing:
            cells.append(f'<td class="num">{fmt_value(times[name], 2)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    span = len(cols) + len(extra) + (1 if timing else 0)
    for name, message in result.errors.items():
        out.append(f'<tr><th>{esc(name)}</th><td class="error" colspan="{span}">'
                   f"run failed: {esc(message)}</td></tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def meta_table(result):
    rows = []
    labels = (("scenario", "scenario"), ("seed", "seed"), ("cycles", "cycles"),
              ("warmup", "warm-up (cycles)"), ("robots", "robots"), ("areas", "areas"),
              ("range", "transfer range"), ("mrtasim_version", "mrtasim version"))
    for key, label in labels:
        value = result.meta.get(key)
        if key == "range":
            value = result.range_text()
        if value is None:
            continue
        if key == "seed" and result.runs > 1:
            value = f"{value} (first of {result.runs} runs)"
        rows.append(f"<tr><th>{esc(label)}</th><td>{esc(value)}</td></tr>")
    if isinstance(result.meta.get("cycles"), int) and result.warmup is not None:
        rows.append(f"<tr><th>measurement window</th><td>cycles {esc(int(result.warmup))}"
                    f" .. {esc(result.meta['cycles'] - 1)}</td></tr>")
    rows.append(f"<tr><th>runs</th><td>{esc(result.runs)}"
                + (" (means with 95 % confidence intervals from aggregate.csv)"
                   if result.replicated and result.source.endswith("aggregate.csv") else
                   " (means with 95 % confidence intervals)" if result.replicated else "")
                + "</td></tr>")
    rows.append(f"<tr><th>allocators</th><td>{esc(', '.join(result.allocators))}</td></tr>")
    return '<table class="meta">\n' + "\n".join(rows) + "\n</table>"


def index_html(result, other, figures, scenario_text, scenario_name):
    title = f"mrtasim results: {result.scenario}"
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
             '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
             f"<title>{esc(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
             f"<h1>{esc(title)}</h1>", '<section id="scenario">', "<h2>Scenario</h2>",
             meta_table(result)]
    if scenario_text is not None:
        parts.append(f"<p>Scenario file <code>{esc(scenario_name)}</code>:</p>")
        parts.append(f"<pre>{esc(scenario_text)}</pre>")
    parts += ["</section>", '<section id="results">', "<h2>Results over the window</h2>",
              results_table(result),
              "<p>Counts are over the measurement window; load is the average robot's, "
              "in % of its capacity."
              + (" Values are means over the runs; &#177; is half the 95 % confidence "
                 "interval." if result.replicated else "") + "</p>", "</section>"]
    if other is not None:
        parts += ['<section id="compare">', f"<h2>Compared with {esc(other.label())}</h2>",
                  meta_table(other), results_table(other), "</section>"]
    parts += figures_section(figures)
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


def figures_section(figures):
    """The figures of index.html: each PNG, linking to its SVG, with a caption."""
    parts = ['<section id="figures">', "<h2>Figures</h2>"]
    for stem, fig_title, caption in figures:
        parts += [f'<figure id="fig-{esc(stem)}">', f"<h3>{esc(fig_title)}</h3>",
                  f'<a href="{esc(stem)}.svg"><img src="{esc(stem)}.png" '
                  f'alt="{esc(fig_title)}"/></a>',
                  f'<figcaption>{esc(caption)} <a href="{esc(stem)}.svg">SVG</a>, '
                  f'<a href="{esc(stem)}.png">PNG</a>.</figcaption>', "</figure>"]
    parts.append("</section>")
    return parts


def sweep_table(sweep):
    """completed_window per point (rows) and allocator (columns)."""
    metric = SWEEP_TABLE_METRIC
    out = ['<div class="wide"><table class="results">',
           "<thead><tr><th>point</th>" + "".join(f"<th>{esc(k)}</th>" for k in sweep.keys)
           + "".join(f"<th>{esc(n)}</th>" for n in sweep.allocators) + "</tr></thead>",
           "<tbody>"]
    for p, values in enumerate(sweep.points):
        cells = [f'<td class="num">{p}</td>'] + [f"<td>{esc(v)}</td>" for v in values]
        for name in sweep.allocators:
            v = sweep.values.get((p, name, metric))
            text = fmt_value(v, 1)
            if v is None:
                text += ' <span class="ci">(no run)</span>'
            elif v.n < sweep.replications:
                text += f' <span class="ci">(n&#160;=&#160;{esc(v.n)})</span>'
            cells.append(f'<td class="num">{text}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def sweep_meta_table(sweep, layout):
    rows = [("scenario", sweep.scenario)]
    for k in sweep.keys:
        rows.append((f"{k} (varied)", ", ".join(sweep.distinct[k])))
    if sweep.where:
        rows.append(("where", sweep.where))
    rows.append(("x axis", layout.x + (" (log scale)" if layout.log else "")))
    if layout.panel_keys:
        rows.append(("panels", f"one per value of {', '.join(layout.panel_keys)}"
                     + (f" (the first {MAX_PANELS}; {layout.left_out} left out)"
                        if layout.left_out else "")))
    rows.append(("allocators", ", ".join(sweep.allocators)))
    for key, label in (("fingerprint", "fingerprint"), ("version", "mrtasim version")):
        if getattr(sweep, key):
            rows.append((label, getattr(sweep, key)))
    return ('<table class="meta">\n'
            + "\n".join(f"<tr><th>{esc(a)}</th><td>{esc(b)}</td></tr>" for a, b in rows)
            + "\n</table>")


def sweep_index_html(sweep, layout, figures, scenario_text, scenario_name):
    title = sweep.label()
    points = len(sweep.points)
    summary = (f"{points} point{'s' if points != 1 else ''}, {sweep.replications} "
               f"replication{'s' if sweep.replications != 1 else ''} each, "
               f"{len(sweep.allocators)} allocator{'s' if len(sweep.allocators) != 1 else ''} "
               f"({', '.join(sweep.allocators)})")
    line = esc(summary) + (f"; where <code>{esc(sweep.where)}</code>" if sweep.where else "")
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
             '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
             f"<title>{esc(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
             f"<h1>{esc(title)}</h1>", '<section id="sweep">', "<h2>Campaign</h2>",
             f'<p class="summary">{line}.</p>', sweep_meta_table(sweep, layout)]
    if scenario_text is not None:
        parts.append(f"<p>Scenario file <code>{esc(scenario_name)}</code>:</p>")
        parts.append(f"<pre>{esc(scenario_text)}</pre>")
    parts += ["</section>", '<section id="results">',
              "<h2>Tasks completed in the window</h2>", sweep_table(sweep),
              "<p>Per point and allocator, the mean over the runs of the point; &#177; is "
              "half the 95 % confidence interval; (n = k): only k runs finished, "
              "(no run): none did.</p>", "</section>"]
    parts += figures_section(figures)
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


# ---------------------------------------------------------------- main


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, description="Figures (PNG and SVG) and index.html from an mrtasim "
        "result directory (summary.json, cycles.csv and, when replicated, aggregate.csv), "
        "or from a sweep directory of `mrtasim sweep` (sweep.toml and aggregate.csv).")
    parser.add_argument("directory", metavar="DIR",
                        help="result directory of `mrtasim run`, or of `mrtasim sweep` (it "
                        "has sweep.toml)")
    parser.add_argument("--compare", metavar="OTHER_DIR",
                        help="second result directory: adds the transfers-by-range comparison "
                        "(run directories only)")
    parser.add_argument("--out", metavar="OUT_DIR",
                        help="where to write the figures and index.html (default: DIR)")
    parser.add_argument("--scenario", metavar="FILE",
                        help="scenario file to show in index.html (default: DIR/scenario.toml "
                        "when it exists)")
    parser.add_argument("--bin", type=int, metavar="N",
                        help="cycles per bin of the transfers-over-time figure (default: the "
                        "period of the arrival pattern when it is periodic, else 10)")
    parser.add_argument("--smooth", type=int, metavar="N",
                        help="cycles of the learning curve's trailing mean (default: the "
                        "smallest multiple of the arrival period >= 20, else 25)")
    parser.add_argument("--x", metavar="KEY",
                        help="sweep directories: the varied key on the x axis (default: the "
                        "first key of sweep.toml that takes two values or more)")
    args = parser.parse_args(argv)
    if args.bin is not None and args.bin < 1:
        parser.error("--bin must be >= 1")
    if args.smooth is not None and args.smooth < 1:
        parser.error("--smooth must be >= 1")
    return args


def run(args):
    try:
        import numpy  # noqa: F401  (the figures need it; fail early with a clear message)
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ReportError(f"{e.name or 'matplotlib'} is not available to {sys.executable} "
                          "(Debian: apt-get install python3-matplotlib; run the tool with "
                          "/usr/bin/python3)")
    matplotlib.rcParams.update({"svg.hashsalt": "mrtasim", "font.size": 9,
                                "axes.titlesize": 10, "figure.facecolor": "white"})

    if is_sweep(args.directory):
        if args.compare:
            raise UsageError(f"--compare is for run directories; {args.directory} is a sweep "
                             f"directory (it has {SWEEP_FILE})")
        return run_sweep(args, plt)
    if args.x is not None:
        raise UsageError(f"--x is for sweep directories; {args.directory} has no {SWEEP_FILE}")
    if args.compare and is_sweep(args.compare):
        raise UsageError(f"--compare is for run directories; {args.compare} is a sweep "
                         f"directory (it has {SWEEP_FILE})")

    result = Result(args.directory)
    other = Result(args.compare) if args.compare else None
    scenario_path, scenario_text = read_scenario_text(args)
    out_dir = make_out_dir(args)

    figures = Figures(out_dir, plt)
    for name in result.allocators + (other.allocators if other else []):
        figures.colour(name)
    figures.per_priority(result, "completed")
    figures.per_priority(result, "failed")
    figures.load(result)
    period = result.arrival_period()
    bin_size = args.bin or (period if period and period <= 50 else 10)
    smooth = args.smooth or (period * math.ceil(20 / period) if period and period <= 100
                             else 25)
    figures.transfers_over_time(result, bin_size)
    figures.learning(result, smooth)
    if other is not None:
        figures.compare_transfers(result, other)

    page = index_html(result, other, figures.written, scenario_text,
                      os.path.basename(scenario_path) if scenario_path else None)
    return write_index(out_dir, page), figures.written


def read_scenario_text(args):
    """(path, text) of the scenario file shown in index.html: --scenario, else
    DIR/scenario.toml when it exists; (None, None) when there is none."""
    scenario_path = args.scenario
    if scenario_path is None:
        candidate = os.path.join(args.directory, "scenario.toml")
        scenario_path = candidate if os.path.isfile(candidate) else None
    scenario_text = None
    if scenario_path is not None:
        try:
            with open(scenario_path, encoding="utf-8") as f:
                scenario_text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise ReportError(f"{scenario_path}: cannot read: {e}")
    return scenario_path, scenario_text


def make_out_dir(args):
    out_dir = args.out or args.directory
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise ReportError(f"{out_dir}: cannot create the output directory: {e}")
    return out_dir


def write_index(out_dir, page):
    index = os.path.join(out_dir, "index.html")
    try:
        atomic_write(index, lambda f: f.write(page.encode("utf-8")))
    except OSError as e:
        raise ReportError(f"{index}: cannot write: {e}")
    return index


def run_sweep(args, plt):
    """report.py DIR on a directory of `mrtasim sweep`."""
    sweep = Sweep(args.directory)
    layout = SweepLayout(sweep, args.x)
    for option in ("bin", "smooth"):
        if getattr(args, option) is not None:
            warn(f"--{option} is ignored for a sweep directory")
    if layout.left_out:
        warn(f"{sweep.toml_path}: {MAX_PANELS + layout.left_out} panels (one per "
             f"combination of {', '.join(layout.panel_keys)}); drawing the first "
             f"{MAX_PANELS}, {layout.left_out} left out (choose another --x, or vary fewer "
             "keys)")
    for p, q in layout.duplicates:
        warn(f"{sweep.toml_path}: point {p} has the same values as point {q} "
             f"({sweep.point_text(p)}); drawing point {q} only")
    scenario_path, scenario_text = read_scenario_text(args)
    out_dir = make_out_dir(args)

    figures = Figures(out_dir, plt)
    for name in sweep.allocators:
        figures.colour(name)
    metrics = list(SWEEP_METRICS) + [(m, label) for m, label in SWEEP_OPTIONAL_METRICS
                                     if sweep.has_values(m)]
    for metric, label in metrics:
        figures.sweep_metric(sweep, layout, metric, label)
    page = sweep_index_html(sweep, layout, figures.written, scenario_text,
                            os.path.basename(scenario_path) if scenario_path else None)
    return write_index(out_dir, page), figures.written


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        index, written = run(args)
    except UsageError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except ReportError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # never a traceback, unless asked for one
        if os.environ.get("MRTASIM_PLOT_DEBUG"):
            raise
        print(f"{PROG}: error: unexpected failure ({type(e).__name__}: {e}); "
              "set MRTASIM_PLOT_DEBUG=1 for the traceback", file=sys.stderr)
        return 1
    print(f"wrote {index} and {len(written)} figures "
          f"({', '.join(stem for stem, _, _ in written)}; .png and .svg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
