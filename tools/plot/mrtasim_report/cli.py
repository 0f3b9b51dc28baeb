"""The command line of report.py: options, the run of a result or sweep
directory, and the exit status."""

import argparse
import math
import os
import sys

from .claims import CLAIMS_FILE, ClaimsDirectory, draw_claims_figure, is_claims
from .claims_html import claims_index_html
from .errors import PROG, ReportError, UsageError, warn
from .figures import Figures
from .files import make_out_dir, write_index
from .html import index_html, sweep_index_html
from .layout import MAX_PANELS, SweepLayout
from .result import Result
from .sweep import SWEEP_FILE, SWEEP_METRICS, SWEEP_OPTIONAL_METRICS, Sweep, is_sweep


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, description="Figures (PNG and SVG) and index.html from an mrtasim "
        "result directory (summary.json, cycles.csv and, when replicated, aggregate.csv), "
        "from a sweep directory of `mrtasim sweep` (sweep.toml and aggregate.csv), or from "
        "the directory of `mrtasim claims` (claims.csv).")
    parser.add_argument("directory", metavar="DIR",
                        help="result directory of `mrtasim run`, of `mrtasim sweep` (it "
                        "has sweep.toml) or of `mrtasim claims` (it has claims.csv)")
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

    # A claims directory first: it holds sweep directories, one per scenario,
    # but has no sweep.toml of its own.
    if is_claims(args.directory):
        for option in ("compare", "x"):
            if getattr(args, option) is not None:
                raise UsageError(f"--{option} is for "
                                 + ("run" if option == "compare" else "sweep")
                                 + f" directories; {args.directory} is a claims directory "
                                 f"(it has {CLAIMS_FILE})")
        return run_claims(args)
    if args.compare and is_claims(args.compare):
        raise UsageError(f"--compare is for run directories; {args.compare} is a claims "
                         f"directory (it has {CLAIMS_FILE})")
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


def run_claims(args):
    """report.py DIR on a directory of `mrtasim claims`."""
    claims = ClaimsDirectory(args.directory)
    for option in ("bin", "smooth", "scenario"):
        if getattr(args, option) is not None:
            warn(f"--{option} is ignored for a claims directory")
    out_dir = make_out_dir(args)
    reading = claims.point_text(0)
    several = len(claims.points) > 1
    title = (f"{claims.name}: claims at point 0" + (f" ({reading})" if reading else "")
             + (f"\n(family-wise confidence {100 * claims.confidence:g} %, Holm; each interval "
                "at its claim's level)" if claims.confidence is not None else ""))
    draw_claims_figure(claims.table, os.path.join(out_dir, "claims"), title)
    caption = ("One row per claim" + (" at point 0, the reference reading" if several else "")
               + ", in the order of the claims file: the interval of the comparison that "
               "decides it (bar) at the claim's level, its estimate (marker), the claimed "
               "threshold (vertical line) with the side where the claim holds shaded, and the "
               "verdict with n and, when undecided, the replications that would likely decide "
               "it. Each row has its own scale: the claims' units differ.")
    written = [("claims", "Claims: verdicts and intervals", caption)]
    page = claims_index_html(claims, written)
    return write_index(out_dir, page), written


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
    print(f"wrote {index} and {len(written)} figure{'s' if len(written) != 1 else ''} "
          f"({', '.join(stem for stem, _, _ in written)}; .png and .svg)")
    return 0
