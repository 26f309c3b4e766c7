"""Occlusion wrappers: the "-P" and "-V" short-term memory tasks (Ni et al. 2023, Sec. 5.3).

The paper's short-term memory benchmark takes locomotion tasks whose observation is the robot's
state and hides half of it: "-P" keeps only positions (joint angles, heights, orientations),
"-V" keeps only velocities. Neither half is Markov, but a few recent observations recover the
rest (a velocity is a difference of two positions; positions integrate velocities), which is
why Table 1 lists the PyBullet-P benchmark with memory length 2 and short credit assignment.

:class:`ObservationOcclusion` wraps any Gymnasium env with a 1-D ``Box`` observation, given
which observation indices are positions and which are velocities (an exact partition of the
indices, so nothing is left unclassified to leak through), and exposes one group, in index
order. :data:`INDEX_MAPS` holds the maps of the supported tasks, each read from the
observation layout that Gymnasium documents and builds in ``_get_obs``:

- ``Pendulum`` (``Pendulum-v1``): ``o = (cos th, sin th, th_dot)``; P = (0, 1), V = (2,).
- ``HalfCheetah`` (``HalfCheetah-v5``): ``qpos[1:]`` (8: rootz, rooty, six joint angles) then
  ``qvel`` (9); P = 0..7, V = 8..16.
- ``Hopper`` (``Hopper-v5``): ``qpos[1:]`` (5) then ``clip(qvel, -10, 10)`` (6); P = 0..4,
  V = 5..10.
- ``Walker2d`` (``Walker2d-v5``): ``qpos[1:]`` (8) then ``clip(qvel, -10, 10)`` (9);
  P = 0..7, V = 8..16.
- ``Ant`` (``Ant-v5`` made with ``include_cfrc_ext_in_observation=False``): ``qpos[2:]`` (13:
  torso height, orientation quaternion, eight joint angles) then ``qvel`` (14); P = 0..12,
  V = 13..26. By default Ant-v5 appends 78 contact forces, which are neither positions nor
  velocities; the paper's -P/-V tasks observe only the two groups, so they are switched off.

Why Gymnasium's MuJoCo v5 bodies and not PyBullet's: the paper used PyBullet's Ant,
HalfCheetah, Hopper and Walker, but PyBullet's Gym environments (``pybullet_envs``) import the
unmaintained ``gym`` package at import time, so under Gymnasium they would need a second copy of
the old API and an adapter. The MuJoCo v5 tasks are the same four bodies in a maintained
simulator (the ``mujoco`` wheel), with documented, versioned observation layouts. Their dynamics
and rewards differ from PyBullet's, so returns are not comparable with the paper's numbers;
the comparison that carries over is LSTM against GPT on the same task.

Registered ids: ``memrl/<Task>-P-v0`` and ``memrl/<Task>-V-v0`` for ``Pendulum`` always and for
the four MuJoCo tasks when ``mujoco`` is installed (see :func:`occlusion_specs`); extra
``gym.make`` kwargs (e.g. ``render_mode``) go to the underlying task.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

PARTS = ("P", "V")  # "-P" keeps positions, "-V" keeps velocities


@dataclass(frozen=True)
class IndexMap:
    """Which observation indices of ``env_id`` (made with ``make_kwargs``) are positions and
    which are velocities."""

    env_id: str
    positions: tuple[int, ...]
    velocities: tuple[int, ...]
    make_kwargs: tuple[tuple[str, Any], ...] = ()

    @property
    def obs_dim(self) -> int:
        return len(self.positions) + len(self.velocities)


def _split(n_pos: int, n_vel: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Positions first, then velocities: the layout of every supported task."""
    return tuple(range(n_pos)), tuple(range(n_pos, n_pos + n_vel))


INDEX_MAPS: dict[str, IndexMap] = {
    "Pendulum": IndexMap("Pendulum-v1", *_split(2, 1)),
    "HalfCheetah": IndexMap("HalfCheetah-v5", *_split(8, 9)),
    "Hopper": IndexMap("Hopper-v5", *_split(5, 6)),
    "Walker2d": IndexMap("Walker2d-v5", *_split(8, 9)),
    "Ant": IndexMap(
        "Ant-v5", *_split(13, 14), make_kwargs=(("include_cfrc_ext_in_observation", False),)
    ),
}
MUJOCO_TASKS = ("HalfCheetah", "Hopper", "Walker2d", "Ant")


def mujoco_available() -> bool:
    """Whether Gymnasium's MuJoCo tasks can be made: they need the ``mujoco`` package and
    ``imageio`` (imported by their renderer); checked without importing either."""
    return all(importlib.util.find_spec(m) is not None for m in ("mujoco", "imageio"))


