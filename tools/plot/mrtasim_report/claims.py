"""A result directory of `mrtasim claims` (docs/claims.md): claims.csv (one
row per point and claim), claims.toml (the claims file as given) and, with
--vary, sensitivity.csv (one row per claim) and readings.csv (one row per
point); and the figure of the verdicts at point 0, claims.png/.svg.

read_claims_csv() and draw_claims_figure() stand alone (the docs can draw
the figure of a claims.csv without the rest of the report)."""

import math
import os

from .errors import ReportError, warn
from .files import atomic_write
from .readers import open_csv, parse_float, read_toml, rows_of

CLAIMS_FILE = "claims.csv"
CLAIMS_TOML = "claims.toml"
SENSITIVITY_FILE = "sensitivity.csv"
READINGS_FILE = "readings.csv"
VERDICTS = ("holds", "fails", "undecided", "invalid")
RELATIONS = (">", ">=", "<", "<=")
# The columns of claims.csv after the varied keys, in the order of
# docs/claims.md "Output"; the keys are the columns between 'point' and 'claim'.
CLAIMS_COLUMNS = ("claim", "verdict", "n", "comparison", "relation", "estimate", "ci_low",
                  "ci_high", "threshold", "level", "p_value", "replications_needed", "note",
                  "text")
CLAIMS_NUMBERS = ("estimate", "ci_low", "ci_high", "threshold", "level", "p_value")
SENSITIVITY_COLUMNS = ("claim", "reference", "holds", "fails", "undecided", "invalid",
                       "flipped_by", "text")
READINGS_COLUMNS = ("changes", "holds", "fails", "undecided", "invalid")
# docs/claims.md: "inf when no n up to 10,000,000 decides it".
MAX_REPLICATIONS = 10_000_000

# Colour and marker of each verdict: the marker tells them apart without
# the colour (a filled circle holds, a cross fails, a hollow diamond is
# undecided; an invalid claim has no interval).
VERDICT_STYLE = {
    "holds": {"colour": "#2e8540", "marker": "o", "face": "#2e8540"},
    "fails": {"colour": "#c0392b", "marker": "X", "face": "#c0392b"},
    "undecided": {"colour": "#d68910", "marker": "D", "face": "white"},
    "invalid": {"colour": "#7f7f7f", "marker": "s", "face": "white"},
}
HOLDS_SIDE = "#2e8540"
# The same settings as cli.run(), so that the figure drawn on its own is
# the same file: a fixed SVG hash salt keeps the SVG byte-identical.
RC_PARAMS = {"svg.hashsalt": "mrtasim", "font.size": 9, "axes.titlesize": 10,
             "figure.facecolor": "white"}


def is_claims(directory):
    """A directory written by `mrtasim claims`: it has claims.csv or
    claims.toml (and, at its top level, no sweep.toml)."""
    return any(os.path.isfile(os.path.join(directory, name))
               for name in (CLAIMS_FILE, CLAIMS_TOML))


class ClaimRow:
    """One row of claims.csv: a claim judged at one point (one reading)."""

    __slots__ = ("line", "point", "reading", "claim", "verdict", "n", "comparison", "relation",
                 "estimate", "ci_low", "ci_high", "threshold", "level", "p_value",
                 "replications_needed", "note", "text")

    def __repr__(self):
        return f"ClaimRow(point={self.point}, claim={self.claim!r}, verdict={self.verdict!r})"

    def has_interval(self):
        return self.ci_low is not None and self.ci_high is not None


class ClaimsTable(list):
    """The rows of claims.csv in file order, with the file (path) and the
    varied keys (keys: the columns between 'point' and 'claim')."""

    def __init__(self, rows=(), path=CLAIMS_FILE, keys=()):
        super().__init__(rows)
        self.path = path
        self.keys = list(keys)

    def points(self):
        """point -> its values, one per key, in point order."""
        seen = {}
        for row in self:
            seen.setdefault(row.point, tuple(v for _, v in row.reading))
        return dict(sorted(seen.items()))

    def at(self, point):
        return [row for row in self if row.point == point]


def _csv_rows(path, required):
    """(header, [(line, {column: text})]) of a CSV file; every required
    column present, every row as long as the header."""
    reader, f, header = open_csv(path, ())
    missing = [c for c in required if c not in header]
    if missing:
        f.close()
        raise ReportError(f"{path}:1: missing column{'s' if len(missing) > 1 else ''} "
                          + ", ".join(f"'{c}'" for c in missing)
                          + f" (the header is: {','.join(header)})")
    twice = [c for i, c in enumerate(header) if c in header[:i]]
    if twice:
        f.close()
        raise ReportError(f"{path}:1: column '{twice[0]}' appears twice")
    return header, rows_of(path, reader, f, header)


