"""mrtasim: multi-robot processing task allocation, simulated in C++.

    import mrtasim
    result = mrtasim.run("scenarios/baseline.toml", replications=3)
    print(result.table())

The engine is the C++ library libmrtasim: every simulation runs there, with
the GIL released; Ctrl-C cancels it. See docs/python.md.
"""

import atexit as _atexit
import os as _os
import warnings as _warnings

from . import _core
from ._core import (Answer, Event, Result, RobotState, RunInfo, Scenario, Task, Turn, OK,
                    E_NO_FIT, E_NOT_PENDING, E_OUT_OF_RANGE, E_NOT_ALLOWED, E_ALREADY_MOVED,
                    E_BAD_ARGUMENT, E_NO_OFFER, E_AT_DEADLINE, EVENT_STARTED, EVENT_COMPLETED,
                    EVENT_FAILED, EVENT_PREEMPTED, EVENT_TRANSFERRED, EVENT_POSTPONED,
                    EVENT_LOST, EVENT_RETURNED)
from .allocator import Allocator
from .errors import (BadInputError, CancelledError, Error, InternalError,
                     IOFailureError, PluginFailureError)

__version__ = _core.__version__
FORMAT_VERSION = _core.FORMAT_VERSION

__all__ = ["Scenario", "Result", "run", "sweep", "claims", "plugins", "search_path",
           "Allocator", "Turn", "Task", "RobotState", "Answer", "Event", "RunInfo",
           "Error", "BadInputError", "PluginFailureError", "IOFailureError",
           "CancelledError", "InternalError", "__version__",
           "OK", "E_NO_FIT", "E_NOT_PENDING", "E_OUT_OF_RANGE", "E_NOT_ALLOWED",
           "E_ALREADY_MOVED", "E_BAD_ARGUMENT", "E_NO_OFFER", "E_AT_DEADLINE",
           "EVENT_STARTED", "EVENT_COMPLETED", "EVENT_FAILED", "EVENT_PREEMPTED",
           "EVENT_TRANSFERRED", "EVENT_POSTPONED", "EVENT_LOST", "EVENT_RETURNED"]


def run(scenario, allocators=None, replications=None, jobs=0, progress=False,
        timing=False, contain_failures=True, max_memory=0, set=None):
    """Runs every allocator of `scenario` on every replication, side by side
    on the same traces (common random numbers), and returns a Result.

    scenario: a path (str or os.PathLike) or a Scenario.
    allocators: the allocators to run instead of the scenario's
        `allocators`: names of its tables or of plugins ("local,auction" or a
        list), and allocators written in Python (docs/python.md): a class,
        (name, class) or (name, class, {parameter: value}). A Python
        allocator's random stream follows its name, as a plugin's does.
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
    python_allocators = []
    if isinstance(allocators, str):
        allocators = allocators.split(",")  # "local,auction", as --allocators
    elif allocators is not None:
        allocators, python_allocators = _allocator_entries(allocators)
    replications = _whole("replications", replications)
    jobs = _whole("jobs", jobs)
    max_memory = _whole("max_memory", max_memory)
    return _core._run(scenario, allocators, replications, jobs, timing, progress,
                      contain_failures, max_memory, set, python_allocators)


def _allocator_entries(allocators):
    """The names of run()'s `allocators`, and its Python allocators as
    (name, class, parameters)."""
    names, python = [], []
    for item in allocators:
        if isinstance(item, str):
            names.append(item)
            continue
        params = {}
        if isinstance(item, tuple):
            if len(item) not in (2, 3) or not isinstance(item[0], str):
                raise TypeError("an allocator given as a tuple is (name, class) or "
                                "(name, class, {parameter: value})")
            name, cls = item[0], item[1]
            if len(item) == 3:
                params = dict(item[2])
        elif isinstance(item, type):
            cls = item
            name = getattr(cls, "name", None) or cls.__name__
        else:
            raise TypeError("an allocator is a name, a class, (name, class) or "
                            f"(name, class, parameters), not {type(item).__name__}")
        if not isinstance(cls, type):
            raise TypeError(f"allocator '{name}': {cls!r} is not a class")
        if not name or not isinstance(name, str):
            raise TypeError(f"allocator {cls!r}: its name must be a non-empty str")
        if name in names:
            raise ValueError(f"allocator '{name}' is given twice")
        names.append(name)
        python.append((name, cls, params))
    return names, python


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


def claims(path, vary=(), zip=(), where="", replications=None, out=None, jobs=0,
           force=False, progress=False, contain_failures=True, max_memory=None):
    """Judges the claims of a claims file, as `mrtasim claims` (docs/claims.md):
    the same study runs (or reuses) what the claims need, one sweep campaign
    per scenario in out/<id>/, and writes the same claims.csv (and with
    `vary`, sensitivity.csv and readings.csv) into `out` (default
    results/<study name>-claims). vary, zip and where are the sweep grammar
    (docs/sweeps.md), the reference value of each key first; replications
    overrides [study] replications; force, jobs, progress, contain_failures
    as in sweep(); max_memory as in run() (None or 0: half the physical
    memory). Bad input raises BadInputError (with file, line, column and
    key) before anything runs; Ctrl-C stops it and keeps the finished runs.

    Returns a dict: out, keys (the varied keys), readings (one per point,
    point 0 the reference: values, changes, claims), nearest_reading (the
    point of fewest changes where every claim holds, or None), failures,
    missing, completed, stopped_by, to_run, reused, warnings (also warned
    of). Each claim is a dict of claims.csv's fields: id, verdict ("holds",
    "fails", "undecided" or "invalid"), n, comparison, relation, estimate,
    ci_low, ci_high, threshold, level, p_value, replications_needed (None,
    an int, or float("inf") when none up to 10**7 would decide it), note,
    text; an invalid claim's numbers are None."""
    if isinstance(vary, str):
        vary = [vary]
    if isinstance(zip, str):
        zip = [zip]
    replications = _whole("replications", replications)
    if replications is not None and replications < 1:
        # As `mrtasim claims --replications` refuses it, before anything runs.
        raise BadInputError(f"replications: {replications} is out of range (must be >= 1)",
                            key="replications")
    jobs = _whole("jobs", jobs)
    max_memory = _whole("max_memory", max_memory)
    outcome = _core._claims(_os.fspath(path), list(vary), list(zip), where, replications,
                            _os.fspath(out) if out is not None else "", jobs, force, progress,
                            contain_failures, max_memory or 0)
    for text in outcome["warnings"]:
        _warnings.warn(text, RuntimeWarning, stacklevel=2)
    return outcome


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
    columns = ["replication", "seed", "allocator", *self.metric_names()]
    return pandas.DataFrame(self.summaries(), columns=columns)


Result.to_pandas = _to_pandas
# Work still running at exit (in a daemon thread) is cancelled and waited for.
_atexit.register(_core._cancel_all)
