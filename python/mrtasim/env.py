"""mrtasim.env: the robots of a scenario as the agents of a PettingZoo
ParallelEnv, over the C++ core (docs/python.md, "A multi-agent environment").

    from mrtasim.env import parallel_env
    env = parallel_env("scenarios/baseline.toml")
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {agent: policy(observations[agent]) for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

One episode is one run of the scenario. The model's decide phase is
sequential, so each step has one acting agent (infos[agent]["acting"]): a
robot deciding a task of its queue, or answering another robot's offer
(observation[8] = 1; `run` accepts). Its observation is the dqn plugin's 9
features (model 6.5) and its action mask; the other agents see zeros and an
all-zero mask, and their actions are ignored. Rewards are model 6.5's, given
in the step where the outcome is known. PettingZoo and Gymnasium are optional
dependencies: without PettingZoo the class has the same interface without
its base class; without Gymnasium there are no spaces.
"""

import os as _os

from . import _core
from ._core import Scenario

try:  # optional: pip install pettingzoo
    from pettingzoo import ParallelEnv as _ParallelEnv
except ImportError:  # pragma: no cover - depends on the machine
    _ParallelEnv = object

__all__ = ["parallel_env", "MrtaParallelEnv", "RUN", "TRANSFER", "POSTPONE", "FEATURES"]

# The actions, in the dqn plugin's order (its network's outputs).
RUN, TRANSFER, POSTPONE = 0, 1, 2
# The 9 features of an observation (model 6.5, plugins/dqn/dqn_features.hpp).
FEATURES = ("cpu_load", "mem_load", "area", "queue_left", "task_cpu", "task_mem", "priority",
            "time_left", "offered")


def parallel_env(scenario, set=None, name="env", alpha=(1.0, 0.3, 0.05), beta=-0.2,
                 max_steps=None):
    """The environment of `scenario` (a path or a mrtasim.Scenario).

    set: overrides as run()'s, with a path.
    name: the allocator's name: its random stream (the acceptor draw of a
        transfer) follows it, as a plugin's does; "dqn" gives the dqn
        plugin's stream.
    alpha, beta: the reward coefficients of model 6.5 (V_1..V_3 and the
        failed-transfer penalty), the dqn plugin's defaults.
    max_steps: truncate an episode after this many steps (None: the whole
        run).
    """
    return MrtaParallelEnv(scenario, set=set, name=name, alpha=alpha, beta=beta,
                           max_steps=max_steps)


class MrtaParallelEnv(_ParallelEnv):
    """The robots of a scenario as the agents of a PettingZoo ParallelEnv
    (see the module's documentation)."""

    metadata = {"name": "mrtasim_v0", "render_modes": [], "is_parallelizable": True}
    render_mode = None

    def __init__(self, scenario, set=None, name="env", alpha=(1.0, 0.3, 0.05), beta=-0.2,
                 max_steps=None):
        if isinstance(scenario, _os.PathLike):
            scenario = _os.fspath(scenario)
        if isinstance(scenario, str):
            scenario = Scenario.load(scenario, set=set)
        elif set is not None:
            raise ValueError("set= applies when the scenario is a path")
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario must be a path or a mrtasim.Scenario, not "
                            f"{type(scenario).__name__}")
        alpha = tuple(float(a) for a in alpha)
        if len(alpha) != 3:
            raise ValueError("alpha is (V_1, V_2, V_3), the values of priorities 1, 2 and 3")
        if max_steps is not None:
            # A float would be cut to an integer silently: refused instead.
            if isinstance(max_steps, bool) or not hasattr(max_steps, "__index__"):
                raise TypeError(f"max_steps must be an integer or None, not "
                                f"{type(max_steps).__name__}")
            max_steps = max_steps.__index__()
            if max_steps < 1:
                raise ValueError(f"max_steps must be at least 1, not {max_steps}")
        self._core = _core._Environment(scenario, name, *alpha, float(beta),
                                        0 if max_steps is None else int(max_steps))
        self.possible_agents = list(self._core.agents)
        self.agents = []
        self._spaces = None

    # ---- Spaces (Gymnasium), one object per agent ----
    def _agent_spaces(self):
        if self._spaces is None:
            try:
                import numpy as np
                from gymnasium import spaces
            except ImportError as error:  # pragma: no cover - depends on the machine
                raise ImportError("the spaces need Gymnasium (pip install gymnasium)") from error
            self._spaces = {}
            for agent in self.possible_agents:
                observation = spaces.Dict({
                    "observation": spaces.Box(0.0, np.inf, (len(FEATURES),), np.float32),
                    "action_mask": spaces.Box(0, 1, (3,), np.int8),
                })
                self._spaces[agent] = (observation, spaces.Discrete(3))
        return self._spaces

    def observation_space(self, agent):
        return self._agent_spaces()[agent][0]

    def action_space(self, agent):
        return self._agent_spaces()[agent][1]

    # ---- The episode ----
    def reset(self, seed=None, options=None):
        """Starts an episode: with `seed`, the run of the scenario with that
        seed; without, the next replication's seed after the last one given
        (the scenario's seed at first)."""
        observations, infos = self._core.reset(seed)
        self.agents = [] if self._core.done else list(self.possible_agents)
        return observations, infos

    def step(self, actions):
        """Applies the acting agent's action (the others' are ignored) and
        runs the simulation to the next decision."""
        result = self._core.step(actions)
        if self._core.done:
            self.agents = []
        return result

    def acting_agent(self):
        """The agent whose decision the current step is, or None."""
        return None if self._core.done else self._core.acting

    def episode_summary(self):
        """The finished episode's summary (the metrics of summary.json), or
        None while it runs or when it was cut short."""
        return self._core.summary()

    @property
    def invalid_actions(self):
        """Actions of this episode outside their mask (each postponed)."""
        return self._core.invalid_actions

    def render(self):
        return None

    def close(self):
        self._core.close()
        self.agents = []