def _check_indices(name: str, indices: Sequence[int], dim: int) -> tuple[int, ...]:
    if isinstance(indices, str | bytes) or not isinstance(indices, Sequence) or not indices:
        raise TypeError(f"{name} must be a non-empty sequence of integers in [0, {dim - 1}]")
    for i in indices:
        if isinstance(i, bool) or not isinstance(i, int | np.integer):
            raise TypeError(f"{name} must hold integers in [0, {dim - 1}], got {i!r}")
        if not 0 <= i < dim:
            raise ValueError(f"{name} must hold integers in [0, {dim - 1}], got {i}")
    if len(set(indices)) != len(indices):
        raise ValueError(f"{name} has repeated indices: {list(indices)}")
    return tuple(int(i) for i in indices)


class ObservationOcclusion(gym.ObservationWrapper[np.ndarray, Any, np.ndarray]):
    """Expose only the positions (``part="P"``) or only the velocities (``part="V"``) of an
    env's 1-D ``Box`` observation.

    ``positions`` and ``velocities`` must partition ``0 .. obs_dim - 1``: each index in exactly
    one group, so the map is complete and the hidden group is really gone. The new observation
    is ``obs[kept]`` with the kept indices in increasing order, and its space is the ``Box`` of
    the kept bounds, same dtype. Reward, termination and ``info`` are the underlying env's
    (``info`` may carry the full state, as Gymnasium's MuJoCo tasks' ``x_position`` does: an
    agent must read only the observation).

    Actions are checked as the T-Mazes check theirs, not clipped or truncated as the underlying
    tasks would: ``step`` raises ``ValueError`` for an action of another shape than the action
    space's, or with a NaN or a value outside its bounds. Unlike the T-Mazes, a step after the
    episode ended is the underlying task's: the MuJoCo bodies and the pendulum go on being
    simulated (Gymnasium allows it); a vector env resets them instead.
    """

    def __init__(
        self,
        env: gym.Env,
        positions: Sequence[int],
        velocities: Sequence[int],
        part: str,
    ) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"ObservationOcclusion needs a 1-D Box observation space, got {space}")
        dim = space.shape[0]
        pos = _check_indices("positions", positions, dim)
        vel = _check_indices("velocities", velocities, dim)
        if set(pos) & set(vel):
            raise ValueError(f"positions and velocities overlap at {sorted(set(pos) & set(vel))}")
        missing = sorted(set(range(dim)) - set(pos) - set(vel))
        if missing:
            raise ValueError(
                f"positions and velocities must cover all {dim} observation indices; "
                f"unassigned: {missing}"
            )
        if part not in PARTS:
            raise ValueError(f"part must be 'P' (positions) or 'V' (velocities), got {part!r}")
        self.part = part
        self.positions, self.velocities = pos, vel
        self.kept = np.array(sorted(pos if part == "P" else vel), dtype=np.int64)
        self.observation_space = spaces.Box(
            low=space.low[self.kept], high=space.high[self.kept], dtype=space.dtype
        )

    def step(self, action: Any) -> tuple[np.ndarray, Any, bool, bool, dict[str, Any]]:
        space = self.action_space
        if isinstance(space, spaces.Box):
            a = np.asarray(action)
            valid = (a.shape == space.shape and np.issubdtype(a.dtype, np.number)
                     and bool(np.all(a >= space.low) and np.all(a <= space.high)))
        else:
            valid = space.contains(action)
        if not valid:
            raise ValueError(f"action must be a member of {space}, got {action!r}")
        return super().step(action)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return observation[self.kept]


def make_occluded(task: str, part: str, **kwargs: Any) -> ObservationOcclusion:
    """``task`` (a key of :data:`INDEX_MAPS`) made with ``gym.make`` (its own time limit),
    keeping part ``"P"`` or ``"V"``; ``kwargs`` go to ``gym.make`` of the underlying env."""
    if task not in INDEX_MAPS:
        raise ValueError(f"task must be one of {sorted(INDEX_MAPS)}, got {task!r}")
    if task in MUJOCO_TASKS and not mujoco_available():
        raise ModuleNotFoundError(f"{task} needs the packages mujoco and imageio (pip install)")
    index_map = INDEX_MAPS[task]
    env = gym.make(index_map.env_id, **dict(index_map.make_kwargs), **kwargs)
    return ObservationOcclusion(env, index_map.positions, index_map.velocities, part)


def occlusion_specs() -> list[tuple[str, str, str]]:
    """``(id, task, part)`` of every occlusion task that can be made on this machine: Pendulum
    always, the MuJoCo tasks when ``mujoco`` is installed. ``memrl_core.envs`` registers them."""
    tasks = [t for t in INDEX_MAPS if t not in MUJOCO_TASKS or mujoco_available()]
    return [(f"memrl/{t}-{p}-v0", t, p) for t in tasks for p in PARTS]
