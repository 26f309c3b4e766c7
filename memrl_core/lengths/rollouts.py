"""Rollouts of a black-box Gymnasium environment under a behaviour: the data from which
:mod:`memrl_core.lengths.estimate` (counting) and :mod:`memrl_core.lengths.predictive`
(fitting) estimate the memory lengths of Defs. 1.A and 1.B (Ni et al. 2023).

The lengths are over the histories that a behaviour **visits**: the same environment can
have a long memory under one policy and none under another (a policy that walks straight to
the goal never meets the observations that older history would predict). So every rollout is
taken under an explicit behaviour, and :func:`as_behaviour` accepts the policies of this
project: ``None`` (uniformly random actions), a function of the observation, a trained
:class:`~memrl_core.agents.common.SequenceAgent`, a batched reference policy of
:mod:`memrl_core.envs.tmaze_policies` (``reset(num_envs)``, then actions for a batch), a
scripted policy that reads the environment (:class:`Scripted`) or any :class:`Behaviour`.

Observations become integer ids by value (``obs_key(o)``, by default the observation itself
as an array of numbers); :attr:`Rollouts.values` keeps the observation of each id. Episode
``e`` is reset with its own seed drawn from ``numpy.random.SeedSequence(seed)``, so two calls
with different seeds share no environment seed.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
import torch
from tqdm.auto import tqdm

import memrl_core.envs  # noqa: F401  (registers the memrl/ environments for ids)
from memrl_core.agents.common import SequenceAgent
from memrl_core.checks import MAX_COUNT, MAX_HORIZON, MAX_SEED, check_int
from memrl_core.lengths.model import check_flag

Actor = Callable[[Any], Any]
"""One episode of a behaviour: ``act(o_t) -> a_t``, called once per step with the observation
as the environment returns it (an actor with memory keeps it between calls)."""

CONTINUOUS_VALUES = 50
"""Rollouts look continuous when they hold more than this many distinct observation values
and more than one for every two observations."""


@runtime_checkable
class Behaviour(Protocol):
    """A behaviour policy: ``begin(env, rng)`` starts an episode of ``env`` (already reset) and
    returns its :data:`Actor`; ``rng`` is the call's own generator for random choices."""

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor: ...


@dataclass(frozen=True)
class Uniform:
    """Uniformly random actions of a ``Discrete`` action space."""

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor:
        n, start = int(env.action_space.n), int(env.action_space.start)
        return lambda obs: start + int(rng.integers(n))


@dataclass(frozen=True)
class ObservationPolicy:
    """A function of the current observation, the same in every episode."""

    policy: Callable[[Any], Any]

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor:
        return self.policy


@dataclass(frozen=True)
class BatchedPolicy:
    """A reference policy acting on a batch of observations after ``reset(num_envs)`` (those of
    :mod:`memrl_core.envs.tmaze_policies`), run as a batch of one."""

    policy: Any

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor:
        self.policy.reset(1)
        return lambda obs: self.policy(np.asarray(obs)[None])[0]


@dataclass(frozen=True)
class Scripted:
    """A scripted policy that reads the environment itself (its hidden state), such as those of
    :mod:`memrl_core.envs.scripted`: ``policy(env) -> a_t``."""

    policy: Callable[[gym.Env], Any]

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor:
        return lambda obs: self.policy(env)


@dataclass(frozen=True)
class AgentPolicy:
    """A :class:`~memrl_core.agents.common.SequenceAgent` acting on one environment from its
    initial recurrent state, as :func:`memrl_core.train.play` runs it (greedy by default)."""

    agent: SequenceAgent
    greedy: bool = True

    def begin(self, env: gym.Env, rng: np.random.Generator) -> Actor:
        agent = self.agent
        state = agent.initial_state(1)
        prev = torch.zeros(1, agent.history.action_dim, device=agent.device)

        def act(obs: Any) -> int:
            nonlocal state, prev
            o = torch.as_tensor(np.asarray(obs)[None], device=agent.device)
            a, state = agent.act(o.float() if o.dtype == torch.float64 else o, prev, state,
                                 self.greedy)
            prev = agent.action_features(a)
            return int(a[0])

        return act


