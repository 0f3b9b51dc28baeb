"""mrtasim.env.parallel_env: PettingZoo's own API and seed tests, the step
mapping of docs/python.md, and the C++ allocators driving the same
environment (a local policy gives local's results; the dqn plugin's recorded
decisions give its observations, rewards and results)."""
import csv
import sys

import numpy as np
import pytest

from conftest import SOURCE

# PettingZoo and Gymnasium are optional dependencies, not in Debian: the
# unmodified sources beside the project are used when they are there.
THIRD_PARTY = SOURCE.parent / "shared" / "third_party" / "python"
if THIRD_PARTY.is_dir():
    sys.path.insert(0, str(THIRD_PARTY))

import mrtasim  # noqa: E402
from mrtasim.env import POSTPONE, RUN, TRANSFER, parallel_env  # noqa: E402

SHORT = {"cycles": 100, "warmup": 10}


def pettingzoo_test():
    try:
        import pettingzoo.test
    except ImportError as error:
        pytest.skip(f"PettingZoo is not installed ({error}); pip install pettingzoo, or put its "
                    "sources on PYTHONPATH")
    return pettingzoo.test


def test_pettingzoo_parallel_api_test(baseline):
    tests = pettingzoo_test()
    import pettingzoo
    env = parallel_env(baseline, set=SHORT)
    assert isinstance(env, pettingzoo.ParallelEnv)
    tests.parallel_api_test(env, num_cycles=1000)


def test_pettingzoo_parallel_seed_test(baseline):
    tests = pettingzoo_test()
    tests.parallel_seed_test(lambda: parallel_env(baseline, set=SHORT))


def random_episode(env, seed, policy_seed):
    """The trajectory of a random valid policy: (agent, observation, mask,
    rewards) per step."""
    rng = np.random.default_rng(policy_seed)
    observations, infos = env.reset(seed=seed)
    steps = []
    while env.agents:
        agent = env.acting_agent()
        mask = observations[agent]["action_mask"]
        action = int(rng.choice(np.flatnonzero(mask)))
        steps.append((agent, observations[agent]["observation"].tobytes(), mask.tobytes(), action))
        observations, rewards, terminations, truncations, infos = env.step({agent: action})
        steps.append(tuple(sorted(rewards.items())))
    return steps, env.episode_summary()


def test_every_step_has_one_acting_agent(baseline):
    env = parallel_env(baseline, set=SHORT)
    observations, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents == [f"robot_{r}" for r in range(7)]
    kinds = set()
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        acting = [a for a in env.agents if infos[a]["acting"]]
        assert acting == [env.acting_agent()]
        agent = acting[0]
        for other in env.agents:
            if other != agent:
                assert not observations[other]["observation"].any()
                assert not observations[other]["action_mask"].any()
        obs = observations[agent]["observation"]
        mask = observations[agent]["action_mask"]
        assert obs.dtype == np.float32 and obs.shape == (9,)
        assert mask.dtype == np.int8 and mask[POSTPONE] == 1
        assert obs[8] == (1.0 if infos[agent]["offered"] else 0.0)
        assert obs.min() >= 0
        kinds.add((infos[agent]["offered"], bool(mask[RUN]), bool(mask[TRANSFER])))
        valid = np.flatnonzero(mask)
        # Everyone's action is given, as PettingZoo's tests do; only the
        # acting agent's counts.
        actions = {a: 0 for a in env.agents}
        actions[agent] = int(rng.choice(valid))
        before = obs.copy()
        observations, rewards, terminations, truncations, infos = env.step(actions)
        assert (before == obs).all(), "a later step changed an earlier observation"
        assert set(rewards) == set(terminations) == set(truncations) == set(env.possible_agents)
        steps += 1
    assert all(terminations.values()) and not any(truncations.values())
    # Own decisions and answers, tasks that fit and tasks that do not.
    assert {k[0] for k in kinds} == {False, True}
    assert {k[1] for k in kinds} == {False, True}
    assert env.invalid_actions == 0
    assert env.episode_summary()["arrived"] > 0
    assert steps > 100


def test_same_seed_same_episode_and_seeds_follow_the_replications(baseline):
    env = parallel_env(baseline, set=SHORT)
    first, summary = random_episode(env, 5, 1)
    again, summary_again = random_episode(env, 5, 1)
    assert first == again and summary == summary_again
    other, _ = random_episode(env, 6, 1)
    assert other != first
    # reset() without a seed: the next replication's seed.
    env.reset(seed=5)
    env.reset()
    assert env.agents
    second = parallel_env(baseline, set=SHORT)
    assert random_episode(second, mrtasim_replication_seed(5, 1), 1)[0] != first


