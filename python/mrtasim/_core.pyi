"""Type stubs of mrtasim._core, the C++ extension (docs/python.md)."""
from os import PathLike
from typing import Any, Mapping, Sequence

import numpy

__version__: str
FORMAT_VERSION: int

Overrides = Mapping[str, Any] | Sequence[str] | None


class Scenario:
    """A scenario as a value: read it, change its simple fields, run it."""

    name: str
    description: str
    seed: int
    cycles: int
    warmup: int
    replications: int

    @staticmethod
    def load(path: str | PathLike[str], set: Overrides = None) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>", set: Overrides = None) -> "Scenario": ...
    @property
    def file(self) -> str | None: ...
    @property
    def robots(self) -> int: ...
    @property
    def areas(self) -> int: ...
    @property
    def allocators(self) -> list[str]: ...


class Result:
    """Every run of mrtasim.run: per-run summaries, per-cycle records,
    aggregates and paired differences."""

    @property
    def scenario(self) -> Scenario: ...
    @property
    def allocators(self) -> list[str]: ...
    @property
    def seeds(self) -> list[int]: ...
    @property
    def replications(self) -> int: ...
    @property
    def cancelled(self) -> bool: ...
    @property
    def failures(self) -> list[dict[str, Any]]: ...
    def summaries(self) -> list[dict[str, Any]]: ...
    def summary(self, allocator: str, replication: int = 0) -> dict[str, Any]: ...
    def cycles(self, allocator: str, replication: int = 0) -> numpy.ndarray: ...
    def diagnostics(self, allocator: str, replication: int = 0) -> dict[str, Any]: ...
    def aggregates(self) -> list[dict[str, Any]]: ...
    def metric_names(self) -> list[str]: ...
    def paired(self) -> list[dict[str, Any]]: ...
    def table(self) -> str: ...
    def files(self) -> dict[str, str]: ...
    def write(self, dir: str | PathLike[str]) -> None: ...
    def to_pandas(self) -> Any: ...


class Task:
    """A task as an allocator sees it (mrta_task)."""

    id: int
    cpu: float
    mem: float
    priority: int
    execution_time: int
    arrival: int
    deadline: int
    postponements: int
    transferred: bool
    robot: int


class RobotState:
    """A robot's own resources (mrta_robot_state)."""

    robot: int
    area: int
    cpu_capacity: float
    mem_capacity: float
    cpu_running: float
    mem_running: float
    cpu_reserved: float
    mem_reserved: float
    queued: int
    undecided: int
    free_cpu: float
    free_mem: float
    def fits(self, task: Task) -> bool: ...


class Answer:
    """An answer to an offer (mrta_answer)."""

    NO_BID: int
    BID: int
    ACCEPT: int
    DECLINE: int
    robot: int
    kind: int
    value: float
    preemptive: bool
    def __init__(self, kind: int, value: float = 0.0, preemptive: bool = False) -> None: ...


class Event:
    """A task outcome (mrta_event); kind is one of EVENT_*."""

    kind: int
    robot: int
    time: int
    task: Task


class RunInfo:
    """Facts about the run, given at creation."""

    n_robots: int
    n_areas: int
    cycles: int
    warmup: int
    laxity: int
    transfer_at_deadline: bool
    seed: int


class Turn:
    """A robot's turn, its answer to an offer, or an area coordinator's turn."""

    now: int
    robot: int
    area: int
    last_offer_status: int
    def state(self, robot: int = -1) -> RobotState: ...
    def running(self, robot: int = -1) -> list[Task]: ...
    def pending(self) -> list[Task]: ...
    def area_robots(self) -> list[int]: ...
    def fits(self, task: Task, robot: int = -1) -> bool: ...
    def run(self, task: Task, preempt: bool = False) -> int: ...
    def postpone(self, task: Task) -> int: ...
    def offer(self, task: Task) -> list[Answer]: ...
    def award(self, task: Task, receiver: int, preempt: bool = False) -> int: ...
    def assign(self, task: Task, robot: int, preempt: bool = False) -> int: ...
    def enqueue(self, task: Task, robot: int) -> int: ...
    def eviction_cost(self, task: Task, robot: int) -> float: ...
    def random_u64(self) -> int: ...
    def random_unit(self) -> float: ...
    def random_below(self, n: int) -> int: ...


class _Environment:
    agents: list[str]
    done: bool
    acting: str
    steps: int
    invalid_actions: int
    def __init__(self, scenario: Scenario, name: str, alpha1: float, alpha2: float,
                 alpha3: float, beta: float, max_steps: int) -> None: ...
    def reset(self, seed: int | None) -> tuple[dict[str, Any], dict[str, Any]]: ...
    def step(self, actions: Mapping[str, int]) -> tuple[dict[str, Any], dict[str, float],
                                                        dict[str, bool], dict[str, bool],
                                                        dict[str, Any]]: ...
    def close(self) -> None: ...
    def summary(self) -> dict[str, Any] | None: ...


OK: int
ERROR: int
E_NO_FIT: int
E_NOT_PENDING: int
E_OUT_OF_RANGE: int
E_NOT_ALLOWED: int
E_ALREADY_MOVED: int
E_BAD_ARGUMENT: int
E_NO_OFFER: int
E_AT_DEADLINE: int
EVENT_STARTED: int
EVENT_COMPLETED: int
EVENT_FAILED: int
EVENT_PREEMPTED: int
EVENT_TRANSFERRED: int
EVENT_POSTPONED: int
EVENT_LOST: int
EVENT_RETURNED: int


def plugins() -> list[dict[str, Any]]: ...
def search_path() -> list[str]: ...
def _run(scenario: Any, allocators: Any, replications: Any, jobs: int, timing: bool,
         progress: bool, contain_failures: bool, max_memory: int, set: Overrides,
         python_allocators: list[tuple[str, type, dict[str, Any]]]) -> Result: ...
def _sweep(scenario: str, vary: list[str], zip: list[str], where: str, set: Overrides,
           replications: Any, out: str, jobs: int, force: bool, timing: bool, progress: bool,
           contain_failures: bool, max_memory: int) -> dict[str, Any]: ...
def _claims(path: str, vary: list[str], zip: list[str], where: str, replications: Any, out: str,
            jobs: int, force: bool, progress: bool, contain_failures: bool,
            max_memory: int) -> dict[str, Any]: ...
