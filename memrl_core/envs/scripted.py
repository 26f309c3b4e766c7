"""Scripted reference policies for the three-phase pixel tasks (Ni et al. 2023, Sec. 5).

They read the environment's hidden state (``env.unwrapped``: position, room, apples, cue) and
walk shortest paths, so they are references, not learners:

- the *oracle* of each task succeeds in every episode;
- :func:`visual_match_memoryless` forgets the phase-1 colour: it always picks the square at one
  fixed place. The colours are shuffled each episode, so it succeeds with probability 1/3, the
  paper's optimal Markovian success rate on Passive Visual Match;
- :func:`key_to_door_greedy` maximises only immediate rewards, the paper's reference line
  without long-term credit assignment on Key-to-Door: nothing pays for the key, so it never
  fetches it and never opens the door.

All of them eat apples the same way in phase 2 (:func:`apple_greedy_action`: walk to the
nearest apple on the board), so on the same seed their phase-2 rewards are identical and their
returns differ only by the final reward.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from memrl_core.envs.key_to_door import DOOR_CELL, KeyToDoor
from memrl_core.envs.three_phase import APPLE, DOWN, UP, ThreePhaseGridEnv, shortest_paths
from memrl_core.envs.visual_match import SQUARE_CELLS, PassiveVisualMatch

Policy = Callable[[Any], int]  # takes the (unwrapped) env, returns an action


def walk_to(
    env: ThreePhaseGridEnv, cell: tuple[int, int], avoid: Sequence[tuple[int, int]] = ()
) -> int:
    """First action of a shortest walk to ``cell`` that steps on none of the cells ``avoid``
    (``cell`` counts as open even if it blocks, as a closed door does: the agent then waits
    beside it); ``UP`` when already there."""
    passable = env.passable()
    for other in avoid:
        passable[other] = False
    passable[cell] = True
    first = int(shortest_paths(passable, env.pos)[1][cell])
    return UP if first < 0 else first


def apple_greedy_action(env: ThreePhaseGridEnv) -> int:
    """Phase 2: walk to the nearest apple on the board (ties: the first in reading order); if
    none is on the board, to the apple that comes back soonest."""
    dist, first = shortest_paths(env.passable(), env.pos)
    rows, cols = env.apple_cells[:, 0], env.apple_cells[:, 1]
    targets = (env.board[rows, cols] == APPLE) & (dist[rows, cols] > 0)
    if targets.any():
        i = int(np.argmin(np.where(targets, dist[rows, cols], np.iinfo(np.int64).max)))
    else:
        i = int(np.argmin(env.apple_back_at))
    a = int(first[rows[i], cols[i]])
    return UP if a < 0 else a


def walk_to_square(env: PassiveVisualMatch, square: int) -> int:
    """Phase 3 of Visual Match: walk to the square at place ``square`` around the other two
    (stepping on one would choose it)."""
    others = [cell for i, cell in enumerate(SQUARE_CELLS) if i != square]
    return walk_to(env, SQUARE_CELLS[square], others)


def visual_match_oracle(env: Any) -> int:
    """Passive Visual Match, optimal: eat apples, then walk to the square of the target colour."""
    env = env.unwrapped
    if env.phase == 2:
        return apple_greedy_action(env)
    if env.phase == 3 and env.chosen < 0:
        return walk_to_square(env, env.square_colours.index(env.target))
    return UP  # phase 1 (shut in) or after the choice: nothing left to do


def visual_match_memoryless(square: int = 1) -> Policy:
    """Passive Visual Match without memory of the colour: eat apples as the oracle does, then
    walk to the square at place ``square`` (0 left, 1 middle, 2 right), whatever the target.
    Its success rate is 1/3: the three colours are in a uniformly random order."""
    if isinstance(square, bool) or square not in (0, 1, 2):
        raise ValueError(f"square must be 0 (left), 1 (middle) or 2 (right), got {square!r}")

    def policy(env: Any) -> int:
        env = env.unwrapped
        if env.phase == 2:
            return apple_greedy_action(env)
        if env.phase == 3 and env.chosen < 0:
            return walk_to_square(env, square)
        return UP

    return policy


def key_to_door_oracle(env: Any) -> int:
    """Key-to-Door, optimal: fetch the key, eat apples, open the door."""
    env = env.unwrapped
    if env.phase == 1:
        return walk_to(env, env.key_cell) if not env.has_key else UP
    if env.phase == 2:
        return apple_greedy_action(env)
    return UP if env.door_open else walk_to(env, DOOR_CELL)


def key_to_door_greedy(env: Any) -> int:
    """Key-to-Door, greedy for immediate reward: the key pays nothing, so phase 1 is spent
    pressing down (the agent stays in the start rows, below the key); apples as the oracle;
    in phase 3 it walks to the door, which stays shut."""
    env = env.unwrapped
    if env.phase == 1:
        return DOWN
    if env.phase == 2:
        return apple_greedy_action(env)
    return walk_to(env, DOOR_CELL)


@dataclass(frozen=True)
class EpisodeResult:
    """One episode of a scripted policy: its return, success, apples eaten and length."""

    episode_return: float
    success: bool
    apples_eaten: int
    length: int


def run_episode(env: gym.Env, policy: Policy, seed: int | None = None) -> EpisodeResult:
    """Play one episode of ``policy`` on ``env`` (a task or a ``gym.make`` of one)."""
    if not isinstance(env.unwrapped, PassiveVisualMatch | KeyToDoor):
        raise TypeError(f"run_episode plays the three-phase pixel tasks, got {env.unwrapped!r}")
    env.reset(seed=seed)
    total, length, done, info = 0.0, 0, False, {}
    while not done:
        _, r, terminated, truncated, info = env.step(policy(env))
        total, length, done = total + float(r), length + 1, terminated or truncated
    return EpisodeResult(total, bool(info["success"]), int(info["apples_eaten"]), length)


def evaluate(env: gym.Env, policy: Policy, seeds: Sequence[int]) -> dict[str, np.ndarray]:
    """Episodes of ``policy`` on ``env``, one per seed: arrays ``episode_return``,
    ``success`` and ``apples_eaten`` (the reference lines of the pixel-task figures)."""
    results = [run_episode(env, policy, int(s)) for s in seeds]
    return {
        "episode_return": np.array([r.episode_return for r in results]),
        "success": np.array([r.success for r in results]),
        "apples_eaten": np.array([r.apples_eaten for r in results]),
    }