def _key_columns(path, header, first, last):
    """The varied keys: the columns between `first` and `last`."""
    i, j = header.index(first), header.index(last)
    if j < i:
        raise ReportError(f"{path}:1: column '{last}' comes before column '{first}'; the "
                          f"varied keys are the columns between them")
    return header[i + 1:j]


def _count(text, path, line, column):
    text = (text or "").strip()
    if not text.isdigit():
        raise ReportError(f"{path}:{line}: column '{column}' is not a count: {text!r}")
    return int(text)


def _verdict(text, path, line, column):
    text = (text or "").strip()
    if text not in VERDICTS:
        raise ReportError(f"{path}:{line}: column '{column}' is {text!r}, not one of "
                          + ", ".join(VERDICTS))
    return text


def _parse_row(path, line, record, keys):
    """A ClaimRow from one record of claims.csv (a dict of its texts)."""
    row = ClaimRow()
    row.line = line
    row.point = _count(record["point"], path, line, "point")
    row.reading = tuple((k, (record[k] or "").strip()) for k in keys)
    row.claim = (record["claim"] or "").strip()
    if not row.claim:
        raise ReportError(f"{path}:{line}: column 'claim' is empty")
    row.verdict = _verdict(record["verdict"], path, line, "verdict")
    row.n = _count(record["n"], path, line, "n")
    row.comparison = (record["comparison"] or "").strip()
    row.relation = (record["relation"] or "").strip()
    invalid = row.verdict == "invalid"
    if row.relation not in RELATIONS and not (invalid and row.relation == ""):
        raise ReportError(f"{path}:{line}: column 'relation' is {row.relation!r}, not one of "
                          + ", ".join(RELATIONS))
    for column in CLAIMS_NUMBERS:
        # An invalid claim may have no numbers (docs/claims.md: a division
        # by zero, or fewer than 2 replications); every other has them all.
        value = parse_float(record[column], path, line, column, allow_empty=invalid)
        if value is not None and not math.isfinite(value):
            raise ReportError(f"{path}:{line}: column '{column}' is not a finite number: "
                              f"{record[column].strip()!r}")
        setattr(row, column, value)
    if row.ci_low is not None and row.ci_high is not None and row.ci_low > row.ci_high:
        raise ReportError(f"{path}:{line}: column 'ci_low' ({record['ci_low'].strip()}) is "
                          f"above column 'ci_high' ({record['ci_high'].strip()})")
    if (row.ci_low is None) != (row.ci_high is None):
        raise ReportError(f"{path}:{line}: column '{'ci_low' if row.ci_low is None else 'ci_high'}'"
                          " is empty, but the other end of the interval is not")
    # 1 is allowed: a level such as 0.9999996 is written rounded (6 decimals).
    if row.level is not None and not 0 < row.level <= 1:
        raise ReportError(f"{path}:{line}: column 'level' is {record['level'].strip()}, not a "
                          "confidence in (0, 1]")
    if row.p_value is not None and not 0 <= row.p_value <= 1:
        raise ReportError(f"{path}:{line}: column 'p_value' is {record['p_value'].strip()}, not "
                          "a probability in [0, 1]")
    needed = (record["replications_needed"] or "").strip()
    if needed == "":
        row.replications_needed = None
    elif needed.lower() in ("inf", "+inf", "infinity"):
        row.replications_needed = math.inf
    elif needed.isdigit() and int(needed) >= 1:
        row.replications_needed = int(needed)
    else:
        raise ReportError(f"{path}:{line}: column 'replications_needed' is {needed!r}, not a "
                          "count >= 1, 'inf' or empty")
    row.note = (record["note"] or "").strip()
    row.text = record["text"] or ""
    return row


