"""Rollouts whose memory lengths are known by hand, built directly as arrays (no estimator
code), and a T-Maze behaviour: the known-answer cases of the sampled estimators' tests."""

import numpy as np

from memrl_core.lengths.rollouts import Rollouts


def reward_cue(k: int, episodes: int, steps: int, seed: int) -> Rollouts:
    """Observations and actions are fair bits, drawn independently; ``r_t = 1(a_t = o_{t-k+1})``
    for ``t >= k`` (0 before). ``E[r_t | h_{1:t}, a_t]`` reads ``o_{t-k+1}``, the oldest
    observation of the length-``k`` suffix, and no shorter suffix holds it (it is a fresh fair
    bit given everything after it): ``m_reward = k``. The next observation is a fresh bit
    whatever the history: ``m_transit = 0``."""
    rng = np.random.default_rng(seed)
    obs = rng.integers(2, size=(episodes, steps + 1))
    act = rng.integers(2, size=(episodes, steps))
    rew = np.zeros((episodes, steps))
    for t in range(k, steps + 1):
        rew[:, t - 1] = act[:, t - 1] == obs[:, t - k]
    return Rollouts.from_episodes(list(obs), list(act), list(rew), 2)


def transition_cue(k: int, episodes: int, steps: int, seed: int) -> Rollouts:
    """``o_1 .. o_k`` are fair bits, then ``o_{t+1} = o_{t-k+1}`` (the sequence repeats with
    period ``k``); actions are fair bits that change nothing; rewards are 0. The law of
    ``o_{t+1}`` reads the oldest observation of the length-``k`` suffix, which no shorter
    suffix determines: ``m_transit = k``, ``m_reward = 0``."""
    rng = np.random.default_rng(seed)
    obs = np.zeros((episodes, steps + 1), np.int64)
    obs[:, :k] = rng.integers(2, size=(episodes, k))
    for t in range(k, steps + 1):
        obs[:, t] = obs[:, t - k]
    act = rng.integers(2, size=(episodes, steps))
    return Rollouts.from_episodes(list(obs), list(act), list(np.zeros((episodes, steps))), 2)


def noisy_memoryless(episodes: int, steps: int, seed: int) -> Rollouts:
    """One observation value, two actions, and a reward that is a fair coin whatever happened:
    ``E[r_t | h_{1:t}, a_t] = 1/2`` and ``o_{t+1}`` is fixed, so both lengths are 0."""
    rng = np.random.default_rng(seed)
    return Rollouts.from_episodes(
        list(np.zeros((episodes, steps + 1), np.int64)),
        list(rng.integers(2, size=(episodes, steps))),
        list(rng.integers(2, size=(episodes, steps)).astype(float)), 2)


class TMazeWalker:
    """Half the episodes walk right (the path on which r_T reveals o_1); the other half take a
    random first action, then stand still (U into the corridor wall) and take a random last
    action, so that a last step L lands on the oracle (or not) depending on a_1 or o_1."""

    def __init__(self, T):
        self.T = T

    def begin(self, env, rng):
        walker, t = rng.random() < 0.5, [0]

        def act(obs):
            t[0] += 1
            if t[0] in (1, self.T):
                return int(rng.integers(4))
            return 1 if walker else 2  # R, or U into the corridor wall

        return act
