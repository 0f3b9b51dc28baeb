"""The two failures of report.py and its warnings: the program name that
prefixes every message, and the exceptions main() turns into exit status 1
(bad input, a failed write) and 2 (bad usage)."""

import sys

PROG = "report.py"


class ReportError(Exception):
    """Bad input or a failed write: the message names the file."""


class UsageError(ReportError):
    """A bad combination of options and directories (exit status 2)."""


def warn(text):
    print(f"{PROG}: warning: {text}", file=sys.stderr)
