"""How the points of a sweep are placed in a figure: the x axis, its
scale and ticks, and the panels."""

import math

from .errors import ReportError

MAX_PANELS = 12
MAX_TICKS = 12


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