def as_behaviour(policy: object) -> Behaviour:
    """``policy`` as a :class:`Behaviour` (module docstring); a ``TypeError`` if it is none of
    the accepted kinds."""
    if policy is None:
        return Uniform()
    if isinstance(policy, Behaviour):
        return policy
    if isinstance(policy, SequenceAgent):
        return AgentPolicy(policy)
    if callable(policy) and callable(getattr(policy, "reset", None)):
        return BatchedPolicy(policy)
    if callable(policy):
        return ObservationPolicy(policy)
    raise TypeError("policy must be None (uniform), a function of the observation, a "
                    f"SequenceAgent or a Behaviour, got {type(policy).__name__}")


@dataclass(frozen=True, eq=False)
class Rollouts:
    """Episodes ``e = 0 .. E-1`` stored flat: episode ``e`` takes the actions
    ``actions[starts[e]:starts[e + 1]]`` (``a_1 .. a_n``) with their rewards, and its
    observations ``o_1 .. o_{n+1}`` are ``obs[starts[e] + e : starts[e + 1] + e + 1]``.

    ``obs`` holds ids; ``values[i]`` is the observation of id ``i`` as a flat float vector.
    ``cut`` counts the episodes stopped at ``max_steps`` that the environment had not ended.
    """

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    starts: np.ndarray
    values: np.ndarray
    num_actions: int
    cut: int = 0

    @classmethod
    def from_episodes(cls, obs: list[np.ndarray], actions: list[np.ndarray],
                      rewards: list[np.ndarray], num_actions: int,
                      values: np.ndarray | None = None) -> Rollouts:
        """Rollouts from per-episode arrays of observation ids (one more than actions),
        action ids in ``0 .. num_actions - 1`` and rewards; ``values`` defaults to each id as
        a number."""
        if not obs or not len(obs) == len(actions) == len(rewards):
            raise ValueError("obs, actions and rewards must hold the same number (>= 1) of "
                             "episodes")
        for e, (o, a, r) in enumerate(zip(obs, actions, rewards, strict=True)):
            if not len(o) == len(a) + 1 == len(r) + 1 or len(a) < 1:
                raise ValueError(f"episode {e} must have n >= 1 actions and rewards and n + 1 "
                                 f"observations, got {len(o)}, {len(a)}, {len(r)}")
        flat_obs = np.concatenate(obs).astype(np.int32)
        flat_act = np.concatenate(actions).astype(np.int32)
        if flat_obs.min() < 0 or (flat_act.min() < 0) or flat_act.max() >= num_actions:
            raise ValueError(f"observation ids must be >= 0 and action ids in "
                             f"0..{num_actions - 1}")
        if values is None:
            values = np.arange(int(flat_obs.max()) + 1, dtype=np.float64)[:, None]
        starts = np.concatenate([[0], np.cumsum([len(a) for a in actions])]).astype(np.int64)
        return cls(flat_obs, flat_act, np.concatenate(rewards).astype(np.float64), starts,
                   np.asarray(values, dtype=np.float64), int(num_actions))

    @property
    def episodes(self) -> int:
        return len(self.starts) - 1

    @property
    def steps(self) -> int:
        """The number of samples ``(h_{1:t}, a_t, r_t, o_{t+1})``: one per action."""
        return len(self.actions)

    @property
    def num_values(self) -> int:
        return len(self.values)

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.starts)

    @cached_property
    def episode_of_step(self) -> np.ndarray:
        """The episode of every step."""
        return np.repeat(np.arange(self.episodes), self.lengths)

    @cached_property
    def time_of_step(self) -> np.ndarray:
        """The 1-based step ``t`` of every step."""
        return np.arange(self.steps) - np.repeat(self.starts[:-1], self.lengths) + 1

    def obs_position(self, steps: np.ndarray, back: int = 0) -> np.ndarray:
        """Where ``o_{t - back}`` of each step (``t > back``) lies in :attr:`obs`."""
        return steps + self.episode_of_step[steps] - back

    def looks_continuous(self) -> bool:
        """More than :data:`CONTINUOUS_VALUES` distinct observations, and more than one for
        every two observations: too few samples per value to count anything."""
        return self.num_values > max(CONTINUOUS_VALUES, len(self.obs) / 2)

    def describe_obs(self, i: int) -> str:
        """Observation id ``i`` as its value (a number, or a short vector)."""
        v = self.values[i]
        if len(v) == 1:
            return f"{v[0]:g}"
        text = ",".join(f"{x:g}" for x in v[:6])
        return f"({text}{',...' if len(v) > 6 else ''})"


