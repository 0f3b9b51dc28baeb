"""A result directory of `mrtasim run`: summary.json, cycles.csv (or
cycles_all.csv) and, when replicated, aggregate.csv."""

import math
import os

from .errors import ReportError
from .readers import Value, as_number, get_key, parse_float, read_json, read_rows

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
