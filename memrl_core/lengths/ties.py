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


def equivalent_actions(model: TabularPOMDP, t: int, belief: np.ndarray, actions) -> list[int]:
    """One representative per class of ``actions`` that are indistinguishable from belief
    ``b_t``: equal expected reward (within ``TOL``) and, for ``t < T``, the same successors
    with the same probabilities (to 12 digits) from every state of its support."""
    return equivalent_on(model, t, np.flatnonzero(belief > TOL).tolist(), actions)


def equivalent_on(model: TabularPOMDP, t: int, support: list[int], actions) -> list[int]:
    """:func:`equivalent_actions` for a belief given by its support (the states of
    probability above ``TOL``)."""
    actions = [int(a) for a in actions]
    if len(actions) < 2:
        return actions
    rewards = model.reward_table[t - 1]
    rows = model.successor_signatures
    reps: list[int] = []
    for a in actions:
        same = False
        for r in reps:
            rew = all(abs(rewards[s, a] - rewards[s, r]) <= TOL + 1e-5 * abs(rewards[s, r])
                      for s in support)
            trans = t == model.horizon or all(rows[s][a] == rows[s][r] for s in support)
            if rew and trans:
                same = True
                break
        if not same:
            reps.append(a)
    return reps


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
