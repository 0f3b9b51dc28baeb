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

The code is the package mrtasim_report beside this script; it is found
there whatever the current directory and however Python was started (-I or
-P leave the script's directory off sys.path).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
# No __pycache__ beside the package: the source tree stays clean and an
# installed copy may be read-only.
sys.dont_write_bytecode = True

from mrtasim_report import main  # noqa: E402  (needs the path above)

if __name__ == "__main__":
    sys.exit(main())