def read_claims_csv(path):
    """The rows of claims.csv (a ClaimsTable: a list of ClaimRow in file
    order, with .keys and .path). Refuses a missing column, a verdict that is
    not one of the four words, a non-number where a number belongs, a
    repeated (point, claim) and a point whose key values differ between its
    rows, naming the file, the line and the column."""
    if not os.path.exists(path):
        raise ReportError(f"{path}: not found (did `mrtasim claims` finish?)")
    header, records = _csv_rows(path, ("point",) + CLAIMS_COLUMNS)
    keys = _key_columns(path, header, "point", "claim")
    table = ClaimsTable(path=path, keys=keys)
    seen = {}
    values = {}
    for line, record in records:
        row = _parse_row(path, line, record, keys)
        if (row.point, row.claim) in seen:
            raise ReportError(f"{path}:{line}: a second row for point {row.point}, claim "
                              f"'{row.claim}' (the first is line {seen[(row.point, row.claim)]})")
        seen[(row.point, row.claim)] = line
        first = values.setdefault(row.point, (line, row.reading))
        for (key, got), (_, want) in zip(row.reading, first[1]):
            if got != want:
                raise ReportError(f"{path}:{line}: column '{key}' is {got!r}, but point "
                                  f"{row.point} has {want!r} on line {first[0]}")
        table.append(row)
    if not table:
        raise ReportError(f"{path}: no rows")
    if 0 not in values:
        raise ReportError(f"{path}: no row for point 0 (the reference reading)")
    return table


def reference_rows(rows):
    """The rows of the reference reading (point 0, or the lowest point in
    rows) in their order; rows are ClaimRow objects or, as csv.DictReader
    gives them, dicts of the texts of claims.csv (the other columns of a
    dict are its varied keys)."""
    parsed = []
    for i, row in enumerate(rows):
        if not isinstance(row, ClaimRow):
            missing = [c for c in ("point",) + CLAIMS_COLUMNS if c not in row]
            if missing:
                raise ReportError(f"row {i}: missing column{'s' if len(missing) > 1 else ''} "
                                  + ", ".join(f"'{c}'" for c in missing))
            keys = [k for k in row if k != "point" and k not in CLAIMS_COLUMNS]
            row = _parse_row("claims rows", i + 2, row, keys)
        parsed.append(row)
    if not parsed:
        return []
    first = min(row.point for row in parsed)
    return [row for row in parsed if row.point == first]


class Sensitivity:
    """One row of sensitivity.csv: a claim over every point."""

    __slots__ = ("line", "claim", "reference", "counts", "flipped_by", "text")


class Reading:
    """One row of readings.csv: a point, how many choices differ from point
    0 and how many claims get each verdict."""

    __slots__ = ("line", "point", "values", "changes", "counts")

    def all_hold(self):
        return self.counts["holds"] > 0 and all(self.counts[v] == 0 for v in VERDICTS[1:])


def read_sensitivity_csv(path, claims):
    """The rows of sensitivity.csv; claims: the claim ids of claims.csv."""
    _, records = _csv_rows(path, SENSITIVITY_COLUMNS)
    rows, seen = [], {}
    for line, record in records:
        row = Sensitivity()
        row.line = line
        row.claim = (record["claim"] or "").strip()
        if row.claim not in claims:
            raise ReportError(f"{path}:{line}: column 'claim' is {row.claim!r}, which is not a "
                              f"claim of {CLAIMS_FILE}")
        if row.claim in seen:
            raise ReportError(f"{path}:{line}: a second row for claim '{row.claim}' (the first "
                              f"is line {seen[row.claim]})")
        seen[row.claim] = line
        row.reference = _verdict(record["reference"], path, line, "reference")
        row.counts = {v: _count(record[v], path, line, v) for v in VERDICTS}
        row.flipped_by = [part.strip() for part in (record["flipped_by"] or "").split(";")
                          if part.strip()]
        row.text = record["text"] or ""
        rows.append(row)
    if not rows:
        raise ReportError(f"{path}: no rows")
    return rows


def read_readings_csv(path, table):
    """The rows of readings.csv, whose key columns (between 'point' and
    'changes') and points must be those of claims.csv (table)."""
    header, records = _csv_rows(path, ("point",) + READINGS_COLUMNS)
    keys = _key_columns(path, header, "point", "changes")
    if keys != table.keys:
        quoted = ", ".join(f"'{k}'" for k in keys) or "none"
        raise ReportError(f"{path}:1: the key columns (between 'point' and 'changes') are "
                          f"{quoted}, but those of {table.path} are "
                          f"{', '.join(repr(k) for k in table.keys) or 'none'}")
    points = table.points()
    rows, seen = [], {}
    for line, record in records:
        row = Reading()
        row.line = line
        row.point = _count(record["point"], path, line, "point")
        if row.point in seen:
            raise ReportError(f"{path}:{line}: a second row for point {row.point} (the first "
                              f"is line {seen[row.point]})")
        seen[row.point] = line
        row.values = tuple((record[k] or "").strip() for k in keys)
        if row.point in points:
            for key, got, want in zip(keys, row.values, points[row.point]):
                if got != want:
                    raise ReportError(f"{path}:{line}: column '{key}' is {got!r}, but point "
                                      f"{row.point} of {table.path} has {want!r}")
        row.changes = _count(record["changes"], path, line, "changes")
        row.counts = {v: _count(record[v], path, line, v) for v in VERDICTS}
        rows.append(row)
    if not rows:
        raise ReportError(f"{path}: no rows")
    return rows


