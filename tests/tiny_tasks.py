"""Two tiny memory tasks for the learning tests of SAC-Discrete and TD3.

``tiny/RecallBit-v0``: a bit shown at the first step only; after ``T`` steps the last action
must name it (Discrete(2)); reward 1 if right. Memoryless or random policies get 0.5.
``tiny/RecallValue-v0``: a value ``c ~ U[-1, 1]`` shown at the first step only; the last action
``a in [-2, 2]`` gets ``-(a - c)^2``. Random actions get ``-(4/3 + 1/3) = -5/3``; the best
memoryless action (0) gets ``-1/3``; recalling ``c`` gets 0.
"""

import gymnasium as gym
import numpy as np


class RecallBit(gym.Env):
    def __init__(self, T: int = 3):
        self.T = T
        self.observation_space = gym.spaces.Box(0.0, 1.0, (3,), np.float32)
        self.action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.bit, self.t = int(self.np_random.integers(2)), 0
        obs = np.zeros(3, np.float32)
        obs[self.bit] = 1.0
        return obs, {}

    def step(self, action):
        self.t += 1
        done = self.t == self.T
        r = float(done and int(action) == self.bit)
        info = {"success": r == 1.0} if done else {}
        return np.array([0, 0, 1], np.float32), r, done, False, info


class RecallValue(gym.Env):
    def __init__(self, T: int = 2):
        self.T = T
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.c, self.t = float(self.np_random.uniform(-1, 1)), 0
        return np.array([self.c, 0.0], np.float32), {}

    def step(self, action):
        self.t += 1
        done = self.t == self.T
        r = -float((np.asarray(action)[0] - self.c) ** 2) if done else 0.0
        return np.array([0.0, 1.0], np.float32), r, done, False, {}


if "tiny/RecallBit-v0" not in gym.registry:
    gym.register("tiny/RecallBit-v0", entry_point=RecallBit, max_episode_steps=None)
    gym.register("tiny/RecallValue-v0", entry_point=RecallValue)
