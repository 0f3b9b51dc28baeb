"""Readers of the input files: JSON, CSV and TOML, each error a
ReportError naming the file (and the line, key or column); and Value, one
metric's mean with its confidence interval."""

import csv
import json
import math
import sys

from .errors import ReportError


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
    return rows_of(path, reader, f, header)


def rows_of(path, reader, f, header):
    """The rows left in an open_csv reader, as (line, {column: text}); the
    file is closed after. A row longer or shorter than the header is refused."""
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
