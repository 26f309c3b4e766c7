"""Reward and transition memory lengths of a black-box environment, by prediction (Ni et al.
2023, Defs. 1.A and 1.B): for what counting cannot reach (continuous observations, many
observation values, long suffixes that no two histories share exactly).

Def. 1.A asks for the smallest ``n`` such that ``E[r_t | h_{1:t}, a_t]`` is a function of
``(t, h_{t-n+1:t}, a_t)``; Def. 1.B the same for the law of ``o_{t+1}``. Here, for each window
``k`` of a ladder, one predictor of ``r_t`` and one of ``o_{t+1}`` are fitted from ``t``, the
last ``k`` observations ``o_{t-k+1} .. o_t`` and the ``k`` actions ``a_{t-k+1} .. a_t`` (the
suffix ``h_{t-k+1:t}`` and ``a_t``; ``k = 0`` is ``t`` and ``a_t`` alone; ``t`` enters as the
group of steps it is compared in, one-hot, and as ``t / T``). Every predictor is
the same model class (:func:`_mlp`, trained for the same number of steps) on the same training
episodes, and is scored on the same held-out episodes: squared error for the reward (the
conditional mean minimises it), cross-entropy of ``o_{t+1}`` when observations are few
(one-hot), squared error of the standardised ``o_{t+1}`` when they are vectors (which sees only
the conditional mean of the law: a lower bound on what the law depends on).

The **reference** is the longest window of the ladder: the whole history when it is at least
the longest episode. Defs. 1.A and 1.B hold at every step ``t``, so the losses are compared at
every ``t`` apart (in at most ``time_groups`` groups of neighbouring steps when episodes are
longer): a dependence that matters only at the last step of an episode is one step in many in
an average over all steps, but not in the average at that step. The estimate is the smallest
``k`` whose held-out loss **matches** the reference's at every group: the lower end of the
bootstrap confidence interval (over held-out episodes, paired, Bonferroni-corrected over the
groups) of ``loss(k) - loss(reference)`` is at most ``tolerance`` in each. Targets are
standardised (the reward and each coordinate of a vector observation to variance 1), so the
default ``tolerance = 0.01`` reads "within one per cent of the target's variance" for squared
errors and "within 0.01 nats" for cross-entropies: the imprecision of a fit (two fits of the
same window differ by about 0.001 here), not a missing dependence.

**It is an estimate, not a bound.** A dependence the model class does not learn in its
training steps makes the estimate too short, and so does one that matters on histories too
rare to move the average loss at their step by ``tolerance`` (counting sees those); a window that
helps only through fitting noise is caught by the held-out episodes but not always. The
lengths are over the histories the behaviour visits, as for counting
(:mod:`memrl_core.lengths.rollouts`). ``pool_time=True`` leaves ``t`` out of the inputs: the
time-homogeneous reading of :mod:`memrl_core.lengths.estimate`.

**Cost.** The training steps are fixed, so the time grows slowly with the samples. The inputs
of the longest window ``K`` are built once, as float32 rows of about ``K (|O| + |A|) + 17``
columns (``t``'s group and ``t / T``); a shorter window's inputs are a prefix of those
columns and the same columns of ``t``, so the MLPs of all windows train together as one
stacked model (:class:`_StackedMLPs`), each reading its own columns, each fit the one it
would be alone. ``benchmarks/bench_estimators.py --predictive`` measures both: 10^4
episodes of 100 steps (10^6 samples, windows up to 4) took 20 s and a peak of 0.8 GiB
resident (torch included) on one core of a busy 2-core machine.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from memrl_core.checks import (
    MAX_COUNT,
    MAX_HORIZON,
    MAX_SEED,
    MAX_WIDTH,
    Range,
    check_int,
    check_number,
)
from memrl_core.lengths.estimate import OPEN_UNIT
from memrl_core.lengths.model import check_flag
from memrl_core.lengths.rollouts import Rollouts, rollouts_of
from memrl_core.page import wrap

ONE_HOT_VALUES = 64
"""Observations with at most this many distinct values are one-hot inputs (and ``o_{t+1}`` a
class); more are standardised vectors."""

MIN_GROUP_EPISODES = 10
"""A group of steps is compared apart only where this many held-out episodes reach it."""

EVAL_ROWS = 2**16
"""The held-out losses are computed this many rows at a time."""

DEFAULT_LONGEST = 10
"""The default ladder is ``k = 0 .. min(longest episode, DEFAULT_LONGEST)``."""


@dataclass(frozen=True)
class Ladder:
    """Held-out losses of one quantity for every window ``ks[i]``: ``loss[i]`` per step over
    all steps; ``ci[i]`` the bootstrap interval of ``loss[i] - loss[reference]`` at the group
    of steps where its lower end is highest, the steps ``t`` of ``worst[i]`` (first, last);
    ``matches[i]`` whether that lower end (the highest) is within the tolerance."""

    quantity: str
    ks: tuple[int, ...]
    loss: np.ndarray
    ci: np.ndarray
    worst: tuple[tuple[int, int], ...]
    matches: np.ndarray

    @property
    def estimate(self) -> int:
        return int(self.ks[int(np.argmax(self.matches))])

    def text(self) -> str:
        lines = [f"{self.quantity}: held-out loss per step; excess over k = {self.ks[-1]} "
                 f"at the worst t"]
        for k, loss, (lo, hi), (first, last), ok in zip(
                self.ks, self.loss, self.ci, self.worst, self.matches, strict=True):
            steps = f"t = {first}" if first == last else f"t = {first}..{last}"
            lines.append(f"  k = {k:2d}: {loss:.4f}   [{lo:+.4f}, {hi:+.4f}] at "
                         f"{steps}{'  matches' if ok else ''}")
        return "\n".join(lines)


@dataclass(frozen=True)
class PredictiveEstimate:
    """Estimated ``m_reward`` and ``m_transit`` with the ladders behind them."""

    reward: Ladder | None
    """``None`` where every observed reward is the same (then ``m_reward`` is 0)."""
    transition: Ladder
    confidence: float
    tolerance: float
    covers_history: bool
    """Whether the reference window holds the whole history of every step."""
    episodes: int
    test_episodes: int
    samples: int
    pool_time: bool

    @property
    def reward_memory(self) -> int:
        return 0 if self.reward is None else self.reward.estimate

    @property
    def transition_memory(self) -> int:
        return self.transition.estimate

    @property
    def memory(self) -> int:
        return max(self.reward_memory, self.transition_memory)

    @property
    def summary(self) -> str:
        reference = ("the whole history" if self.covers_history
                     else f"the last {self.transition.ks[-1]} steps")
        pooled = ", pooled over t" if self.pool_time else ""
        return (f"estimated m_reward = {self.reward_memory}, m_transit = "
                f"{self.transition_memory} on the visited histories{pooled}: the shortest "
                f"windows predicting within {self.tolerance:g} of {reference} at every t "
                f"(a {self.confidence:.0%} bootstrap interval over {self.test_episodes} "
                f"held-out episodes) "
                f"({self.episodes} episodes, {self.samples} samples; an estimate, not a bound)")

    def __str__(self) -> str:
        ladders = [x.text() for x in (self.reward, self.transition) if x is not None]
        return "\n".join([wrap(self.summary), *ladders])


def _mlp(inputs: int, hidden: int, outputs: int) -> nn.Sequential:
    """The one model class of every window: two hidden ReLU layers."""
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                         nn.ReLU(), nn.Linear(hidden, outputs))


def _tables(r: Rollouts) -> tuple[torch.Tensor, bool]:
    """Input features of every observation id (and a last all-zero row for "before the
    start"), with a presence flag; and whether they are one-hot."""
    one_hot = r.num_values <= ONE_HOT_VALUES
    if one_hot:
        feats = np.eye(r.num_values)
    else:
        seen = r.values[r.obs]
        scale = seen.std(axis=0)
        feats = (r.values - seen.mean(axis=0)) / np.where(scale > 0, scale, 1.0)
    table = np.zeros((r.num_values + 1, feats.shape[1] + 1))
    table[:-1, :-1], table[:-1, -1] = feats, 1.0
    return torch.tensor(table, dtype=torch.float32), one_hot


def _window_inputs(r: Rollouts, ladder: Sequence[int], obs_table: torch.Tensor,
                   group_of_step: np.ndarray | None) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """Inputs of every step for the longest window ``k`` of ``ladder``: ``a_t``, then
    ``o_{t-j}`` and ``a_{t-j}`` for ``j < k`` (zeros before the start), and unless pooled
    (``group_of_step`` None) the group of ``t``, one-hot, and ``t / T``. With them, the columns
    of each window's own inputs, in their order: a prefix of these, and the columns of ``t``."""
    t = r.time_of_step
    steps = np.arange(r.steps)
    act_table = torch.cat([torch.eye(r.num_actions + 1)[:-1], torch.zeros(1, r.num_actions + 1)])
    act_table[:-1, -1] = 1.0
    parts = [act_table[torch.as_tensor(r.actions, dtype=torch.long)]]
    obs = torch.as_tensor(r.obs, dtype=torch.long)
    actions = torch.as_tensor(r.actions, dtype=torch.long)
    ends = [parts[0].shape[1]]  # ends[j]: the width of window j's inputs before those of t
    for j in range(ladder[-1]):
        present = torch.as_tensor(t > j)
        o = torch.where(present, obs[torch.as_tensor(r.obs_position(steps, j))], -1)
        parts.append(obs_table[o])
        if j:
            a = torch.where(present, actions[torch.as_tensor(np.maximum(steps - j, 0))], -1)
            parts.append(act_table[a])
        ends.append(sum(p.shape[1] for p in parts))
    if group_of_step is not None:
        groups = int(group_of_step.max()) + 1
        parts.append(torch.eye(groups)[torch.as_tensor(group_of_step)])
        parts.append(torch.as_tensor(t / r.lengths.max(), dtype=torch.float32)[:, None])
    x = torch.cat(parts, dim=1)
    of_t = torch.arange(ends[-1], x.shape[1])
    return x, [torch.cat([torch.arange(ends[k]), of_t]) for k in ladder]


class _StackedMLPs(nn.Module):
    """One :func:`_mlp` per window of the ladder, trained as one. All read the inputs of the
    longest window: window ``i`` its columns ``cols[i]`` (the columns of its own inputs, in
    their order) through its own first layer, then the later layers, stacked. Each starts
    from the weights of ``models[i]`` and computes, and is trained as, that MLP."""

    def __init__(self, models: list[nn.Sequential], cols: list[torch.Tensor]) -> None:
        super().__init__()
        self.cols = cols
        self.first = nn.ModuleList([m[0] for m in models])
        self.weights = nn.ParameterList([torch.stack([m[j].weight.detach().T for m in models])
                                         for j in (2, 4)])
        self.biases = nn.ParameterList([torch.stack([m[j].bias.detach()[None] for m in models])
                                        for j in (2, 4)])

    def forward(self, x: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
        """The outputs ``[windows, batch, outputs]``, window ``i``'s on the rows ``rows[i]``
        of ``x`` (``rows``: ``[windows, batch]``)."""
        h = torch.stack([first(x[r[:, None], c]) for first, r, c in
                         zip(self.first, rows, self.cols, strict=True)])
        return self._later(h)

    def window(self, x: torch.Tensor, i: int) -> torch.Tensor:
        """Window ``i``'s outputs ``[rows, outputs]`` on every row of ``x``."""
        return self._later(self.first[i](x[:, self.cols[i]]), i)

    def _later(self, h: torch.Tensor, window: int | None = None) -> torch.Tensor:
        """The later layers: all windows' (``h``: ``[windows, batch, hidden]``), or one's."""
        for w, b in zip(self.weights, self.biases, strict=True):
            h = (torch.baddbmm(b, torch.relu(h), w) if window is None
                 else torch.addmm(b[window, 0], torch.relu(h), w[window]))
        return h


def _fit_and_score(x: torch.Tensor, cols: list[torch.Tensor], y: torch.Tensor,
                   train: torch.Tensor, classes: int, hidden: int, steps: int,
                   seeds: list[int]) -> list[torch.Tensor]:
    """Per-step held-out losses of one MLP per window (``x``: the longest window's inputs,
    ``cols``: each window's columns), fitted on the rows ``train`` (``classes > 0``:
    cross-entropy over that many classes; else squared error summed over ``y``'s columns).
    Window ``i`` is fitted as on its own under ``seeds[i]``: its initial weights, its batches
    and its Adam steps are those of a fit of its :func:`_mlp` alone."""
    threads = torch.get_num_threads()
    # one thread: these small matrices gain nothing from more, and lose much on a busy machine
    torch.set_num_threads(1)
    try:
        return _fit(x, cols, y, train, classes, hidden, steps, seeds)
    finally:
        torch.set_num_threads(threads)


def _fit(x: torch.Tensor, cols: list[torch.Tensor], y: torch.Tensor, train: torch.Tensor,
         classes: int, hidden: int, steps: int, seeds: list[int]) -> list[torch.Tensor]:
    models, generators = [], []
    with torch.random.fork_rng():
        for c, seed in zip(cols, seeds, strict=True):  # a window's draws: weights, then batches
            torch.manual_seed(seed)
            models.append(_mlp(len(c), hidden, classes or y.shape[1]))
            generators.append(torch.Generator().set_state(torch.get_rng_state()))
    model = _StackedMLPs(models, cols)
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, steps)
    rows = torch.nonzero(train).squeeze(1)
    for _ in range(steps):
        batch = rows[torch.stack([torch.randint(len(rows), (256,), generator=g)
                                  for g in generators])]
        loss = _loss(model(x, batch).flatten(0, 1), y[batch].flatten(0, 1), classes)
        optimiser.zero_grad()
        loss.view(len(seeds), -1).mean(dim=1).sum().backward()  # each window its own mean
        optimiser.step()
        schedule.step()
    with torch.no_grad():  # in parts of rows, so that no window's activations fill memory
        return [torch.cat([_loss(model.window(part, i), target, classes) for part, target
                           in zip(x.split(EVAL_ROWS), y.split(EVAL_ROWS), strict=True)])
                for i in range(len(seeds))]


def _loss(pred: torch.Tensor, y: torch.Tensor, classes: int) -> torch.Tensor:
    if classes:
        return nn.functional.cross_entropy(pred, y, reduction="none")
    return ((pred - y) ** 2).sum(dim=1)


def _time_groups(r: Rollouts, groups: int) -> np.ndarray:
    """The group of every step: ``t - 1`` itself when episodes have at most ``groups`` steps,
    else one of at most ``groups`` runs of neighbouring ``t`` holding about as many steps each
    (episodes of unequal lengths leave few steps at large ``t``)."""
    t = r.time_of_step
    if int(t.max()) <= groups:
        return t - 1
    edges = np.unique(np.quantile(t, np.arange(1, groups) / groups, method="lower"))
    return np.searchsorted(edges, t, side="left")


def _ladder(quantity: str, per_step: list[torch.Tensor], r: Rollouts, test: np.ndarray,
            group_of_step: np.ndarray, ks: Sequence[int], confidence: float,
            tolerance: float, rng: np.random.Generator, resamples: int) -> Ladder:
    """Paired bootstrap over the held-out episodes ``test`` (sorted) of each window's loss
    minus the reference's (the last window), in every group of steps."""
    held = np.isin(r.episode_of_step, test)
    position = np.searchsorted(test, r.episode_of_step[held])
    groups = int(group_of_step.max()) + 1
    cell = position * groups + group_of_step[held]
    size = len(test) * groups
    steps = np.bincount(cell, minlength=size).reshape(len(test), groups)
    sums = np.stack([np.bincount(cell, loss.numpy()[held], minlength=size)
                     .reshape(len(test), groups) for loss in per_step])
    loss = sums.sum(axis=(1, 2)) / steps.sum()
    # a group is compared where enough held-out episodes reach it for a bootstrap; else all
    # steps form one group
    tested = np.flatnonzero((steps > 0).sum(axis=0) >= MIN_GROUP_EPISODES)
    if not len(tested):
        return _ladder(quantity, per_step, r, test, np.zeros_like(group_of_step), ks,
                       confidence, tolerance, rng, resamples)
    # resampling episodes with replacement = multinomial weights on the held-out episodes
    weights = rng.multinomial(len(test), np.full(len(test), 1 / len(test)), size=resamples)
    counts = weights @ steps[:, tested]
    diff = np.einsum("be,weg->wbg", weights, sums[:, :, tested] - sums[-1][:, tested])
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = np.where(counts > 0, diff / counts, np.nan)
    alpha = (1.0 - confidence) / len(tested)  # Bonferroni over the groups
    lo, hi = np.nanquantile(boot, [alpha / 2, 1 - alpha / 2], axis=1)
    worst = np.argmax(lo, axis=1)
    rows = np.arange(len(ks))
    ci = np.stack([lo[rows, worst], hi[rows, worst]], axis=1)
    steps_of = [r.time_of_step[group_of_step == g] for g in tested]
    spans = [(int(t.min()), int(t.max())) for t in steps_of]
    return Ladder(quantity, tuple(ks), loss, ci, tuple(spans[g] for g in worst),
                  ci[:, 0] <= tolerance)


def _check_ks(ks: object) -> tuple[int, ...] | None:
    if ks is None:
        return None
    if isinstance(ks, str) or not isinstance(ks, Sequence) or not ks:
        raise TypeError(f"ks must be None or a non-empty list of window lengths, got {ks!r}")
    values = tuple(check_int(f"ks[{i}]", k, 0, MAX_HORIZON) for i, k in enumerate(ks))
    if list(values) != sorted(set(values)):
        raise ValueError(f"ks must be distinct and increasing, got {list(values)}")
    return values


def predictive_memory_lengths(
    source: Rollouts | gym.Env | str,
    *,
    ks: Sequence[int] | None = None,
    test_fraction: float = 0.3,
    confidence: float = 0.95,
    tolerance: float = 0.01,
    hidden: int = 64,
    train_steps: int = 800,
    resamples: int = 1000,
    time_groups: int = 16,
    pool_time: bool = False,
    fit_seed: int = 0,
    progress: bool = True,
    **sampling: Any,
) -> PredictiveEstimate:
    """Estimated ``m_reward`` and ``m_transit`` (module docstring).

    ``source``: :class:`~memrl_core.lengths.rollouts.Rollouts`, or an env to roll out with the
    keyword arguments of :func:`~memrl_core.lengths.rollouts.collect_episodes` (``episodes``
    is then required). ``ks``: the ladder of windows, increasing (default ``0 .. min(longest
    episode, 10)``; the last is the reference). ``test_fraction``: the held-out share of the
    episodes. ``confidence``, ``resamples``: the bootstrap interval. ``tolerance``: how much
    worse than the reference (per step, standardised) still matches. ``hidden``,
    ``train_steps``: the MLP's width and its Adam steps (batches of 256). ``time_groups``: the
    most groups of steps whose losses are compared apart (module docstring). ``fit_seed``: the
    seed of the fits and of the held-out split. ``progress``: bars over the rollouts and
    the fits.
    """
    ladder = _check_ks(ks)
    for name, value, allowed in (("test_fraction", test_fraction, OPEN_UNIT),
                                 ("confidence", confidence, OPEN_UNIT),
                                 ("tolerance", tolerance, Range(0.0))):
        check_number(name, value, allowed, integer=False)
    hidden = check_int("hidden", hidden, 1, MAX_WIDTH)
    train_steps = check_int("train_steps", train_steps, 1, MAX_COUNT)
    resamples = check_int("resamples", resamples, 100, MAX_COUNT)
    time_groups = check_int("time_groups", time_groups, 1, MAX_HORIZON)
    fit_seed = check_int("fit_seed", fit_seed, 0, MAX_SEED)
    pool_time = check_flag("pool_time", pool_time)
    check_flag("progress", progress)
    r = rollouts_of(source, sampling, progress, discrete=False)
    if r.episodes < 4:
        raise ValueError(f"need at least 4 episodes (training and held-out), got {r.episodes}")
    longest = int(r.lengths.max())
    ladder = ladder or tuple(range(min(longest, DEFAULT_LONGEST) + 1))
    rng = np.random.default_rng(fit_seed)
    test = np.sort(rng.permutation(r.episodes)[:max(2, round(test_fraction * r.episodes))])
    train = torch.as_tensor(~np.isin(r.episode_of_step, test))
    obs_table, one_hot = _tables(r)
    following = torch.as_tensor(r.obs[r.obs_position(np.arange(r.steps), -1)], dtype=torch.long)
    targets: dict[str, tuple[torch.Tensor, int]] = {
        "o_{t+1}": (following, r.num_values) if one_hot else (obs_table[following, :-1], 0)}
    rewards = torch.as_tensor(r.rewards, dtype=torch.float32)[:, None]
    if rewards.std() > 0:
        targets["r_t"] = ((rewards - rewards.mean()) / rewards.std(), 0)
    losses: dict[str, list[torch.Tensor]] = {}
    group_of_step = _time_groups(r, time_groups)
    groups = None if pool_time else group_of_step
    x, cols = _window_inputs(r, ladder, obs_table, groups)
    bar = tqdm(total=len(ladder) * len(targets), disable=not progress, unit="fit",
               desc="fits")
    for j, (name, (y, classes)) in enumerate(targets.items()):
        seeds = [fit_seed + 2 * i + j for i in range(len(ladder))]
        losses[name] = _fit_and_score(x, cols, y, train, classes, hidden, train_steps, seeds)
        bar.update(len(ladder))
    bar.close()
    ladders = {name: _ladder(name, per_step, r, test, group_of_step, ladder, confidence,
                             tolerance, rng, resamples) for name, per_step in losses.items()}
    return PredictiveEstimate(ladders.get("r_t"), ladders["o_{t+1}"], confidence, tolerance,
                              ladder[-1] >= longest, r.episodes, len(test), r.steps, pool_time)
