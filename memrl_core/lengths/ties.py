"""When two numbers count as equal, and the ties between actions that follow, for both
calculators (:mod:`memrl_core.lengths.exact` and :mod:`memrl_core.lengths.scalable`).

* the tolerances: ``TOL`` for "strictly better" and for probabilities that count as zero,
  ``VALUE_TOL`` for two rewards, laws or values that count as equal;
* :func:`same_values` and :func:`differing_action` compare rows of values;
* :func:`greedy_sets`: the greedy actions ``A*`` of each row of ``Q``;
* :func:`belief_key` (or :func:`sparse_belief_key`), :func:`equivalent_actions` and
  :func:`tie_breaks` (with :func:`tie_count`) enumerate the
  deterministic optimal policies: one per way of breaking the ties of ``A*`` by ``(t, b_t)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence

import numpy as np

from memrl_core.lengths.model import TabularPOMDP

TOL = 1e-9  # a strict "better" must exceed this; greedy sets allow it
VALUE_TOL = 1e-7  # two histories' rewards, laws or values closer than this are equal


def same_values(u: np.ndarray, v: np.ndarray) -> bool:
    """Equal within ``VALUE_TOL`` entry by entry (absolute, so both methods agree)."""
    return bool(np.all(np.abs(np.asarray(u, dtype=float) - np.asarray(v, dtype=float))
                       <= VALUE_TOL))


def differing_action(u: np.ndarray, v: np.ndarray) -> int:
    """The first action ``a`` whose rows ``u[a]`` and ``v[a]`` differ."""
    return next(a for a in range(u.shape[0]) if not same_values(u[a], v[a]))


def greedy_sets(Q: np.ndarray) -> np.ndarray:
    """Boolean ``(N, A)``: ``A*_t = argmax_a Q(h, a)`` with tolerance."""
    return Q >= Q.max(axis=1, keepdims=True) - TOL


def belief_key(t: int, belief: np.ndarray) -> tuple:
    """Hashable ``(t, b_t)`` with the belief rounded, to merge histories with equal beliefs."""
    return (t, tuple(np.round(belief, 9).tolist()))


def sparse_belief_key(t: int, belief: dict[int, float]) -> tuple:
    """A key equal for two beliefs exactly when their :func:`belief_key` is: ``(t, the states
    and probabilities rounded to 9 digits that do not round to 0)``."""
    rounded = ((s, round(p, 9)) for s, p in sorted(belief.items()))
    return (t, tuple((s, p) for s, p in rounded if p != 0))


def equivalent_actions(model: TabularPOMDP, steps: np.ndarray, supports: np.ndarray,
                       options: np.ndarray) -> np.ndarray:
    """One representative per class of indistinguishable actions, at many points at once.

    Point ``i`` is a belief at step ``steps[i]`` whose support (the states of probability
    above ``TOL``) is ``supports[i]``, padded with -1 (shape ``(P, W)``), with the candidate
    actions ``options[i]`` (boolean, shape ``(P, A)``). Two actions are indistinguishable
    there when they have the same expected reward (within ``TOL``, and ``1e-5`` relatively)
    and, for ``t < T``, the same successors with the same probabilities (to 12 digits,
    :attr:`~memrl_core.lengths.model.TabularPOMDP.same_successors`) from every state of the
    support. Scanning the actions in order, each is kept unless it is indistinguishable from
    one kept before; returns the kept ones, boolean ``(P, A)``."""
    steps = np.asarray(steps, dtype=np.int64)
    supports = np.asarray(supports, dtype=np.int64).reshape(len(steps), -1)
    options = np.asarray(options, dtype=bool)
    states = np.maximum(supports, 0)
    outside = supports < 0
    rewards = model.reward_table[(steps - 1)[:, None], states]  # (P, W, A)
    last = (steps == model.horizon)[:, None]
    keep = np.zeros_like(options)
    for a in range(options.shape[1]):
        kept = options[:, a].copy()
        for r in range(a):
            rew = (np.abs(rewards[..., a] - rewards[..., r])
                   <= TOL + 1e-5 * np.abs(rewards[..., r]))
            alike = ((rew & (last | model.same_successors[states, a, r])) | outside).all(axis=1)
            kept &= ~(keep[:, r] & alike)
        keep[:, a] = kept
    return keep


def tie_count(sizes: Sequence[int], cap: int) -> int:
    """The number of tie-breaks, ``prod(sizes)``, or ``cap + 1`` once it exceeds ``cap``
    (the product of a large graph's choices is a number with millions of digits)."""
    total = 1
    for size in sizes:
        total *= int(size)
        if total > cap:
            return cap + 1
    return total


def tie_breaks(sizes: Sequence[int], total: int, max_policies: int, seed: int,
               ) -> Iterator[np.ndarray]:
    """Choices at tie points with ``sizes[k]`` options each, as the index chosen at each
    point: all ``total`` combinations if at most ``max_policies``, else the lowest-index one
    followed by random ones drawn with ``seed``."""
    sizes = np.asarray(sizes, dtype=np.int64)
    if total <= max_policies:
        for combo in itertools.product(*(range(int(s)) for s in sizes)):
            yield np.array(combo, dtype=np.int64)
        return
    yield np.zeros(len(sizes), dtype=np.int64)
    rng = np.random.default_rng(seed)
    for _ in range(max_policies - 1):
        yield (rng.random(len(sizes)) * sizes).astype(np.int64)
