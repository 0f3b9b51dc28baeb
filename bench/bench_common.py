"""What the Python benchmarks of bench/ share: importing mrtasim with a clear
message when it is not on the path, the repository's folders, medians and
the output (a table or JSON)."""

import json
import pathlib
import statistics
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
BASELINE = ROOT / "scenarios" / "baseline.toml"


def import_mrtasim(script):
    """The mrtasim package, or exit with status 2 (nothing measured) and
    the line that makes it importable from the build tree."""
    try:
        import mrtasim  # noqa: F401 - the caller's module
        import mrtasim.env  # noqa: F401
    except ImportError as error:
        print(f"{script}: cannot import mrtasim ({error}); from the build tree: "
              f"PYTHONPATH=build/release/python; nothing measured", file=sys.stderr)
        sys.exit(2)
    return sys.modules["mrtasim"]


def shown(path):
    """A path as the output shows it: relative to the repository when inside."""
    resolved = pathlib.Path(path).resolve()
    return str(resolved.relative_to(ROOT)) if resolved.is_relative_to(ROOT) else str(path)


def median(values):
    return statistics.median(values)


def print_rows(rows, columns, as_json, meta):
    """rows: dicts; columns: (key, heading, format) of the table. JSON
    prints meta and every row with all its keys (the repetitions too)."""
    if as_json:
        json.dump({**meta, "rows": rows}, sys.stdout, indent=2)
        print()
        return
    cells = [[heading for _, heading, _ in columns]]
    for row in rows:
        cells.append([fmt.format(row[key]) for key, _, fmt in columns])
    widths = [max(len(line[i]) for line in cells) for i in range(len(columns))]
    for n, line in enumerate(cells):
        print("  ".join(cell.rjust(width) for cell, width in zip(line, widths)))
        if n == 0:
            print("  ".join("-" * width for width in widths))
    for key, value in meta.items():
        print(f"{key}: {value}")