def resolve_env(env: gym.Env | str, env_kwargs: Mapping[str, Any] | None) -> gym.Env:
    """``env`` itself, or ``gymnasium.make(env, **env_kwargs)`` for a registered id."""
    if isinstance(env, str):
        try:
            return gym.make(env, **dict(env_kwargs or {}))
        except gym.error.Error as e:
            raise ValueError(f"env {env!r} is not a registered Gymnasium id: {e}") from None
    if not isinstance(env, gym.Env):
        raise TypeError(f"env must be a gymnasium.Env or a registered id (a str), "
                        f"got {type(env).__name__}")
    if env_kwargs:
        raise TypeError("env_kwargs apply only when env is an id (a str)")
    return env


def _vector(obs: object, obs_key: Callable[[object], object] | None) -> np.ndarray:
    """The observation as a flat float vector (``-0.0`` as ``0.0``), or a ``TypeError`` naming
    ``obs_key`` for a dict or another value that is not an array of numbers."""
    keyed = obs if obs_key is None else obs_key(obs)
    try:
        v = np.asarray(keyed, dtype=np.float64).ravel() + 0.0
    except (TypeError, ValueError):
        what = "a dict (a Dict space)" if isinstance(keyed, dict) else type(keyed).__name__
        raise TypeError(f"the observation is {what}, not an array of numbers: pass obs_key, a "
                        "function from an observation to an array of numbers (e.g. obs_key="
                        "lambda o: o['image'], or a discretiser such as lambda o: "
                        "np.round(o, 1))") from None
    if not np.all(np.isfinite(v)):
        raise ValueError("an observation is not finite (NaN or infinite): pass obs_key to map "
                         "it to finite numbers")
    return v


def collect_episodes(
    env: gym.Env | str,
    episodes: int,
    policy: object = None,
    *,
    seed: int = 0,
    obs_key: Callable[[object], object] | None = None,
    max_steps: int = 10_000,
    env_kwargs: Mapping[str, Any] | None = None,
    progress: bool = True,
    discrete: bool = False,
) -> Rollouts:
    """Roll ``env`` (a ``gymnasium.Env`` or a registered id, made with ``env_kwargs``) out for
    ``episodes`` episodes under ``policy`` (:func:`as_behaviour`); a ``Discrete`` action space
    is required. An episode that the environment has not ended after ``max_steps`` actions is
    cut there, kept, and counted in a warning. ``discrete=True`` (the counting estimator)
    stops with a ``ValueError`` as soon as the observations look continuous
    (:meth:`Rollouts.looks_continuous`, checked from 1000 observations on).
    """
    episodes = check_int("episodes", episodes, 1, MAX_COUNT)
    max_steps = check_int("max_steps", max_steps, 1, MAX_HORIZON)
    seed = check_int("seed", seed, 0, MAX_SEED)
    check_flag("progress", progress)
    if obs_key is not None and not callable(obs_key):
        raise TypeError(f"obs_key must be None or a function, got {type(obs_key).__name__}")
    behaviour = as_behaviour(policy)
    made = isinstance(env, str)
    env = resolve_env(env, env_kwargs)
    try:
        return _collect(env, episodes, behaviour, seed, obs_key, max_steps, progress, discrete)
    finally:
        if made:
            env.close()


