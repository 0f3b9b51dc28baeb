"""Type stubs of the mrtasim package (docs/python.md)."""
from os import PathLike
from typing import Any, Iterable, Mapping, Sequence

from ._core import Result as Result
from ._core import Scenario as Scenario
from .errors import BadInputError as BadInputError
from .errors import CancelledError as CancelledError
from .errors import Error as Error
from .errors import InternalError as InternalError
from .errors import IOFailureError as IOFailureError
from .errors import PluginFailureError as PluginFailureError

__version__: str
FORMAT_VERSION: int

def run(scenario: str | PathLike[str] | Scenario, allocators: Iterable[str] | None = None,
        replications: int | None = None, jobs: int = 0, progress: bool = False,
        timing: bool = False, contain_failures: bool = True, max_memory: int = 0,
        set: Mapping[str, Any] | Sequence[str] | None = None) -> Result: ...
def sweep(scenario: str | PathLike[str], vary: str | Sequence[str], zip: Sequence[str] = (),
          where: str = "", set: Mapping[str, Any] | Sequence[str] | None = None,
          replications: int | None = None, out: str | PathLike[str] | None = None,
          jobs: int = 0, force: bool = False, progress: bool = False, timing: bool = False,
          contain_failures: bool = True, max_memory: int = 0) -> dict[str, Any]: ...
def plugins() -> list[dict[str, Any]]: ...
def search_path() -> list[str]: ...
