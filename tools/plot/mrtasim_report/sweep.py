"""A result directory of `mrtasim sweep`: sweep.toml and aggregate.csv."""

import csv
import os

from .errors import ReportError
from .readers import Value, open_csv, parse_float, read_toml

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
# Drawn only when some point has a value (a sweep run with timing, or one
# whose scenario turns on robot failures or lossy messages).
SWEEP_OPTIONAL_METRICS = (
    ("decision_mean_us", "mean decision time (\u00b5s)"),
    ("lost", "tasks lost with a failed robot in the window"),
    ("returned", "tasks a failure returned to their origin in the window"),
    ("availability", "robots up (% of the fleet)"),
    ("messages_delivered", "messages delivered in the window"),
    ("messages_late", "messages delivered late in the window"),
)
SWEEP_AGGREGATE_COLUMNS = ("scenario", "point", "allocator", "metric", "n", "mean", "sd",
                           "ci95_low", "ci95_high")
SWEEP_TABLE_METRIC = "completed_window"


def is_sweep(directory):
    """A directory written by `mrtasim sweep`: it has sweep.toml."""
    return os.path.isfile(os.path.join(directory, SWEEP_FILE))


def quoted_list(items):
    return ", ".join(f"'{x}'" for x in items)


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
