"""Type stubs of mrtasim.env (docs/python.md, "A multi-agent environment")."""
from os import PathLike
from typing import Any, Mapping, Sequence

from ._core import Scenario

RUN: int
TRANSFER: int
POSTPONE: int
FEATURES: tuple[str, ...]

class MrtaParallelEnv:
    metadata: dict[str, Any]
    render_mode: None
    possible_agents: list[str]
    agents: list[str]
    def __init__(self, scenario: str | PathLike[str] | Scenario,
                 set: Mapping[str, Any] | Sequence[str] | None = None, name: str = "env",
                 alpha: Sequence[float] = (1.0, 0.3, 0.05), beta: float = -0.2,
                 max_steps: int | None = None) -> None: ...
    def observation_space(self, agent: str) -> Any: ...
    def action_space(self, agent: str) -> Any: ...
    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]: ...
    def step(self, actions: Mapping[str, int]) -> tuple[dict[str, Any], dict[str, float],
                                                        dict[str, bool], dict[str, bool],
                                                        dict[str, Any]]: ...
    def acting_agent(self) -> str | None: ...
    def episode_summary(self) -> dict[str, Any] | None: ...
    @property
    def invalid_actions(self) -> int: ...
    def render(self) -> None: ...
    def close(self) -> None: ...

def parallel_env(scenario: str | PathLike[str] | Scenario,
                 set: Mapping[str, Any] | Sequence[str] | None = None, name: str = "env",
                 alpha: Sequence[float] = (1.0, 0.3, 0.05), beta: float = -0.2,
                 max_steps: int | None = None) -> MrtaParallelEnv: ...
