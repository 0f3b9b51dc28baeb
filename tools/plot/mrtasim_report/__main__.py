"""python3 -m mrtasim_report DIR ...: the same as report.py DIR ...."""

import sys

from .cli import main

sys.exit(main())
