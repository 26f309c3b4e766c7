"""Reward and transition memory lengths of a black-box environment, by counting (Ni et al.
2023, Defs. 1.A and 1.B), for Gymnasium envs with discrete actions and finitely many
observation values. Rollouts come from :mod:`memrl_core.lengths.rollouts`.

Def. 1.A asks for the smallest ``n`` such that ``E[r_t | h_{1:t}, a_t]`` is a function of
``(t, h_{t-n+1:t}, a_t)``. If it is a function of the length-``m`` suffix but not of the
length-``(m - 1)`` one, some **group** of samples sharing ``(t, h_{t-m+2:t}, a_t)`` splits, by
the one older element (``o_{t-m+1}`` and the action after it, or "the history starts here"),
into **subgroups** with different means; for ``n >= m`` no such split exists. So the
estimate is ``1 + max n`` over groups of suffix length ``n`` that split significantly (0 if
none). Def. 1.B is the same with the law of ``o_{t+1}``: one indicator per observation value.

**Counting.** The groups are built one suffix length at a time, each level refining the last
by one older element (a suffix tree over the samples). A subgroup with fewer than
``min_count`` samples cannot be tested, and neither can any longer suffix inside it, so its
samples leave the tree: every level holds at most one entry per sample, and the memory is
linear in the number of samples whatever the number of observation values. ``max_suffix``
stops the tree at that suffix length.

**Confidence.** Every subgroup mean gets a Hoeffding interval
``mean +- range * sqrt(log(2 M / delta') / (2 count))``, where ``M`` is the number of intervals
over all levels (a union bound; the tree is built twice, once to count them), ``delta' =
delta / 2`` for each length and ``range`` the reward range (``reward_range``, which must cover
the observed rewards, or the observed range) or 1 for indicators. A split counts only when two
subgroups' intervals are disjoint, so with probability at least ``1 - delta`` every split found
is real and the estimate is a **lower bound** on the memory length over the histories the
behaviour visits. It reaches the true value only where the behaviour visits, often enough, the
histories that reveal the dependence: each result states the longest suffix that had two
subgroups of ``min_count`` samples (``longest_tested``). A 0 with ``longest_tested = 1`` says
little.

**Pooling over t.** The definitions condition on ``t``, so by default samples are grouped by
``t`` as well, and a long episode leaves few samples per group. ``pool_time=True`` drops ``t``
from the groups: it estimates the length of the *time-homogeneous* reading, the smallest ``n``
with ``E[r_t | h_{1:t}, a_t]`` a function of ``(h_{t-n+1:t}, a_t)`` alone (a suffix longer than
the history is the whole history, so "the history starts here" is one of the older elements).
That length is at least the paper's, and equal to it when the environment's laws given a
suffix do not depend on ``t``; where they do (a reward paid at a fixed step), the pooled
estimate can exceed the paper's length.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from memrl_core.checks import MAX_COUNT, MAX_HORIZON, Range, check_int, check_number
from memrl_core.lengths.model import check_flag
from memrl_core.lengths.rollouts import Rollouts, continuous_error, rollouts_of
from memrl_core.page import wrap


@dataclass(frozen=True)
class SplitWitness:
    """A group (``t``, unless pooled; the last ``n`` observations; ``a_t``) whose subgroups, by
    the one older element, have disjoint confidence intervals for ``quantity``."""

    quantity: str
    t: int | None
    n: int
    action: int
    suffixes: tuple[str, str]
    means: tuple[float, float]
    counts: tuple[int, int]
    half_widths: tuple[float, float]

    def __str__(self) -> str:
        at = "" if self.t is None else f"t = {self.t}, "
        lines = [wrap(f"{self.quantity} at {at}a_t = {self.action}: histories sharing the last "
                      f"{self.n} observation(s) split by the one before:")]
        for s, m, c, w in zip(self.suffixes, self.means, self.counts, self.half_widths,
                              strict=True):
            lines.append(wrap(f"  {s}: {m:.3f} +- {w:.3f} ({c} samples)", "    "))
        return "\n".join(lines)


@dataclass(frozen=True)
class MemoryEstimate:
    """Counted lower bounds on ``m_reward`` and ``m_transit``, with what could be tested."""

    reward_memory: int
    transition_memory: int
    delta: float
    episodes: int
    samples: int
    longest_tested: int
    tested_samples: tuple[int, ...]
    """Samples in tested subgroups for suffix lengths ``1 .. longest_tested``."""
    pool_time: bool
    reward_witness: SplitWitness | None
    transition_witness: SplitWitness | None

    @property
    def memory(self) -> int:
        return max(self.reward_memory, self.transition_memory)

    @property
    def confidence(self) -> str:
        pooled = ", pooled over t" if self.pool_time else ""
        return (f"with probability >= {1 - self.delta:.3g}, m_reward >= {self.reward_memory} and "
                f"m_transit >= {self.transition_memory} on the visited histories{pooled} "
                f"({self.episodes} episodes, {self.samples} samples; suffixes up to "
                f"{self.longest_tested} tested)")

    def __str__(self) -> str:
        lines = [wrap(self.confidence)]
        lines += [str(w) for w in (self.reward_witness, self.transition_witness) if w]
        return "\n".join(lines)


@dataclass(frozen=True)
class _Level:
    """The tested subgroups of one level: samples ``steps`` of parents (suffix length ``n``)
    with at least two subgroups of ``min_count`` samples, ``child`` their subgroup (numbered
    parent by parent), ``parent[c]``, ``count[c]`` and a sample ``example[c]`` of each."""

    n: int
    steps: np.ndarray
    child: np.ndarray
    parent: np.ndarray
    count: np.ndarray
    example: np.ndarray


def _levels(r: Rollouts, pool_time: bool, min_count: int, max_suffix: int) -> Iterator[_Level]:
    """The suffix tree of the module docstring, one level (suffix length ``n -> n + 1``) at a
    time; samples of subgroups below ``min_count`` and of histories that start leave it."""
    t = r.time_of_step
    codes = r.num_values * r.num_actions + 1  # 0: the history starts; else (o, a) + 1
    first = r.actions.astype(np.int64) if pool_time else t * r.num_actions + r.actions
    group = np.unique(first, return_inverse=True)[1]
    alive = np.arange(r.steps)
    for n in range(max_suffix):
        if not len(alive):
            return
        if n == 0:  # the first refinement is by o_t (a_t is in the group already)
            code = 1 + r.obs[r.obs_position(alive)].astype(np.int64)
        else:
            code = np.zeros(len(alive), np.int64)
            older = t[alive] > n
            s = alive[older]
            code[older] = 1 + r.obs[r.obs_position(s, n)].astype(np.int64) * r.num_actions
            code[older] += r.actions[s - n]
        keys, sub, count = np.unique(group * codes + code, return_inverse=True,
                                     return_counts=True)
        big = count >= min_count
        parent_of = keys // codes
        siblings = np.unique(parent_of[big], return_inverse=True, return_counts=True)
        tested_child = np.zeros(len(keys), bool)
        tested_child[big] = siblings[2][siblings[1]] >= 2
        tested = tested_child[sub]
        if tested.any():
            c_ids, example, child = np.unique(sub[tested], return_index=True,
                                              return_inverse=True)
            parent = np.unique(parent_of[c_ids], return_inverse=True)[1]
            yield _Level(n, alive[tested], child, parent, count[c_ids], alive[tested][example])
        keep = big[sub] & (code != 0)
        alive, group = alive[keep], sub[keep]


def _reduce(values: np.ndarray, groups: np.ndarray, op: Any) -> np.ndarray:
    """``op.reduceat`` of ``values`` over the runs of equal, sorted ``groups``."""
    return op.reduceat(values, np.flatnonzero(np.r_[True, groups[1:] != groups[:-1]]))


def _reward_split(level: _Level, r: Rollouts, span: float, log_term: float
                  ) -> tuple[float, int, int, int, np.ndarray, np.ndarray] | None:
    """The parent whose reward subgroups are furthest apart, if any is split: ``(margin,
    parent, child i, child j, means, widths)``."""
    mean = np.bincount(level.child, r.rewards[level.steps]) / level.count
    w = span * np.sqrt(log_term / (2 * level.count))
    lower = _reduce(mean - w, level.parent, np.maximum)
    upper = _reduce(mean + w, level.parent, np.minimum)
    p = int(np.argmax(lower - upper))
    if lower[p] <= upper[p]:
        return None
    kids = np.flatnonzero(level.parent == p)
    i, j = kids[np.argmax((mean - w)[kids])], kids[np.argmin((mean + w)[kids])]
    return float(lower[p] - upper[p]), p, int(i), int(j), mean, w


def _next_obs(level: _Level, r: Rollouts) -> np.ndarray:
    return r.obs[r.obs_position(level.steps, -1)].astype(np.int64)


def _transition_intervals(level: _Level, r: Rollouts) -> int:
    """One interval per subgroup and observation value seen after its parent."""
    pairs = np.unique(level.parent[level.child] * r.num_values + _next_obs(level, r))
    values_per_parent = np.bincount(pairs // r.num_values)
    return int(values_per_parent[level.parent].sum())


def _transition_split(level: _Level, r: Rollouts, log_term: float
                      ) -> tuple[float, int, int, int, int, float, float, np.ndarray] | None:
    """The (parent, value) whose subgroups' frequencies of ``o_{t+1} = value`` are furthest
    apart, if any is split: ``(margin, parent, value, child i, child j, f_i, f_j, widths)``.

    A subgroup that never saw the value has frequency 0 and upper end ``w``; the smallest
    such ``w`` is that of the largest subgroup not seeing it, found as the first rank (by
    count, within the parent) missing from the ranks of the subgroups that saw it."""
    V = r.num_values
    w = np.sqrt(log_term / (2 * level.count))
    pair, seen = np.unique(level.child * V + _next_obs(level, r), return_counts=True)
    child, value = pair // V, pair % V
    f = seen / level.count[child]
    order = np.lexsort((-level.count, level.parent))  # children by parent, largest first
    first_of_parent = np.searchsorted(level.parent[order], np.arange(level.parent.max() + 1))
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order)) - first_of_parent[level.parent[order]]
    gkey = level.parent[child] * V + value
    by = np.lexsort((rank[child], gkey))
    child, value, f, gkey = child[by], value[by], f[by], gkey[by]
    starts = np.flatnonzero(np.r_[True, gkey[1:] != gkey[:-1]])
    size = np.diff(np.r_[starts, len(gkey)])
    pos = np.arange(len(gkey)) - np.repeat(starts, size)
    mex = np.minimum.reduceat(np.where(rank[child] != pos, pos, np.repeat(size, size)), starts)
    parent = level.parent[child[starts]]
    n_children = np.bincount(level.parent)[parent]
    unseen = np.where(mex < n_children,
                      w[order[np.minimum(first_of_parent[parent] + mex, len(order) - 1)]],
                      np.inf)
    lower = np.maximum.reduceat(f - w[child], starts)
    upper = np.minimum(np.minimum.reduceat(f + w[child], starts), unseen)
    g = int(np.argmax(lower - upper))
    if lower[g] <= upper[g]:
        return None
    rows = slice(starts[g], starts[g] + size[g])
    i = int(child[rows][np.argmax(f[rows] - w[child[rows]])])
    if unseen[g] < np.min(f[rows] + w[child[rows]]):
        j, f_j = int(order[first_of_parent[parent[g]] + mex[g]]), 0.0
    else:
        k = int(np.argmin(f[rows] + w[child[rows]]))
        j, f_j = int(child[rows][k]), float(f[rows][k])
    f_i = float(f[rows][child[rows] == i][0])
    return (float(lower[g] - upper[g]), int(parent[g]), int(value[starts[g]]), i, j, f_i, f_j,
            w)


def _suffix_text(r: Rollouts, step: int, length: int) -> str:
    """``h_{t-length+1:t}`` of a sample, with "start:" where it is the whole history."""
    e, t = int(r.episode_of_step[step]), int(r.time_of_step[step])
    base = int(r.starts[e]) + e
    first = max(1, t - length + 1)
    parts = [] if first > 1 else ["start:"]
    for u in range(first, t + 1):
        parts.append(r.describe_obs(int(r.obs[base + u - 1])))
        if u < t:
            parts.append(f"-{int(r.actions[int(r.starts[e]) + u - 1])}->")
    return " ".join(parts)


def _witness(quantity: str, level: _Level, r: Rollouts, pool_time: bool, pair: tuple[int, int],
             means: tuple[float, float], widths: np.ndarray) -> SplitWitness:
    i, j = pair
    step = int(level.example[i])
    return SplitWitness(
        quantity, None if pool_time else int(r.time_of_step[step]), level.n,
        int(r.actions[step]),
        (_suffix_text(r, int(level.example[i]), level.n + 1),
         _suffix_text(r, int(level.example[j]), level.n + 1)),
        means, (int(level.count[i]), int(level.count[j])),
        (float(widths[i]), float(widths[j])))


OPEN_UNIT = Range(0.0, 1.0, lo_open=True, hi_open=True)


def estimate_memory_lengths(
    source: Rollouts | gym.Env | str,
    *,
    delta: float = 0.05,
    reward_range: float | None = None,
    min_count: int = 10,
    max_suffix: int | None = None,
    pool_time: bool = False,
    progress: bool = True,
    **sampling: Any,
) -> MemoryEstimate:
    """Counted lower bounds on ``m_reward`` and ``m_transit`` (module docstring).

    ``source``: :class:`~memrl_core.lengths.rollouts.Rollouts`, or an env (a
    ``gymnasium.Env`` or a registered id) to roll out with the keyword arguments of
    :func:`~memrl_core.lengths.rollouts.collect_episodes` (``episodes`` is then required;
    ``policy``, ``seed``, ``obs_key``, ``max_steps``, ``env_kwargs``; ``progress`` shows a
    bar over the episodes).
    ``delta``: the probability that any reported split is spurious. ``reward_range``: a bound
    on ``max r - min r`` (default: the observed range). ``min_count``: samples a subgroup needs
    to be tested. ``max_suffix``: the longest suffix tested (default: no limit).
    ``pool_time``: group samples without ``t`` (the time-homogeneous reading).
    """
    check_number("delta", delta, OPEN_UNIT, integer=False)
    if reward_range is not None:
        check_number("reward_range", reward_range, Range(0.0, lo_open=True), integer=False)
    min_count = check_int("min_count", min_count, 2, MAX_COUNT)
    max_suffix = MAX_HORIZON if max_suffix is None else check_int("max_suffix", max_suffix, 1,
                                                                   MAX_HORIZON)
    pool_time = check_flag("pool_time", pool_time)
    check_flag("progress", progress)
    r = rollouts_of(source, sampling, progress, discrete=True)
    if r.looks_continuous():
        raise ValueError(continuous_error(r.num_values, len(r.obs)))
    observed = float(r.rewards.max() - r.rewards.min())
    if reward_range is not None and observed > reward_range:
        raise ValueError(f"reward_range={reward_range} does not cover the observed rewards "
                         f"(from {r.rewards.min():g} to {r.rewards.max():g})")
    span = observed if reward_range is None else float(reward_range)
    max_suffix = min(max_suffix, int(r.lengths.max()))
    # first pass: the number of intervals of each kind (the union bound), and what is tested
    counted = {lv.n + 1: (len(lv.count), _transition_intervals(lv, r), len(lv.steps))
               for lv in _levels(r, pool_time, min_count, max_suffix)}
    reward_log = math.log(4 * max(1, sum(c[0] for c in counted.values())) / delta)
    transit_log = math.log(4 * max(1, sum(c[1] for c in counted.values())) / delta)
    found: dict[str, tuple[int, SplitWitness]] = {}
    for level in _levels(r, pool_time, min_count, max_suffix):
        if span > 0 and (split := _reward_split(level, r, span, reward_log)) is not None:
            _, _, i, j, mean, w = split
            found["reward"] = (level.n + 1, _witness(
                "E[r_t]", level, r, pool_time, (i, j), (float(mean[i]), float(mean[j])), w))
        if (moved := _transition_split(level, r, transit_log)) is not None:
            _, _, value, i, j, f_i, f_j, w = moved
            found["transit"] = (level.n + 1, _witness(
                f"P(o_{{t+1}} = {r.describe_obs(value)})", level, r, pool_time, (i, j),
                (f_i, f_j), w))
    longest = max(counted, default=0)
    none: tuple[int, SplitWitness | None] = (0, None)
    (reward_m, reward_w), (transit_m, transit_w) = (found.get(k, none)
                                                    for k in ("reward", "transit"))
    return MemoryEstimate(
        reward_m, transit_m, delta, r.episodes, r.steps, longest,
        tuple(counted.get(n, (0, 0, 0))[2] for n in range(1, longest + 1)), pool_time,
        reward_w, transit_w)
