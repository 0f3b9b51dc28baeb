#!/usr/bin/python3
"""A policy-gradient learner in PyTorch whose parameters are shared by every
robot, through mrtasim.env.parallel_env: REINFORCE with a learned baseline
(the policy-gradient method the published study names as future work;
docs/python.md, "Learning in PyTorch").

One policy network (9-32-32-3, ReLU, a softmax over the valid actions of
the observation's mask) and one value network (9-32-32-1, the baseline)
serve all robots; each robot's decisions form its own trajectory. A
decision's return is G_t = r_t + gamma G_{t+1} along the same robot's
decisions (gamma 0.5 as model 6.5's, so the return of a decision is settled
a few decisions later). Whenever `--batch` decisions have settled returns,
one update: the loss is
    -mean(log pi(a|s) A) + value_weight mean((V(s) - G)^2) - entropy_weight H(pi)
with A = G - V(s) normalised over the batch, and one Adam step. A return is
settled when the robot has made `horizon` more decisions (gamma^horizon <
1e-3, the rest of the sum is dropped) or when the episode ends. Learning goes
on from one episode to the next.

    PYTHONPATH=build/release/python /usr/bin/python3 \\
        examples/python/train_pg_torch.py --episodes 10 --out pg.csv
"""
import math
import time

import numpy as np

import learning_common as common

HIDDEN = (32, 32)
# Below this weight the rest of a return is dropped (see the docstring).
SETTLED = 1e-3
# Logits of invalid actions: exp() of it is 0 in float32, and 0 * it is 0
# (not NaN as with -inf) in the entropy.
MASKED = -1e9


def horizon(gamma):
    """Decisions after which the rest of a return weighs below SETTLED."""
    if gamma <= 0.0:
        return 1
    return max(1, math.ceil(math.log(SETTLED) / math.log(gamma)))


class Trajectory:
    """One robot's decisions whose returns are not settled yet."""

    def __init__(self):
        self.states, self.masks, self.actions, self.rewards = [], [], [], []

    def __len__(self):
        return len(self.actions)

    def append(self, state, mask, action):
        self.states.append(state)
        self.masks.append(mask)
        self.actions.append(action)
        self.rewards.append(0.0)

    def take(self, count, gamma):
        """The first `count` decisions with their returns (the rewards known
        so far: every decision's but maybe the last's), removed."""
        returns = np.zeros(len(self), np.float32)
        g = 0.0
        for i in range(len(self) - 1, -1, -1):
            g = self.rewards[i] + gamma * g
            returns[i] = g
        out = (self.states[:count], self.masks[:count], self.actions[:count], returns[:count])
        del self.states[:count], self.masks[:count], self.actions[:count], self.rewards[:count]
        return out


class SharedPolicy:
    """The policy and its baseline, one of each for every robot."""

    def __init__(self, torch, args, features, actions):
        self.torch = torch
        self.args = args
        self.policy = common.network(torch, features, HIDDEN, actions)
        self.value = common.network(torch, features, HIDDEN, 1)
        parameters = list(self.policy.parameters()) + list(self.value.parameters())
        self.optimiser = torch.optim.Adam(parameters, lr=args.learning_rate)
        self.entropy = float("nan")

    def act(self, state, mask, rng):
        """A sample of the masked softmax."""
        with self.torch.no_grad():
            logits = self.policy(self.torch.from_numpy(state)).numpy().astype(np.float64)
        logits = np.where(mask != 0, logits, -np.inf)
        p = np.exp(logits - logits.max())
        cumulative = np.cumsum(p / p.sum())
        action = int(np.searchsorted(cumulative, rng.random(), side="right"))
        if action >= len(mask) or mask[action] == 0:  # rounding at the top end
            action = int(np.flatnonzero(mask)[-1])
        return action

    def update(self, states, masks, actions, returns):
        torch = self.torch
        states = torch.from_numpy(np.stack(states))
        masks = torch.from_numpy(np.stack(masks)) != 0
        actions = torch.tensor(actions, dtype=torch.int64)
        returns = torch.from_numpy(np.asarray(returns, np.float32))
        logits = self.policy(states).masked_fill(~masks, MASKED)
        log_p = torch.log_softmax(logits, dim=1)
        values = self.value(states).squeeze(1)
        advantages = returns - values.detach()
        if len(advantages) > 1:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        chosen = log_p.gather(1, actions.unsqueeze(1)).squeeze(1)
        entropy = -(log_p.exp() * log_p).sum(dim=1).mean()
        loss = (-(chosen * advantages).mean()
                + self.args.value_weight * torch.nn.functional.mse_loss(values, returns)
                - self.args.entropy_weight * entropy)
        self.optimiser.zero_grad(set_to_none=True)
        loss.backward()
        self.optimiser.step()
        self.entropy = float(entropy)


