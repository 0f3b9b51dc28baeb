"""mrtasim: multi-robot processing task allocation, simulated in C++.

    import mrtasim
    result = mrtasim.run("scenarios/baseline.toml", replications=3)
    print(result.table())

The engine is the C++ library libmrtasim: every simulation runs there, with
the GIL released; Ctrl-C cancels it. See docs/python.md.
"""

import atexit as _atexit
import os as _os

from . import _core
from ._core import Result, Scenario
from .errors import (BadInputError, CancelledError, Error, InternalError,
                     IOFailureError, PluginFailureError)

__version__ = _core.__version__
FORMAT_VERSION = _core.FORMAT_VERSION

__all__ = ["Scenario", "Result", "run", "sweep", "plugins", "search_path",
           "Error", "BadInputError", "PluginFailureError", "IOFailureError",
           "CancelledError", "InternalError", "__version__"]


def run(scenario, allocators=None, replications=None, jobs=0, progress=False,
        timing=False, contain_failures=True, max_memory=0, set=None):
    """Runs every allocator of `scenario` on every replication, side by side
    on the same traces (common random numbers), and returns a Result.

    scenario: a path (str or os.PathLike) or a Scenario.
    allocators: names to run instead of the scenario's `allocators`.
    replications: instead of the scenario's `replications`.
    jobs: simulations at once; 0 is the number of hardware threads. The
        results do not depend on it.
    progress: print a progress line on stderr.
    timing: measure wall-clock decision times (the only output that is not
        deterministic).
    contain_failures: run in child processes, so a crashing plugin fails
        its own runs only.
    max_memory: refuse a run estimated to need more bytes; 0 is half the
        physical memory.
    set: overrides as `--set` does, {key: value} or ["key=value", ...]
        (with a path only).
    """
    if isinstance(scenario, _os.PathLike):
        scenario = _os.fspath(scenario)
    if not isinstance(scenario, (str, Scenario)):
        raise TypeError(f"scenario must be a path or a mrtasim.Scenario, not {type(scenario).__name__}")
    if isinstance(allocators, str):
        allocators = allocators.split(",")  # "local,auction", as --allocators
    elif allocators is not None:
        allocators = list(allocators)
    replications = _whole("replications", replications)
    jobs = _whole("jobs", jobs)
    max_memory = _whole("max_memory", max_memory)
    return _core._run(scenario, allocators, replications, jobs, timing, progress,
                      contain_failures, max_memory, set)


def sweep(scenario, vary, zip=(), where="", set=None, replications=None, out=None,
          jobs=0, force=False, progress=False, timing=False, contain_failures=True,
          max_memory=0):
    """A resumable parameter campaign, as `mrtasim sweep` (docs/sweeps.md):
    the same grammar (vary=["robots=7,14,20"], zip, where) and the same
    result directory, resumed when run again; max_memory as in run(). Returns a dict: out, ran,
    already_done, failed, completed, seconds, stopped_by, failures."""
    if isinstance(vary, str):
        vary = [vary]
    if isinstance(zip, str):
        zip = [zip]
    replications = _whole("replications", replications)
    jobs = _whole("jobs", jobs)
    max_memory = _whole("max_memory", max_memory)
    return _core._sweep(_os.fspath(scenario), list(vary), list(zip), where, set, replications,
                        _os.fspath(out) if out is not None else "", jobs, force, timing,
                        progress, contain_failures, max_memory)


def _whole(name, value):
    """An integer argument (or None), as int; a TypeError otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise TypeError(f"{name} must be an integer, not {type(value).__name__}")
    return value.__index__()


def plugins():
    """The allocator plugins on the search path: name, version, description,
    capabilities and parameters (name, type, default, limits, description)."""
    return _core.plugins()


def search_path():
    """The folders searched for plugins: the installation's, then
    MRTASIM_PLUGIN_PATH."""
    return _core.search_path()


def _to_pandas(self):
    """The finished runs as a pandas DataFrame, one row per (replication,
    allocator), runs.csv's columns. Needs pandas (Debian python3-pandas)."""
    try:
        import pandas
    except ImportError as error:  # pragma: no cover - depends on the machine
        raise ImportError("Result.to_pandas() needs pandas (Debian: python3-pandas)") from error
    columns = ["replication", "seed", "allocator", *_core.SUMMARY_METRICS]
    return pandas.DataFrame(self.summaries(), columns=columns)


Result.to_pandas = _to_pandas
# Work still running at exit (in a daemon thread) is cancelled and waited for.
_atexit.register(_core._cancel_all)