def mrtasim_replication_seed(seed, replication):
    """The seed of replication `replication` of a run of seed `seed`, as
    mrtasim.run gives it."""
    scenario = mrtasim.Scenario.load(SOURCE / "scenarios" / "baseline.toml",
                                     set={**SHORT, "seed": seed})
    return mrtasim.run(scenario, allocators=["local"], replications=replication + 1).seeds[-1]


def test_two_environments_interleaved_as_if_alone(baseline):
    alone, _ = random_episode(parallel_env(baseline, set=SHORT), 9, 2)
    a = parallel_env(baseline, set=SHORT)
    b = parallel_env(baseline, set=SHORT)
    rng = {id(a): np.random.default_rng(2), id(b): np.random.default_rng(2)}
    trajectories = {id(a): [], id(b): []}
    observations = {id(a): a.reset(seed=9)[0], id(b): b.reset(seed=9)[0]}
    while a.agents or b.agents:
        for env in (a, b):
            if not env.agents:
                continue
            agent = env.acting_agent()
            obs = observations[id(env)]
            action = int(rng[id(env)].choice(np.flatnonzero(obs[agent]["action_mask"])))
            trajectories[id(env)].append((agent, obs[agent]["observation"].tobytes(),
                                          obs[agent]["action_mask"].tobytes(), action))
            observations[id(env)], rewards, *_ = env.step({agent: action})
            trajectories[id(env)].append(tuple(sorted(rewards.items())))
    assert trajectories[id(a)] == trajectories[id(b)] == alone


def test_a_local_policy_gives_the_local_plugins_results(baseline):
    # Run what fits, postpone the rest; never transfer (so never answer):
    # the decisions of `local`, in the same order, on the same trace.
    env = parallel_env(baseline)
    observations, _ = env.reset(seed=1)
    while env.agents:
        agent = env.acting_agent()
        fits = observations[agent]["action_mask"][RUN] == 1
        observations, *_ = env.step({agent: RUN if fits else POSTPONE})
    local = mrtasim.run(baseline, allocators=["local"], replications=1).summary("local")
    assert env.episode_summary() == {k: v for k, v in local.items()}


def test_the_dqn_plugins_recorded_decisions_replay_exactly(baseline, tmp_path):
    # Two robots: an offer has at most one answer, so the transfer's draw
    # among acceptors is no choice, and the dqn plugin's decisions (learning
    # online, epsilon-greedy) replay whatever the random streams.
    over = {"robots": 2, "tasks.min_per_cycle": 1, "tasks.max_per_cycle": 3, "cycles": 300,
            "warmup": 100}
    # Several runs: one file each, named by the run's allocator seed.
    mrtasim.run(baseline, allocators=["dqn"], replications=3, jobs=2,
                set={**over, "cycles": 40, "warmup": 10, "dqn.decision_log": str(tmp_path / "r-{seed}.csv")})
    logs = list(tmp_path.glob("r-*.csv"))
    assert len(logs) == 3
    for log in logs:
        assert log.read_text().startswith("cycle,robot,task,offered,action,reward,s0,")
    result = mrtasim.run(baseline, allocators=["dqn"], replications=1,
                         set={**over, "dqn.decision_log": str(tmp_path / "d-{seed}.csv")})
    assert not result.failures
    (log,) = tmp_path.glob("d-*.csv")
    with open(log, newline="") as file:
        rows = list(csv.DictReader(file))
    # The plugin logs a transfer after the answers it got; the environment
    # steps through the decisions in the order they are taken.
    decisions = {(int(r["cycle"]), int(r["robot"]), int(r["task"]), r["offered"] == "1"): r
                 for r in rows}
    assert len(decisions) == len(rows) > 500
    env = parallel_env(mrtasim.Scenario.load(baseline, set=over))
    observations, infos = env.reset(seed=1)
    delivered = {agent: [] for agent in env.possible_agents}
    logged = {agent: [] for agent in env.possible_agents}
    actions = set()
    while env.agents:
        agent = env.acting_agent()
        info = infos[agent]
        row = decisions.pop((info["cycle"], int(agent.split("_")[1]), info["task"], info["offered"]))
        features = np.array([float(row[f"s{k}"]) for k in range(9)], dtype=np.float32)
        assert (observations[agent]["observation"] == features).all(), row
        logged[agent].append(np.float32(float(row["reward"])))
        actions.add(int(row["action"]))
        observations, rewards, terminations, truncations, infos = env.step(
            {agent: int(row["action"])})
        for a, value in rewards.items():
            if value != 0:
                delivered[a].append(np.float32(value))
    assert not decisions, "decisions the environment never asked for"
    assert actions == {RUN, TRANSFER, POSTPONE}
    assert env.invalid_actions == 0
    # Each agent's rewards, in the order of its decisions, are the plugin's
    # bookkeeping (the plugin keeps them as float).
    for agent in env.possible_agents:
        assert delivered[agent] == [r for r in logged[agent] if r != 0]
    assert env.episode_summary() == result.summary("dqn")


