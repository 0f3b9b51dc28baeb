"""Type stubs of mrtasim.allocator."""
from typing import Any, ClassVar

from ._core import RunInfo, Turn

class Allocator:
    name: ClassVar[str | None]
    parameters: ClassVar[dict[str, bool | int | float | str]]
    info: RunInfo
    def __init__(self, info: RunInfo, **parameters: Any) -> None: ...
    def robot_turn(self, turn: Turn) -> None: ...