def train(args):
    torch = common.import_torch()
    env, episodes, cycles = common.make_env(args)
    rng = common.seed_everything(torch, args.seed, args.threads)
    from mrtasim.env import FEATURES

    learner = SharedPolicy(torch, args, len(FEATURES), 3)
    settle = horizon(args.gamma)
    index = {agent: i for i, agent in enumerate(env.possible_agents)}
    curve = common.Curve(("entropy",))

    def update(trajectories, everything):
        """One update from every settled decision; True if it ran."""
        batch = ([], [], [], [])
        for trajectory in trajectories:
            count = len(trajectory) if everything else len(trajectory) - settle
            if count > 0:
                for part, taken in zip(batch, trajectory.take(count, args.gamma)):
                    part.extend(taken)
        if not batch[2]:
            return False
        learner.update(*batch)
        return True

    for episode in range(episodes):
        clock = common.Clock()
        learn_s = 0.0
        observations, _ = env.reset(seed=args.seed) if episode == 0 else env.reset()
        rewards = common.Rewards(env.possible_agents)
        trajectories = [Trajectory() for _ in env.possible_agents]
        settled = decisions = updates = 0
        while env.agents:
            agent = env.acting_agent()
            robot = index[agent]
            mine = trajectories[robot]
            seen = observations[agent]
            state, mask = seen["observation"], seen["action_mask"]
            t = time.perf_counter()
            if len(mine):
                mine.rewards[-1] = rewards.take(robot)
            action = learner.act(state, mask, rng)
            mine.append(state, mask, action)
            if len(mine) > settle:
                settled += 1
            if settled >= args.batch:
                updates += update(trajectories, everything=False)
                settled = 0
            learn_s += time.perf_counter() - t
            decisions += 1
            observations, step_rewards, _, _, _ = env.step({agent: action})
            rewards.add(step_rewards)
        # The episode is over: every reward is known and every return ends.
        t = time.perf_counter()
        for robot, trajectory in enumerate(trajectories):
            if len(trajectory):
                trajectory.rewards[-1] = rewards.take(robot)
        updates += update(trajectories, everything=True)
        learn_s += time.perf_counter() - t
        summary = common.summary_of(env, episode)
        curve.add({
            "episode": episode, "replication": episode, "cycles": cycles,
            "decisions": decisions, "updates": updates, "reward": rewards.total,
            "completed_window": summary["completed_window"],
            "failed_window": summary["failed_window"],
            "invalid_actions": env.invalid_actions, "learn_s": learn_s,
            **clock.times(), "entropy": learner.entropy,
        })
    env.close()
    curve.write(args.out)


def main():
    p = common.parser(__doc__.split("\n\n")[0], episodes=10)
    p.add_argument("--gamma", type=float, default=0.5,
                   help="discount along a robot's decisions (model 6.5's), in [0, 1)")
    p.add_argument("--learning-rate", type=float, default=1e-3, help="Adam's step size")
    p.add_argument("--batch", type=common.positive, default=512,
                   help="settled decisions (of all robots) per update")
    p.add_argument("--value-weight", type=float, default=0.5,
                   help="weight of the baseline's squared error in the loss")
    p.add_argument("--entropy-weight", type=float, default=0.01,
                   help="weight of the policy's entropy bonus in the loss")
    args = p.parse_args()
    if not 0.0 <= args.gamma < 1.0:
        p.error(f"--gamma must be in [0, 1) (got {args.gamma})")
    if not args.learning_rate > 0.0:
        p.error(f"--learning-rate must be > 0 (got {args.learning_rate})")
    common.main_guard(lambda: train(args))


if __name__ == "__main__":
    main()
