"""Type stubs of the mrtasim package (docs/python.md)."""
from os import PathLike
from typing import Any, Iterable, Mapping, Sequence

from ._core import Answer as Answer
from ._core import Event as Event
from ._core import Result as Result
from ._core import RobotState as RobotState
from ._core import RunInfo as RunInfo
from ._core import Scenario as Scenario
from ._core import Task as Task
from ._core import Turn as Turn
from ._core import (OK as OK, E_NO_FIT as E_NO_FIT, E_NOT_PENDING as E_NOT_PENDING,
                    E_OUT_OF_RANGE as E_OUT_OF_RANGE, E_NOT_ALLOWED as E_NOT_ALLOWED,
                    E_ALREADY_MOVED as E_ALREADY_MOVED, E_BAD_ARGUMENT as E_BAD_ARGUMENT,
                    E_NO_OFFER as E_NO_OFFER, E_AT_DEADLINE as E_AT_DEADLINE,
                    EVENT_STARTED as EVENT_STARTED, EVENT_COMPLETED as EVENT_COMPLETED,
                    EVENT_FAILED as EVENT_FAILED, EVENT_PREEMPTED as EVENT_PREEMPTED,
                    EVENT_TRANSFERRED as EVENT_TRANSFERRED, EVENT_POSTPONED as EVENT_POSTPONED,
                    EVENT_LOST as EVENT_LOST, EVENT_RETURNED as EVENT_RETURNED)
from .allocator import Allocator as Allocator
from .errors import BadInputError as BadInputError
from .errors import CancelledError as CancelledError
from .errors import Error as Error
from .errors import InternalError as InternalError
from .errors import IOFailureError as IOFailureError
from .errors import PluginFailureError as PluginFailureError

__version__: str
FORMAT_VERSION: int

AllocatorEntry = str | type | tuple[str, type] | tuple[str, type, Mapping[str, Any]]

def run(scenario: str | PathLike[str] | Scenario,
        allocators: str | Iterable[AllocatorEntry] | None = None,
        replications: int | None = None, jobs: int = 0, progress: bool = False,
        timing: bool = False, contain_failures: bool = True, max_memory: int = 0,
        set: Mapping[str, Any] | Sequence[str] | None = None) -> Result: ...
def sweep(scenario: str | PathLike[str], vary: str | Sequence[str], zip: Sequence[str] = (),
          where: str = "", set: Mapping[str, Any] | Sequence[str] | None = None,
          replications: int | None = None, out: str | PathLike[str] | None = None,
          jobs: int = 0, force: bool = False, progress: bool = False, timing: bool = False,
          contain_failures: bool = True, max_memory: int = 0) -> dict[str, Any]: ...
def claims(path: str | PathLike[str], vary: str | Sequence[str] = (),
           zip: str | Sequence[str] = (), where: str = "", replications: int | None = None,
           out: str | PathLike[str] | None = None, jobs: int = 0, force: bool = False,
           progress: bool = False, contain_failures: bool = True,
           max_memory: int | None = None) -> dict[str, Any]: ...
def plugins() -> list[dict[str, Any]]: ...
def search_path() -> list[str]: ...