def nearest_reading(readings):
    """The nearest reading under which every claim holds (docs/claims.md:
    the fewest changes from point 0, ties to the first point), or None."""
    holding = [r for r in readings if r.all_hold()]
    return min(holding, key=lambda r: (r.changes, r.point)) if holding else None


class ClaimsDirectory:
    """A result directory of `mrtasim claims`: claims.csv, claims.toml when
    it is there, and sensitivity.csv and readings.csv when --vary wrote them."""

    def __init__(self, directory):
        if not os.path.isdir(directory):
            raise ReportError(f"{directory}: not a directory")
        self.directory = directory
        self.csv_path = os.path.join(directory, CLAIMS_FILE)
        self.toml_path = os.path.join(directory, CLAIMS_TOML)
        self.table = read_claims_csv(self.csv_path)
        self.reference = self.table.at(0)
        self.points = self.table.points()
        self.toml_text = None
        self.name = os.path.basename(os.path.normpath(os.path.abspath(directory)))
        self.confidence = None
        self.scenarios = []    # (id, description)
        self.expressions = {}  # claim id -> (expr, scenario, margin)
        if os.path.isfile(self.toml_path):
            self._read_toml()
        ids = [row.claim for row in self.reference]
        self.sensitivity = None
        self.readings = None
        path = os.path.join(directory, SENSITIVITY_FILE)
        if os.path.exists(path):
            self.sensitivity = read_sensitivity_csv(path, set(ids))
            verdicts = {row.claim: row.verdict for row in self.reference}
            for row in self.sensitivity:
                if row.reference != verdicts[row.claim]:
                    warn(f"{path}:{row.line}: claim '{row.claim}' has the reference verdict "
                         f"'{row.reference}', but point 0 of {self.csv_path} says "
                         f"'{verdicts[row.claim]}'")
        path = os.path.join(directory, READINGS_FILE)
        if os.path.exists(path):
            self.readings = read_readings_csv(path, self.table)

    def _read_toml(self):
        path = self.toml_path
        doc = read_toml(path)
        try:
            with open(path, encoding="utf-8") as f:
                self.toml_text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise ReportError(f"{path}: cannot read: {e}")

        def get(table, key, kinds, where):
            value = table.get(key)
            if value is None:
                return None
            if isinstance(value, bool) or not isinstance(value, kinds):
                raise ReportError(f"{path}: '{where}{key}' has an unexpected type: {value!r}")
            return value

        study = get(doc, "study", dict, "") or {}
        self.name = get(study, "name", str, "study.") or self.name
        confidence = get(study, "confidence", (int, float), "study.")
        self.confidence = 0.95 if confidence is None else float(confidence)
        scenarios = get(doc, "scenarios", dict, "") or {}
        for sid, entry in scenarios.items():
            if not isinstance(entry, dict):
                raise ReportError(f"{path}: 'scenarios.{sid}' is not a table")
            where = f"scenarios.{sid}."
            parts = []
            if get(entry, "file", str, where):
                parts.append(f"file {entry['file']}")
            if get(entry, "results", str, where):
                parts.append(f"results {entry['results']}")
            overrides = get(entry, "set", list, where) or []
            if overrides:
                parts.append("set " + ", ".join(str(x) for x in overrides))
            self.scenarios.append((sid, "; ".join(parts)))
        claims = get(doc, "claim", list, "") or []
        for i, entry in enumerate(claims):
            if not isinstance(entry, dict):
                raise ReportError(f"{path}: 'claim[{i}]' is not a table")
            where = f"claim[{i}]."
            cid = get(entry, "id", str, where)
            if cid:
                margin = get(entry, "margin", (str, int, float), where)
                self.expressions[cid] = (get(entry, "expr", str, where) or "",
                                         get(entry, "scenario", str, where) or "",
                                         "" if margin is None else str(margin))

    def counts(self, rows=None):
        rows = self.reference if rows is None else rows
        return {v: sum(1 for r in rows if r.verdict == v) for v in VERDICTS}

    def point_text(self, p):
        return ", ".join(f"{k}={v}" for k, v in zip(self.table.keys, self.points.get(p, ())))


