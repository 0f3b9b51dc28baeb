"""mrtasim_report: figures and an HTML page from an mrtasim result directory.

The code of tools/plot/report.py (see its docstring and docs/figures.md),
one module per job: errors (the failures and warnings), readers (JSON, CSV
and TOML input), result (a run directory), sweep and layout (a sweep
directory and how its points are drawn), claims and claims_html (a directory
of `mrtasim claims`: its files, its figure and its page), figures, html
(index.html), files (atomic writes) and cli (the command line). Only the standard library is
imported here; numpy and matplotlib are imported when a report is drawn.
"""

from .cli import main

__all__ = ["main"]