def _check_spaces(env: gym.Env, obs_key: Callable[[object], object] | None) -> None:
    if not isinstance(env.action_space, gym.spaces.Discrete):
        raise ValueError(f"env.action_space must be Discrete, got {env.action_space}")
    structured = (gym.spaces.Dict, gym.spaces.Text, gym.spaces.Graph, gym.spaces.Sequence)
    if obs_key is None and isinstance(env.observation_space, structured):
        raise TypeError(f"env.observation_space is {type(env.observation_space).__name__}: "
                        "pass obs_key, a function from an observation to an array of numbers "
                        "(e.g. obs_key=lambda o: o['image'])")


def _collect(env: gym.Env, episodes: int, behaviour: Behaviour, seed: int,
             obs_key: Callable[[object], object] | None, max_steps: int, progress: bool,
             discrete: bool) -> Rollouts:
    _check_spaces(env, obs_key)
    env_seeds, policy_seed = np.random.SeedSequence(seed).spawn(2)
    reset_seeds = env_seeds.generate_state(episodes)
    rng = np.random.default_rng(policy_seed)
    env.action_space.seed(int(rng.integers(MAX_SEED)))
    start = int(env.action_space.start)
    ids: dict[bytes, int] = {}
    values: list[np.ndarray] = []

    def id_of(obs: object) -> int:
        v = _vector(obs, obs_key)
        if values and len(v) != len(values[0]):
            raise ValueError(f"observations must all have one size, got {len(values[0])} and "
                             f"{len(v)} numbers: pass obs_key to make them so")
        i = ids.setdefault(v.tobytes(), len(ids))
        if i == len(values):
            values.append(v)
        return i

    obs_ids: list[int] = []
    actions: list[int] = []
    rewards: list[float] = []
    starts, cut = [0], 0
    for e in tqdm(range(episodes), disable=not progress, unit="ep", desc="rollouts"):
        obs, _ = env.reset(seed=int(reset_seeds[e]))
        act = behaviour.begin(env, rng)
        obs_ids.append(id_of(obs))
        for _ in range(max_steps):
            a = act(obs)
            if not env.action_space.contains(a):
                raise ValueError(f"policy returned {a!r}, not an action of {env.action_space}")
            obs, r, terminated, truncated, _ = env.step(a)
            actions.append(int(a) - start)
            rewards.append(float(r))
            obs_ids.append(id_of(obs))
            if terminated or truncated:
                break
        else:
            cut += 1
        starts.append(len(actions))
        if discrete and len(obs_ids) >= 1000 and len(values) > max(CONTINUOUS_VALUES,
                                                                  len(obs_ids) / 2):
            raise ValueError(continuous_error(len(values), len(obs_ids)))
    if cut:
        warnings.warn(f"{cut} of {episodes} episodes were cut at max_steps={max_steps} (the env "
                      "had not ended them); their steps are kept, and no length past "
                      f"{max_steps} can be seen", stacklevel=3)
    return Rollouts(np.asarray(obs_ids, np.int32), np.asarray(actions, np.int32),
                    np.asarray(rewards, np.float64), np.asarray(starts, np.int64),
                    np.asarray(values, np.float64), int(env.action_space.n), cut)


def continuous_error(num_values: int, num_obs: int) -> str:
    return (f"the observations look continuous ({num_values} distinct values in {num_obs} "
            "observations): counting needs repeated values; pass obs_key, a discretiser "
            "(e.g. obs_key=lambda o: np.round(o, 1)), or use "
            "memrl_core.lengths.predictive.predictive_memory_lengths")


def rollouts_of(source: Rollouts | gym.Env | str, sampling: Mapping[str, Any], progress: bool,
                discrete: bool) -> Rollouts:
    """``source`` itself, or :func:`collect_episodes` of it with the keyword arguments
    ``sampling`` (``episodes``, ``policy``, ``seed``, ...)."""
    if isinstance(source, Rollouts):
        if sampling:
            raise TypeError(f"{', '.join(sampling)}: these apply only when source is an env")
        return source
    if "episodes" not in sampling:
        raise TypeError("episodes is required when source is an env")
    return collect_episodes(source, **sampling, progress=progress, discrete=discrete)
