#!/usr/bin/python3
"""Per-robot DQN learners in PyTorch, through mrtasim.env.parallel_env, with
the hyperparameters of model 6.5 as the C++ `dqn` plugin uses them
(docs/allocators-dqn.md, docs/python.md, "Learning in PyTorch").

Every robot has its own network (9-32-32-3, ReLU; Glorot-uniform weights,
zero biases), replay buffer (2000 transitions), Adam optimiser (lr 0.001,
betas 0.9/0.999, epsilon 1e-7) and exploration rate (1, x0.995 per training
step, floor 0.01); nothing is shared. A decision of a robot:
  1. its previous decision (s, a, r) gets this state as s' and enters its
     buffer (the last decision of an episode is never stored);
  2. epsilon-greedy over the valid actions (the observation's mask);
  3. once the buffer holds a batch (24), one training step: MSE of
     y = r + 0.5 max_a' Q_target(s', a') on the taken action, one Adam step;
     the target is the weights before the step (target_sync 1).
Learning is online, within an episode, and goes on from one episode to the
next (weights, buffers, Adam's moments and epsilon are kept).

    PYTHONPATH=build/release/python /usr/bin/python3 \\
        examples/python/train_dqn_torch.py --episodes 3 --out dqn.csv
"""
import time

import numpy as np

import learning_common as common

# Model 6.5 as the dqn plugin's defaults (plugins/dqn/dqn.cpp).
HIDDEN = (32, 32)
LEARNING_RATE = 1e-3
ADAM_BETAS = (0.9, 0.999)
ADAM_EPSILON = 1e-7
GAMMA = 0.5
EPSILON_START, EPSILON_DECAY, EPSILON_MIN = 1.0, 0.995, 0.01
REPLAY_CAPACITY = 2000
BATCH = 24


class Learner:
    """One robot's DQN: network, replay ring, optimiser, epsilon."""

    def __init__(self, torch, features, actions):
        self.torch = torch
        self.net = common.network(torch, features, HIDDEN, actions)
        self.optimiser = torch.optim.Adam(self.net.parameters(), lr=LEARNING_RATE,
                                          betas=ADAM_BETAS, eps=ADAM_EPSILON)
        self.states = np.zeros((REPLAY_CAPACITY, features), np.float32)
        self.next_states = np.zeros((REPLAY_CAPACITY, features), np.float32)
        self.actions = np.zeros(REPLAY_CAPACITY, np.int64)
        self.rewards = np.zeros(REPLAY_CAPACITY, np.float32)
        self.size = 0
        self.head = 0
        self.epsilon = EPSILON_START
        self.steps = 0
        self.previous = None  # (s, a) of the last decision, waiting for s'

    def remember(self, state, action, reward, next_state):
        i = self.head
        self.states[i] = state
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_states[i] = next_state
        self.head = (i + 1) % REPLAY_CAPACITY
        self.size = min(self.size + 1, REPLAY_CAPACITY)

    def act(self, state, mask, rng):
        """Epsilon-greedy over the valid actions; greedy ties go to the lowest
        index (run, transfer, postpone), as in the plugin."""
        valid = np.flatnonzero(mask)
        if rng.random() < self.epsilon:
            return int(valid[rng.integers(len(valid))])
        with self.torch.no_grad():
            q = self.net(self.torch.from_numpy(state)).numpy()
        q = np.where(mask != 0, q, -np.inf)
        return int(np.argmax(q))

    def train(self, rng):
        """One training step once the buffer holds a batch (sampled uniformly
        without replacement); returns whether it trained."""
        if self.size < BATCH:
            return False
        torch = self.torch
        picked = rng.choice(self.size, BATCH, replace=False)
        states = torch.from_numpy(self.states[picked])
        actions = torch.from_numpy(self.actions[picked])
        rewards = torch.from_numpy(self.rewards[picked])
        next_states = torch.from_numpy(self.next_states[picked])
        # target_sync 1: the target network is the online one as it is
        # before this step, so no copy is kept. The max is over every action
        # (a continuing task: every target bootstraps).
        with torch.no_grad():
            targets = rewards + GAMMA * self.net(next_states).max(dim=1).values
        q = self.net(states).gather(1, actions.unsqueeze(1)).squeeze(1)
        loss = torch.nn.functional.mse_loss(q, targets)
        self.optimiser.zero_grad(set_to_none=True)
        loss.backward()
        self.optimiser.step()
        self.steps += 1
        self.epsilon = max(EPSILON_MIN, self.epsilon * EPSILON_DECAY)
        return True


def train(args):
    torch = common.import_torch()
    env, episodes, cycles = common.make_env(args)
    rng = common.seed_everything(torch, args.seed, args.threads)
    from mrtasim.env import FEATURES

    # Robot after robot, from the seeded torch generator.
    learners = [Learner(torch, len(FEATURES), 3) for _ in env.possible_agents]
    index = {agent: i for i, agent in enumerate(env.possible_agents)}
    curve = common.Curve(("epsilon_mean",))
    for episode in range(episodes):
        clock = common.Clock()
        learn_s = 0.0
        observations, _ = env.reset(seed=args.seed) if episode == 0 else env.reset()
        rewards = common.Rewards(env.possible_agents)
        for learner in learners:
            learner.previous = None
        decisions = updates = 0
        while env.agents:
            agent = env.acting_agent()
            robot = index[agent]
            me = learners[robot]
            seen = observations[agent]
            state, mask = seen["observation"], seen["action_mask"]
            t = time.perf_counter()
            if me.previous is not None:
                me.remember(me.previous[0], me.previous[1], rewards.take(robot), state)
            action = me.act(state, mask, rng)
            me.previous = (state, action)
            updates += me.train(rng)
            learn_s += time.perf_counter() - t
            decisions += 1
            observations, step_rewards, _, _, _ = env.step({agent: action})
            rewards.add(step_rewards)
        summary = common.summary_of(env, episode)
        curve.add({
            "episode": episode, "replication": episode, "cycles": cycles, "decisions": decisions,
            "updates": updates, "reward": rewards.total,
            "completed_window": summary["completed_window"],
            "failed_window": summary["failed_window"],
            "invalid_actions": env.invalid_actions, "learn_s": learn_s,
            **clock.times(),
            "epsilon_mean": float(np.mean([l.epsilon for l in learners])),
        })
    env.close()
    curve.write(args.out)


def main():
    p = common.parser(__doc__.split("\n\n")[0], episodes=3)
    args = p.parse_args()
    common.main_guard(lambda: train(args))


if __name__ == "__main__":
    main()
