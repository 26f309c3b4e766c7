"""Episodic replay: whole episodes (or length-``k`` windows of them), padded, with masks.

The agents learn from *sequences* (Ni et al. 2023, Sec. 5 and App. D.1: the context length is the
full horizon ``T`` on the T-Mazes, 64 on the PyBullet occlusion tasks). An episode of length
``n`` is stored as ``n + 1`` consecutive slots of one ring of ``capacity`` slots:

    slot s:  obs o_{s+1},  action a_{s+1},  reward r_{s+1},  terminated d_{s+1}   (s < n)
    slot n:  obs o_{n+1}   (the final observation; its action/reward/terminated are unused)

so memory is in proportion to the steps stored: per step ``obs.nbytes + action.nbytes + 4``
(reward, float32) ``+ 1`` (terminated, bool), plus one slot per episode. For the T-Mazes (obs
2 x float32, action int64) that is 8 + 8 + 4 + 1 = **21 bytes per step**. Arrays grow by
doubling up to ``capacity`` (paper: 10^6); then the oldest episodes are overwritten (FIFO).

Sampling (:meth:`EpisodicReplay.sample`) is uniform over the stored episodes, with replacement.
``context=None`` returns whole episodes padded to the longest one in the batch; ``context=k``
returns, from each drawn episode, a window of ``k`` steps whose start is uniform over the
``max(n - k, 0) + 1`` possible starts (shorter episodes are returned whole, padded).

A batch (:class:`SequenceBatch`) of ``B`` sequences of ``K`` steps holds ``obs [B, K+1, *obs]``
(``obs[:, j]`` is the observation before action ``j``, ``obs[:, K]`` the one after the last),
``actions [B, K, *act]``, ``rewards [B, K]``, ``terminated [B, K]`` (float), ``mask [B, K]``
(bool, True on real steps), and ``prev_action [B, *act]`` with ``has_prev [B]``: the action taken
just before the window (``has_prev = False`` at an episode's start: the zero-padded ``a_0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch


@dataclass
class SequenceBatch:
    """``B`` padded sequences (see the module docstring for the shapes)."""

    obs: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    terminated: torch.Tensor
    mask: torch.Tensor
    prev_action: torch.Tensor
    has_prev: torch.Tensor

    def to(self, device: torch.device | str) -> SequenceBatch:
        return SequenceBatch(*(getattr(self, f).to(device) for f in self.__dataclass_fields__))


class EpisodicReplay:
    """A FIFO ring of whole episodes, sampled uniformly over episodes (module docstring)."""

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        obs_dtype: Any = np.float32,
        action_shape: tuple[int, ...] = (),
        action_dtype: Any = np.int64,
    ) -> None:
        if capacity < 2:
            raise ValueError(f"capacity must be >= 2 slots, got {capacity}")
        self.capacity = int(capacity)
        self.obs_shape, self.action_shape = tuple(obs_shape), tuple(action_shape)
        self.obs_dtype, self.action_dtype = np.dtype(obs_dtype), np.dtype(action_dtype)
        self._alloc = 0
        self._obs = np.zeros((0, *self.obs_shape), self.obs_dtype)
        self._act = np.zeros((0, *self.action_shape), self.action_dtype)
        self._rew = np.zeros(0, np.float32)
        self._term = np.zeros(0, bool)
        self._ptr = 0  # next free slot
        self._starts: list[int] = []  # first slot of each stored episode, oldest first
        self._lengths: list[int] = []
        self.steps_stored = 0

    @property
    def bytes_per_step(self) -> int:
        """Bytes of one stored step: observation + action + reward (4) + terminated (1)."""
        obs = self.obs_dtype.itemsize * int(np.prod(self.obs_shape))
        return obs + self.action_dtype.itemsize * int(np.prod(self.action_shape)) + 4 + 1

    @property
    def num_episodes(self) -> int:
        return len(self._starts)

    def __len__(self) -> int:
        return len(self._starts)

    def _grow(self, needed: int) -> None:
        new = min(self.capacity, max(2 * self._alloc, needed, 1024))
        for name in ("_obs", "_act", "_rew", "_term"):
            old = getattr(self, name)
            arr = np.zeros((new, *old.shape[1:]), old.dtype)
            arr[: self._alloc] = old
            setattr(self, name, arr)
        self._alloc = new

    def add_episode(
        self, obs: np.ndarray, actions: np.ndarray, rewards: np.ndarray, terminated: np.ndarray
    ) -> None:
        """Store one episode: ``obs [n+1, *obs]``, ``actions [n, *act]``, ``rewards [n]``,
        ``terminated [n]`` (True only where the environment terminated, not truncated)."""
        n = len(actions)
        if n < 1 or obs.shape != (n + 1, *self.obs_shape):
            raise ValueError(f"an episode needs n >= 1 actions and n + 1 observations of shape "
                             f"{self.obs_shape}; got obs {obs.shape}, actions {actions.shape}")
        if rewards.shape != (n,) or terminated.shape != (n,):
            raise ValueError(f"rewards and terminated must have shape ({n},), got "
                             f"{rewards.shape} and {terminated.shape}")
        if n + 1 > self.capacity:
            raise ValueError(f"episode of {n} steps exceeds the replay capacity {self.capacity}")
        start = self._ptr
        if start + n + 1 > self.capacity:  # wrap around: the episodes past ptr are the oldest
            while self._starts and self._starts[0] >= self._ptr:
                self.steps_stored -= self._lengths.pop(0)
                self._starts.pop(0)
            start = 0
        if start + n + 1 > self._alloc:
            self._grow(start + n + 1)
        end = start + n + 1
        # evict every stored episode that overlaps [start, end) (oldest first, FIFO)
        while self._starts and self._overlaps(self._starts[0], self._lengths[0], start, end):
            self.steps_stored -= self._lengths.pop(0)
            self._starts.pop(0)
        self._obs[start:end] = obs
        self._act[start:end - 1] = actions
        self._rew[start:end - 1] = rewards
        self._term[start:end - 1] = terminated
        self._starts.append(start)
        self._lengths.append(n)
        self.steps_stored += n
        self._ptr = end

    @staticmethod
    def _overlaps(s: int, n: int, start: int, end: int) -> bool:
        return s < end and start < s + n + 1

    def sample(
        self, batch_size: int, rng: np.random.Generator, context: int | None = None
    ) -> SequenceBatch:
        """``batch_size`` sequences from episodes drawn uniformly (with replacement)."""
        if not self._starts:
            raise ValueError("cannot sample from an empty replay buffer")
        if batch_size < 1 or (context is not None and context < 1):
            raise ValueError(f"batch_size and context must be >= 1, got {batch_size}, {context}")
        idx = rng.integers(len(self._starts), size=batch_size)
        starts = np.asarray(self._starts)[idx]
        lengths = np.asarray(self._lengths)[idx]
        if context is None:
            offset = np.zeros(batch_size, np.int64)
            K = int(lengths.max())
        else:
            offset = rng.integers(np.maximum(lengths - context, 0) + 1)
            K = min(context, int(lengths.max()))
        n = np.minimum(lengths - offset, K)  # real steps in each sequence
        first = starts + offset
        j = np.arange(K + 1)
        slot = first[:, None] + np.minimum(j[None, :], n[:, None])  # pad by repeating the end
        mask = j[None, :K] < n[:, None]
        step_slot = slot[:, :K]
        has_prev = offset > 0
        prev = self._act[np.where(has_prev, first - 1, first)]
        prev = np.where(has_prev.reshape(-1, *[1] * len(self.action_shape)), prev, 0)
        return SequenceBatch(
            obs=torch.from_numpy(self._obs[slot]),
            actions=torch.from_numpy(self._act[step_slot]),
            rewards=torch.from_numpy(self._rew[step_slot] * mask),
            terminated=torch.from_numpy((self._term[step_slot] & mask).astype(np.float32)),
            mask=torch.from_numpy(mask),
            prev_action=torch.from_numpy(prev),
            has_prev=torch.from_numpy(has_prev),
        )

    def state_dict(self) -> dict[str, Any]:
        """The stored steps only (not the unused allocation), for checkpoints."""
        used = max((s + n + 1 for s, n in zip(self._starts, self._lengths, strict=True)),
                   default=0)
        return {"capacity": self.capacity, "ptr": self._ptr, "starts": list(self._starts),
                "lengths": list(self._lengths), "obs": self._obs[:used].copy(),
                "act": self._act[:used].copy(), "rew": self._rew[:used].copy(),
                "term": self._term[:used].copy()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"checkpoint replay capacity {state['capacity']} != {self.capacity}")
        used = len(state["obs"])
        self._alloc = 0
        self._grow(max(used, 1))
        self._obs[:used], self._act[:used] = state["obs"], state["act"]
        self._rew[:used], self._term[:used] = state["rew"], state["term"]
        self._ptr = state["ptr"]
        self._starts, self._lengths = list(state["starts"]), list(state["lengths"])
        self.steps_stored = int(sum(self._lengths))