# -- numbers as text (the figure and index.html write them the same way)

def decimals(values):
    """Decimals that give the largest of values 3 significant digits."""
    finite = [abs(v) for v in values if v is not None and math.isfinite(v)]
    scale = max(finite, default=0)
    places = 0 if scale == 0 else min(max(2 - math.floor(math.log10(scale)), 0), 6)
    return places


def row_decimals(row):
    """Decimals to write a row's numbers with: 3 significant digits of the
    largest, and at least 2 of the interval's width."""
    places = decimals([row.estimate, row.ci_low, row.ci_high, row.threshold])
    if row.has_interval() and row.ci_high > row.ci_low:
        width = row.ci_high - row.ci_low
        places = max(places, min(max(1 - math.floor(math.log10(width)), 0), 6))
    return places


def fmt_number(value, places):
    if value is None:
        return "\u2013"
    text = f"{value:.{places}f}"
    if float(text) == 0:
        text = text.lstrip("-")    # no "-0" (a negated zero threshold)
    return text.replace("-", "\u2212")


def fmt_level(level):
    return "\u2013" if level is None else f"{100 * level:.4g}\u00a0%"


def fmt_needed(row):
    """replications_needed as text, or None when there is none."""
    if row.replications_needed is None:
        return None
    if row.replications_needed == math.inf:
        return f"none up to {MAX_REPLICATIONS:,}"
    return f"{row.replications_needed:,}"


def interval_text(row):
    places = row_decimals(row)
    if not row.has_interval():
        return fmt_number(row.estimate, places)
    return (f"{fmt_number(row.estimate, places)} [{fmt_number(row.ci_low, places)}, "
            f"{fmt_number(row.ci_high, places)}]")


def claimed_text(row):
    """What the claim says of the estimate: 'relation threshold', e.g. '> 0'."""
    if not row.relation or row.threshold is None:
        return ""
    if row.threshold == 0:    # no margin: "> 0", not "> 0.00"
        return f"{row.relation} 0"
    # A margin keeps its own digits, however large the estimate (9.07, not 9).
    places = max(row_decimals(row), decimals([row.threshold]))
    return f"{row.relation} {fmt_number(row.threshold, places)}"


def verdict_detail(row):
    """The lines right of a row of the figure, below the verdict: n and, for
    an undecided claim, the replications that would likely decide it."""
    parts = [f"n = {row.n}"]
    needed = fmt_needed(row)
    if row.verdict == "undecided" and needed is not None:
        parts.append(f"decided by no n \u2264 {MAX_REPLICATIONS:,}"
                     if row.replications_needed == math.inf
                     else f"\u2248 {needed} replications to decide")
    return parts


# -- the figure

def draw_claims_figure(rows, out_base, title=None):
    """Draws the claims of the reference reading (point 0) of rows (as
    read_claims_csv returns them) as out_base.png and out_base.svg, each
    written atomically; returns the two paths. One row per claim, in file
    order: the claim id on the left; on an axis of its own (the claims'
    units differ) the interval [ci_low, ci_high] as a bar with the estimate
    as a marker, a vertical line at the threshold and the side of it where
    the claim holds shaded; on the right the verdict with n and, for an
    undecided claim, the replications that would likely decide it."""
    import matplotlib
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    rows = reference_rows(rows)
    if not rows:
        raise ReportError(f"{out_base}: no claims to draw")
    count = len(rows)
    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(10, 0.62 * count + 1.5), layout="constrained")
        grid = fig.add_gridspec(count + 1, 1, height_ratios=[1] * count + [0.55])
        for i, row in enumerate(rows):
            _draw_row(fig.add_subplot(grid[i, 0]), row)
        strip = fig.add_subplot(grid[count, 0])
        strip.axis("off")
        handles = [Line2D([], [], color=to_rgba(s["colour"], 0.45), lw=5, marker=s["marker"],
                          markersize=7, markerfacecolor=s["face"], markeredgecolor=s["colour"],
                          label=verdict)
                   for verdict, s in VERDICT_STYLE.items()]
        handles[-1] = Line2D([], [], ls="none", marker=VERDICT_STYLE["invalid"]["marker"],
                             markersize=7, markerfacecolor="white",
                             markeredgecolor=VERDICT_STYLE["invalid"]["colour"],
                             label="invalid (no interval)")
        handles += [Line2D([], [], color="#222222", lw=1.2, label="threshold"),
                    Patch(facecolor=HOLDS_SIDE, alpha=0.12, label="side where it holds")]
        strip.legend(handles=handles, loc="center", ncols=len(handles), fontsize=8,
                     frameon=False, handlelength=2.2,
                     title="verdict (bar: the interval at the claim's level; marker: the "
                           "estimate)", title_fontsize=8)
        reading = ", ".join(f"{k}={v}" for k, v in rows[0].reading)
        fig.suptitle(title or ("Claims at point 0, the reference reading"
                               + (f" ({reading})" if reading else "")), fontsize=11)
        paths = []
        for ext in ("png", "svg"):
            path = f"{out_base}.{ext}"
            if ext == "png":
                meta, kwargs = {"Software": None}, {"dpi": 120}
            else:
                meta, kwargs = {"Date": None, "Creator": None}, {}
            try:
                atomic_write(path, lambda f: fig.savefig(f, format=ext, metadata=meta,
                                                         **kwargs))
            except OSError as e:
                raise ReportError(f"{path}: cannot write: {e}")
            paths.append(path)
    return paths