def test_invalid_actions_postpone_and_are_counted(baseline):
    # Always `run`: where it is invalid (the task does not fit), the task is
    # postponed, which is exactly what `local` does.
    env = parallel_env(baseline)
    observations, _ = env.reset(seed=1)
    invalid = 0
    while env.agents:
        agent = env.acting_agent()
        # The first decision with a task that does not fit: an action that
        # is no action at all (postponed and counted too).
        action = 7 if invalid == 0 and observations[agent]["action_mask"][RUN] == 0 else RUN
        invalid += int(observations[agent]["action_mask"][RUN] == 0)
        observations, *_ = env.step({agent: action})
    assert invalid > 100 and env.invalid_actions == invalid
    local = mrtasim.run(baseline, allocators=["local"], replications=1).summary("local")
    assert env.episode_summary() == local


def test_truncation_and_errors(baseline):
    env = parallel_env(baseline, set=SHORT, max_steps=10)
    with pytest.raises(ValueError, match="reset"):
        env.step({})
    observations, _ = env.reset(seed=1)
    with pytest.raises(ValueError, match="no action for robot_"):
        env.step({})
    for _ in range(10):
        observations, rewards, terminations, truncations, infos = env.step(
            {env.acting_agent(): POSTPONE})
    assert all(truncations.values()) and not any(terminations.values())
    assert env.agents == [] and env.episode_summary() is None
    with pytest.raises(ValueError, match="episode is over"):
        env.step({"robot_0": 0})
    # A reset in the middle of an episode abandons it.
    env = parallel_env(baseline, set=SHORT)
    env.reset(seed=1)
    env.step({env.acting_agent(): RUN})
    observations, _ = env.reset(seed=1)
    assert env.agents
    env.close()
    assert env.agents == []
    with pytest.raises(TypeError):
        parallel_env(42)
    with pytest.raises(TypeError, match="max_steps must be an integer"):
        parallel_env(baseline, set=SHORT, max_steps=2.5)
    with pytest.raises(ValueError, match="max_steps must be at least 1"):
        parallel_env(baseline, set=SHORT, max_steps=0)
    with pytest.raises(mrtasim.BadInputError):
        parallel_env(baseline, set={"robots": 0})


def test_out_of_range_actions_are_invalid_not_fatal(baseline):
    env = parallel_env(baseline, set=SHORT)
    for action in (-1, 3, 2**32, -2**40):
        env.reset(seed=1)
        env.step({env.acting_agent(): action})
        assert env.invalid_actions == 1 and env.agents
    # The shared observation of the idle agents cannot be written.
    observations, _ = env.reset(seed=1)
    idle = next(a for a in env.possible_agents if a != env.acting_agent())
    with pytest.raises(ValueError):
        observations[idle]["observation"].flags.writeable = True


def test_episodes_without_a_seed_are_the_next_replications(baseline):
    # A local policy gives local's results, replication by replication.
    env = parallel_env(baseline, set=SHORT)
    local = mrtasim.run(baseline, allocators=["local"], replications=3, set=SHORT)
    for replication in range(3):
        observations, _ = env.reset(seed=1) if replication == 0 else env.reset()
        while env.agents:
            agent = env.acting_agent()
            fits = observations[agent]["action_mask"][RUN] == 1
            observations, *_ = env.step({agent: RUN if fits else POSTPONE})
        assert env.episode_summary() == local.summary("local", replication)


def test_an_environment_inside_a_python_allocators_run(baseline):
    # The environment's run and the allocator's share this thread: each
    # keeps its own host calls.
    env = parallel_env(baseline, set=SHORT)

    class Evaluates(mrtasim.Allocator):
        name = "local"

        def robot_turn(self, turn):
            if turn.now % 20 == 0 and turn.robot == 0:
                env.reset(seed=turn.now)
                for _ in range(5):
                    if env.agents:
                        env.step({env.acting_agent(): POSTPONE})
            for task in turn.pending():
                if turn.fits(task):
                    turn.run(task)
                else:
                    turn.postpone(task)

    result = mrtasim.run(baseline, allocators=[Evaluates], replications=1, jobs=1, set=SHORT)
    assert not result.failures, result.failures
    assert result.diagnostics("local")["refused_total"] == 0
    local = mrtasim.run(baseline, allocators=["local"], replications=1, set=SHORT)
    assert result.summary("local") == local.summary("local")


def test_a_decision_log_in_a_missing_directory_is_refused_before_anything_runs(baseline,
                                                                             tmp_path):
    log = tmp_path / "missing" / "d.csv"
    with pytest.raises(mrtasim.BadInputError, match="decision_log: the directory .* does not exist"):
        mrtasim.run(baseline, allocators=["dqn"], replications=1,
                    set={**SHORT, "dqn.decision_log": str(log)})
    assert not log.parent.exists()