def _draw_row(ax, row):
    from matplotlib.ticker import MaxNLocator
    style = VERDICT_STYLE[row.verdict]
    values = [v for v in (row.ci_low, row.ci_high, row.estimate, row.threshold)
              if v is not None]
    if values:
        low, high = min(values), max(values)
        span = high - low
        if span == 0:    # sd = 0 at the threshold: a fixed width around it
            span = abs(low) * 0.4 if low != 0 else 2.0
            low, high = low - span / 2, high + span / 2
        pad = 0.12 * span
        left, right = low - pad, high + pad
    else:
        left, right = -1.0, 1.0
    if row.threshold is not None:
        if row.relation in (">", ">="):
            ax.axvspan(row.threshold, right, color=HOLDS_SIDE, alpha=0.12, lw=0, zorder=0)
        elif row.relation in ("<", "<="):
            ax.axvspan(left, row.threshold, color=HOLDS_SIDE, alpha=0.12, lw=0, zorder=0)
        ax.axvline(row.threshold, color="#222222", lw=1.2, zorder=2)
    if row.has_interval():
        ax.plot([row.ci_low, row.ci_high], [0, 0], color=style["colour"], lw=6, alpha=0.45,
                solid_capstyle="butt", zorder=3)
        # Caps, so that a zero-width interval (every e_r the same) still shows.
        ax.plot([row.ci_low, row.ci_high], [0, 0], ls="none", marker="|", markersize=11,
                markeredgewidth=1.5, color=style["colour"], zorder=3)
    if row.estimate is not None:
        ax.plot([row.estimate], [0], ls="none", marker=style["marker"], markersize=7,
                markerfacecolor=style["face"], markeredgecolor=style["colour"],
                markeredgewidth=1.3, zorder=4)
    if row.verdict == "invalid" and not row.has_interval():
        ax.text(0.5, 0.5, "no interval" + (f": {row.note}" if row.note else ""),
                transform=ax.transAxes, ha="center", va="center", fontsize=7.5,
                color="#555555", style="italic", wrap=False, clip_on=True)
    ax.set_xlim(left, right)
    ax.set_ylim(-1, 1)
    ax.set_yticks([])
    if values:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
    else:    # an invalid claim without numbers: no scale to show
        ax.set_xticks([])
    ax.tick_params(axis="x", labelsize=7, length=3, pad=1.5)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.spines["bottom"].set_color("#999999")
    claimed = claimed_text(row)
    ax.set_title(row.comparison + (f"   (claimed: estimate {claimed})" if claimed else ""),
                 loc="left", fontsize=7, color="#555555", pad=2)
    ax.text(-0.015, 0.5, row.claim, transform=ax.transAxes, ha="right", va="center",
            fontsize=9, fontweight="bold")
    ax.text(1.015, 0.55, row.verdict, transform=ax.transAxes, ha="left", va="bottom",
            fontsize=9, fontweight="bold", color=style["colour"])
    detail = verdict_detail(row)
    if row.has_interval():
        detail.append(f"{interval_text(row)} at {fmt_level(row.level)}")
    ax.text(1.015, 0.45, "\n".join(detail), transform=ax.transAxes, ha="left", va="top",
            fontsize=7, color="#444444", linespacing=1.2)
