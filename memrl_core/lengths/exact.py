"""Memory and credit-assignment lengths by brute force over histories (Ni et al. 2023, Sec. 2).

Every feasible history ``h_{1:t}`` (positive probability under some policy, i.e. under the
uniform policy) is enumerated into a tree; each node holds ``P(s_t | h_{1:t})``, the expected
reward ``E[r_t | h_{1:t}, a_t]`` and the next-observation law ``P(o_{t+1} | h_{1:t}, a_t)``.
The definitions are then applied literally:

* Def. 1.A (reward memory ``m_reward``), Def. 1.B (transition memory ``m_transit``), Def. 1.C
  (policy memory ``l_mem(pi)``) and Def. 1.D (value memory ``l_value(pi)``) are "the smallest
  ``n`` such that the quantity is a function of the length-``n`` suffix ``h_{t-n+1:t}``".
  Conditioning on a suffix does not depend on which earlier history produced it exactly when all
  histories sharing the suffix give the same value, so the length is the smallest ``n`` for
  which no two histories with equal suffixes disagree. The witness of ``length = n`` is such a
  disagreeing pair for ``n - 1``.
* Def. 2.A, Eq. (2): ``c(h_{1:t}; pi)`` is the smallest ``n`` at which a greedy action's ``n``-step
  reward sum ``G^pi_n`` beats every non-greedy one; Def. 2.B: ``c(pi)`` is its maximum over
  histories ``pi`` visits and ``c^M`` the minimum of ``c(pi*)`` over optimal policies.

Where the text leaves a reading open, a keyword chooses it (defaults in brackets):
``same_time`` [True] compares only histories of the same step ``t``; ``histories``
[``"feasible"``] measures policy and value memory over all feasible histories (a policy's own
off-path actions can carry information) or only over ``"visited"`` ones;
``include_final_observation`` [True] lets the transition memory count ``o_{T+1}``. The defaults
give the paper's T-Maze values (Sec. 3.2).

Cost: the tree has up to ``sum_t (A * Ob)^(t - 1)`` nodes; past ``max_histories`` a
:class:`ModelTooLargeError` points to :mod:`memrl_core.lengths.scalable`.

The result objects live in :mod:`memrl_core.lengths.results`, the tolerances and the tie-breaks
between optimal actions, which the scalable method shares, in :mod:`memrl_core.lengths.ties`.
"""

from __future__ import annotations

import dataclasses
import itertools
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from memrl_core.checks import check_int
from memrl_core.lengths.model import (
    History,
    ModelTooLargeError,
    TabularPOMDP,
    boat_model,
    check_flag,
    check_model,
    suffix,
)
from memrl_core.lengths.results import (
    CreditResult,
    CreditWitness,
    LengthReport,
    MemoryBounds,
    MemoryResult,
    MemoryWitness,
    Policy,
)
from memrl_core.lengths.scalable import analyze_scalable
from memrl_core.lengths.ties import (
    TOL,
    belief_key,
    differing_action,
    equivalent_actions,
    greedy_sets,
    same_values,
    tie_breaks,
)

HISTORY_SETS = ("feasible", "visited")
MAX_HISTORIES = 200_000
AUTO_HISTORIES = 20_000  # analyze(method="auto") uses brute force up to this many histories


# --------------------------------------------------------------------------- history tree
@dataclass(frozen=True, eq=False)
class HistoryTree:
    """All feasible histories, level by level (``levels[t - 1]`` are the node ids at step t)."""

    model: TabularPOMDP
    histories: list[History]
    times: np.ndarray  # (N,)
    beliefs: np.ndarray  # (N, S): P(s_t | h_{1:t})
    rewards: np.ndarray  # (N, A): E[r_t | h_{1:t}, a_t]
    obs_probs: np.ndarray  # (N, A, Ob): P(o_{t+1} | h_{1:t}, a_t)
    children: np.ndarray  # (N, A, Ob): node id of (h, a, o) or -1
    levels: list[np.ndarray]
    roots_prob: np.ndarray  # (len(levels[0]),): P(o_1) of each root

    @property
    def index(self) -> dict[History, int]:
        return {h: i for i, h in enumerate(self.histories)}


def _too_large(model: TabularPOMDP, limit: int) -> ModelTooLargeError:
    return ModelTooLargeError(
        f"brute force (memrl_core.lengths.exact) would enumerate more than max_histories="
        f"{limit} feasible histories (S={model.num_states}, A={model.num_actions}, "
        f"Ob={model.num_obs}, T={model.horizon}); use memrl_core.lengths.scalable, which merges "
        f"histories with equal beliefs (or analyze(model, method='scalable'))"
    )


_TREES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def history_tree(model: TabularPOMDP, max_histories: int = MAX_HISTORIES) -> HistoryTree:
    """The feasible histories of ``model``, enumerated once per model (raises past
    ``max_histories``)."""
    tree = _TREES.get(check_model(model))
    if tree is None:
        tree = _TREES[model] = _enumerate(model, max_histories)
    return tree


def _enumerate(model: TabularPOMDP, max_histories: int) -> HistoryTree:
    S, A, Ob, T = model.num_states, model.num_actions, model.num_obs, model.horizon
    histories: list[History] = []
    beliefs: list[np.ndarray] = []
    times: list[int] = []
    p1 = model.b0 @ model.O
    level = []
    for o in np.flatnonzero(p1 > TOL):
        b = model.b0 * model.O[:, o]
        histories.append((int(o),))
        beliefs.append(b / b.sum())
        times.append(1)
        level.append(len(histories) - 1)
    levels = [np.array(level)]
    roots_prob = p1[p1 > TOL]
    # Predicted law of s_{t+1} given (h, a), then o_{t+1}; children for t < T only.
    child_rows: dict[int, np.ndarray] = {}
    obs_rows: dict[int, np.ndarray] = {}
    for t in range(1, T + 1):
        nxt = []
        for i in levels[-1]:
            pred = beliefs[i] @ model.P.transpose(1, 0, 2)  # (A, S)
            po = pred @ model.O  # (A, Ob)
            obs_rows[i] = po
            kids = np.full((A, Ob), -1, dtype=np.int64)
            if t < T:
                for a in range(A):
                    for o in np.flatnonzero(po[a] > TOL):
                        b = pred[a] * model.O[:, o]
                        histories.append((*histories[i], a, int(o)))
                        beliefs.append(b / b.sum())
                        times.append(t + 1)
                        kids[a, o] = len(histories) - 1
                        nxt.append(kids[a, o])
                        if len(histories) > max_histories:
                            raise _too_large(model, max_histories)
            child_rows[i] = kids
        if t < T:
            levels.append(np.array(nxt, dtype=np.int64))
    N = len(histories)
    B = np.array(beliefs).reshape(N, S)
    tt = np.array(times)
    rewards = np.einsum("ns,nsa->na", B, model.reward_table[tt - 1])
    obs_probs = np.stack([obs_rows[i] for i in range(N)])
    children = np.stack([child_rows[i] for i in range(N)])
    return HistoryTree(model, histories, tt, B, rewards, obs_probs, children, levels, roots_prob)


# --------------------------------------------------------------------------- suffix tests
def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


def _suffix_memory(
    tree: HistoryTree,
    nodes: np.ndarray,
    values: np.ndarray,
    quantity: str,
    same_time: bool,
    per_action: bool,
) -> MemoryResult:
    """Smallest ``n`` such that ``values`` agree on all ``nodes`` sharing the length-``n``
    suffix (and the step ``t`` when ``same_time``); the witness is a pair for ``n - 1``."""
    witness = None
    for n in range(tree.model.horizon + 1):
        first: dict[tuple, int] = {}
        clash = None
        for k, i in enumerate(nodes):
            h = tree.histories[i]
            key = (int(tree.times[i]), suffix(h, n)) if same_time else (suffix(h, n),)
            j = first.setdefault(key, k)
            if j != k and not same_values(values[j], values[k]):
                clash = (j, k)
                break
        if clash is None:
            return MemoryResult(n, quantity, witness)
        j, k = clash
        action = differing_action(values[j], values[k]) if per_action else None
        shown = (values[j][action], values[k][action]) if action is not None else (
            values[j], values[k])
        witness = MemoryWitness(quantity, n, (tree.histories[nodes[j]], tree.histories[nodes[k]]),
                                shown, action, tree.model)
    raise AssertionError("full histories are distinct, so n = T always succeeds")


def reward_memory_length(
    model: TabularPOMDP, *, same_time: bool = True, max_histories: int = MAX_HISTORIES
) -> MemoryResult:
    """Def. 1.A: the smallest ``n`` with ``E[r_t | h_{1:t}, a_t] = E[r_t | h_{t-n+1:t}, a_t]``."""
    check_flag("same_time", same_time)
    tree = history_tree(model, max_histories)
    nodes = np.arange(len(tree.histories))
    return _suffix_memory(tree, nodes, tree.rewards, "expected reward", same_time, True)


def transition_memory_length(
    model: TabularPOMDP,
    *,
    same_time: bool = True,
    include_final_observation: bool = True,
    max_histories: int = MAX_HISTORIES,
) -> MemoryResult:
    """Def. 1.B: the smallest ``n`` with ``o_{t+1}`` independent of ``h_{1:t}`` given
    ``h_{t-n+1:t}, a_t``; ``include_final_observation`` decides whether ``t = T`` (the
    observation ``o_{T+1}`` after the last action) counts."""
    check_flag("same_time", same_time)
    check_flag("include_final_observation", include_final_observation)
    tree = history_tree(model, max_histories)
    nodes = np.arange(len(tree.histories))
    if not include_final_observation:
        nodes = nodes[tree.times < model.horizon]
    return _suffix_memory(tree, nodes, tree.obs_probs[nodes], "next-observation law",
                          same_time, True)


def memory_length(model: TabularPOMDP, **kwargs: object) -> MemoryResult:
    """``m^M = max(m_reward, m_transit)`` (Thm. 1); keywords go to the two functions that
    take them."""
    reward = reward_memory_length(
        model, **{k: v for k, v in kwargs.items() if k != "include_final_observation"})
    transition = transition_memory_length(model, **kwargs)
    return max(reward, transition, key=lambda r: r.length)


# --------------------------------------------------------------------------- policies
def _policy_table(tree: HistoryTree, policy: Policy) -> np.ndarray:
    A = tree.model.num_actions
    if isinstance(policy, TabularPolicy):  # already checked rows of a known table
        return np.array([policy(h) for h in tree.histories]).reshape(-1, A)
    table = np.empty((len(tree.histories), A))
    for i, h in enumerate(tree.histories):
        p = np.asarray(policy(h), dtype=np.float64)
        if p.shape != (A,) or np.any(p < -TOL) or abs(p.sum() - 1) > 1e-6:
            raise ValueError(
                f"policy(h) must return {A} action probabilities summing to 1, got {p} at "
                f"h = {tree.model.describe_history(h)}"
            )
        table[i] = p
    return table


def _visited(tree: HistoryTree, pi: np.ndarray) -> np.ndarray:
    """Boolean mask of histories of positive probability under ``pi`` (the support of d_pi)."""
    seen = np.zeros(len(tree.histories), dtype=bool)
    seen[tree.levels[0]] = True
    for level in tree.levels[:-1]:
        for i in level[seen[level]]:
            for a in np.flatnonzero(pi[i] > TOL):
                kids = tree.children[i, a]
                seen[kids[kids >= 0]] = True
    return seen


def _evaluate(tree: HistoryTree, pi: np.ndarray | None) -> np.ndarray:
    """``Q^pi(h, a)`` by backward induction on the tree; ``pi = None`` gives ``Q*`` (the
    Bellman optimality equation of Sec. 2)."""
    gamma = tree.model.gamma
    Q = tree.rewards.copy()
    for level in reversed(tree.levels[:-1]):
        kids = tree.children[level]  # (L, A, Ob)
        q_kids = Q[np.maximum(kids, 0)]  # (L, A, Ob, A)
        if pi is None:
            v_kids = q_kids.max(axis=-1)
        else:
            v_kids = np.einsum("laob,laob->lao", q_kids, pi[np.maximum(kids, 0)])
        v_kids = np.where(kids >= 0, v_kids, 0.0)
        Q[level] += gamma * np.einsum("lao,lao->la", tree.obs_probs[level], v_kids)
    return Q


def optimal_q_values(model: TabularPOMDP, max_histories: int = MAX_HISTORIES) -> dict:
    """``Q*(h_{1:t}, a)`` for every feasible history, as ``{history: array of A values}``."""
    tree = history_tree(model, max_histories)
    Q = _evaluate(tree, None)
    return {h: Q[i] for i, h in enumerate(tree.histories)}


def policy_memory_length(
    model: TabularPOMDP,
    policy: Policy,
    *,
    histories: str = "feasible",
    same_time: bool = True,
    max_histories: int = MAX_HISTORIES,
) -> MemoryResult:
    """Def. 1.C: the smallest ``n`` with ``a_t`` independent of ``h_{1:t}`` given
    ``h_{t-n+1:t}``, over all feasible histories or only those the policy visits."""
    _check_choice("histories", histories, HISTORY_SETS)
    check_flag("same_time", same_time)
    tree = history_tree(model, max_histories)
    pi = _policy_table(tree, policy)
    nodes = np.arange(len(tree.histories))
    if histories == "visited":
        nodes = nodes[_visited(tree, pi)]
    return _suffix_memory(tree, nodes, pi[nodes], "action distribution", same_time, False)


def value_memory_length(
    model: TabularPOMDP,
    policy: Policy,
    *,
    histories: str = "feasible",
    same_time: bool = True,
    max_histories: int = MAX_HISTORIES,
) -> MemoryResult:
    """Def. 1.D: the smallest ``n`` with ``Q^pi_n(h_{t-n+1:t}, a_t) = Q^pi(h_{1:t}, a_t)``."""
    _check_choice("histories", histories, HISTORY_SETS)
    check_flag("same_time", same_time)
    tree = history_tree(model, max_histories)
    pi = _policy_table(tree, policy)
    Q = _evaluate(tree, pi)
    nodes = np.arange(len(tree.histories))
    if histories == "visited":
        nodes = nodes[_visited(tree, pi)]
    return _suffix_memory(tree, nodes, Q[nodes], "value Q^pi", same_time, True)


@dataclass(frozen=True)
class TabularPolicy:
    """A policy given by a table ``{h_{1:t}: pi(. | h_{1:t})}`` over feasible histories."""

    table: dict[History, np.ndarray] = field(repr=False)
    name: str = "pi"

    def __call__(self, history: History) -> np.ndarray:
        try:
            return self.table[tuple(history)]
        except KeyError:
            raise KeyError(f"{self.name} is not defined at infeasible history {history}") from None


def optimal_policy_memory_length(
    model: TabularPOMDP, *, same_time: bool = True, max_histories: int = MAX_HISTORIES
) -> tuple[MemoryResult, TabularPolicy]:
    """``min l_mem(pi*)`` over optimal policies (greedy w.r.t. ``Q*`` at every feasible
    history), over feasible histories, and a deterministic policy that attains it.

    Memory ``<= n`` is possible exactly when, in every class of histories sharing the length-``n``
    suffix, the greedy sets ``A*`` have a common action (a stochastic optimal policy must put its
    mass inside each ``A*``, so it needs the same common support). The witness lists a class
    for ``n - 1`` with no common greedy action.
    """
    check_flag("same_time", same_time)
    tree = history_tree(model, max_histories)
    greedy = greedy_sets(_evaluate(tree, None))
    n, witness, members, common = _common_action_length(
        tree, greedy, np.arange(len(tree.histories)), same_time)
    table = {}
    for key, ids in members.items():
        a = int(np.argmax(common[key]))
        for i in ids:
            table[tree.histories[i]] = np.eye(model.num_actions)[a]
    result = MemoryResult(n, "greedy action set A*", witness)
    return result, TabularPolicy(table, "pi* with the shortest policy memory")


def _common_action_length(tree: HistoryTree, greedy: np.ndarray, nodes: np.ndarray,
                          same_time: bool) -> tuple[int, MemoryWitness | None, dict, dict]:
    """The smallest ``n`` such that the greedy sets of ``nodes`` sharing a length-``n``
    suffix (and ``t`` when ``same_time``) have a common action, the witness for ``n - 1``,
    and the classes at ``n`` (``key -> member ids`` and ``key -> common actions``)."""
    witness = None
    for n in range(tree.model.horizon + 1):
        common: dict[tuple, np.ndarray] = {}
        members: dict[tuple, list[int]] = {}
        for i in nodes:
            h = tree.histories[i]
            key = (int(tree.times[i]), suffix(h, n)) if same_time else (suffix(h, n),)
            common[key] = common.get(key, greedy[i]) & greedy[i]
            members.setdefault(key, []).append(int(i))
        empty = [key for key, c in common.items() if not c.any()]
        if not empty:
            return n, witness, members, common
        shown = _no_common_action(greedy, members[empty[0]])
        witness = MemoryWitness("greedy action set A*", n,
                                tuple(tree.histories[i] for i in shown),
                                tuple(greedy[i].astype(int) for i in shown), None, tree.model)
    raise AssertionError("full histories are distinct, so n = T always succeeds")


def _always_visited(tree: HistoryTree, greedy: np.ndarray) -> np.ndarray:
    """Histories that every optimal policy visits: reached from ``o_1`` only through steps
    whose greedy action is unique (whatever the observations)."""
    seen = np.zeros(len(tree.histories), dtype=bool)
    seen[tree.levels[0]] = True
    for level in tree.levels[:-1]:
        for i in level[seen[level]]:
            if greedy[i].sum() == 1:
                kids = tree.children[i, int(np.argmax(greedy[i]))]
                seen[kids[kids >= 0]] = True
    return seen


def _belief_writing_policy(tree: HistoryTree, greedy: np.ndarray) -> TabularPolicy:
    """An optimal policy that writes its belief into its choices between greedy actions:
    at a history whose belief is the ``r``-th of those of its step with its last observation,
    the ``r``-th greedy action (cyclically). Its actions then tell later steps what the
    belief was, so on its own histories it can need less memory than any tie-break that
    treats equivalent actions alike."""
    keys = [belief_key(int(t), b) for t, b in zip(tree.times, tree.beliefs, strict=True)]
    ranks: dict[tuple, dict[tuple, int]] = {}
    for i, key in enumerate(keys):
        group = ranks.setdefault((key[0], tree.histories[i][-1]), {})
        group.setdefault(key, len(group))
    eye = np.eye(tree.model.num_actions)
    table = {}
    for i, h in enumerate(tree.histories):
        options = np.flatnonzero(greedy[i])
        r = ranks[(keys[i][0], h[-1])][keys[i]]
        table[h] = eye[options[r % len(options)]]
    return TabularPolicy(table, "pi* writing its belief into tied choices")


def visited_policy_memory_length(
    model: TabularPOMDP,
    *,
    same_time: bool = True,
    max_policies: int = 16,
    seed: int = 0,
    max_histories: int = MAX_HISTORIES,
) -> MemoryBounds:
    """``min l_mem(pi*)`` with Def. 1.C read over the histories each optimal policy visits
    (the support of ``d_pi``) instead of all feasible ones: the reading under which a policy
    needs to be greedy only where it goes. Returned as bounds.

    Upper: the smallest visited-history memory among the optimal policies of
    :func:`optimal_policies` (``max_policies`` of them), the one of
    :func:`optimal_policy_memory_length` and :func:`_belief_writing_policy`. Lower: the
    histories that *every* optimal policy visits (:func:`_always_visited`) need a common
    greedy action in each class of a shared suffix. Where the bounds differ, an optimal
    policy not searched may need less memory (for instance by writing what it saw into its
    choices between tied actions).
    """
    check_flag("same_time", same_time)
    tree = history_tree(model, max_histories)
    greedy = greedy_sets(_evaluate(tree, None))
    always = np.flatnonzero(_always_visited(tree, greedy))
    lower, lower_witness, _, _ = _common_action_length(tree, greedy, always, same_time)
    candidates = [optimal_policy_memory_length(model, same_time=same_time,
                                               max_histories=max_histories)[1]]
    candidates += optimal_policies(model, max_policies=max_policies, seed=seed,
                                   max_histories=max_histories).policies
    candidates.append(_belief_writing_policy(tree, greedy))
    best = None
    for policy in candidates:
        result = policy_memory_length(model, policy, histories="visited", same_time=same_time,
                                      max_histories=max_histories)
        if best is None or result.length < best.length:
            best = result
        if best.length == lower:
            break
    return MemoryBounds(lower, best.length, lower_witness, best.witness, len(candidates))


def _no_common_action(greedy: np.ndarray, ids: list[int]) -> tuple[int, ...]:
    """A few of ``ids`` whose greedy sets share no action (two if two are disjoint), found
    among one member per distinct greedy set, so in time linear in ``len(ids)``."""
    first: dict[bytes, int] = {}
    for i in ids:
        first.setdefault(greedy[i].tobytes(), i)
    reps = list(first.values())
    pair = next(((i, j) for i, j in itertools.combinations(reps, 2)
                 if not (greedy[i] & greedy[j]).any()), None)
    if pair is not None:
        return pair
    chosen, common = [], np.ones(greedy.shape[1], dtype=bool)
    for i in reps:
        if (common & greedy[i]).sum() < common.sum():
            chosen.append(i)
            common &= greedy[i]
    return tuple(chosen)


# --------------------------------------------------------------------------- optimal policies
@dataclass(frozen=True)
class OptimalPolicies:
    """Deterministic optimal policies that break ties of ``A*`` by ``(t, belief)``.

    ``choice_points`` maps each ``(t, belief)`` with distinguishable greedy actions to them;
    ``total`` is the number of such policies, ``complete`` whether all are in ``policies``.
    """

    policies: list[TabularPolicy]
    choice_points: dict[tuple, list[int]] = field(repr=False)
    total: int
    complete: bool


def optimal_policies(
    model: TabularPOMDP,
    *,
    max_policies: int = 256,
    seed: int = 0,
    max_histories: int = MAX_HISTORIES,
) -> OptimalPolicies:
    """Optimal policies (greedy w.r.t. ``Q*`` at every feasible history, Sec. 2), one per
    tie-break that is a function of ``(t, b_t)``; equivalent actions count once.

    All ``total`` of them when ``total <= max_policies``, else the lowest-index tie-break and
    ``max_policies - 1`` random ones drawn with ``seed``.
    """
    check_int("max_policies", max_policies, 1)
    tree = history_tree(model, max_histories)
    greedy = greedy_sets(_evaluate(tree, None))
    keys = [belief_key(int(t), b) for t, b in zip(tree.times, tree.beliefs, strict=True)]
    first: dict[tuple, int] = {}
    for i, key in enumerate(keys):
        first.setdefault(key, i)
    rows = np.array(list(first.values()))
    supports = np.where(tree.beliefs[rows] > TOL, np.arange(model.num_states), -1)
    kept = equivalent_actions(model, tree.times[rows], supports, greedy[rows])
    points = {key: np.flatnonzero(row).tolist() for key, row in zip(first, kept, strict=True)}
    ties = {k: v for k, v in points.items() if len(v) > 1}
    order = list(ties)
    sizes = [len(ties[k]) for k in order]
    total = int(np.prod(sizes, dtype=object)) if sizes else 1
    eye = np.eye(model.num_actions)
    policies = []
    for c, picks in enumerate(tie_breaks(sizes, total, max_policies, seed)):
        chosen = {k: ties[k][p] for k, p in zip(order, picks.tolist(), strict=True)}
        table = {h: eye[chosen.get(keys[i], points[keys[i]][0])]
                 for i, h in enumerate(tree.histories)}
        policies.append(TabularPolicy(table, f"pi*_{c + 1}"))
    return OptimalPolicies(policies, ties, total, total <= max_policies)


def boat_policies(model: TabularPOMDP) -> dict[str, TabularPolicy]:
    """The two optimal policies of the boat MDP's figure (Appendix A,
    :func:`memrl_core.lengths.model.boat_mdp`): ``"pi_1*"`` takes x at P2 and ``"pi_2*"`` y,
    wherever that action is greedy; everywhere else, and where it is not greedy, they take
    the greedy action (y first at P1, x first elsewhere). Both are greedy w.r.t. ``Q*`` at every
    feasible history, as an optimal policy must be (Sec. 2). They are not Markov: at P1 with
    three actions left staying (x) is strictly better, and at P2 at ``t = T`` only y pays."""
    if model.state_names is None or model.state_names[:2] != ("P1", "P2"):
        raise ValueError("model must be the boat MDP of memrl_core.lengths.boat_mdp")
    Q = optimal_q_values(model)
    greedy = dict(zip(Q, greedy_sets(np.array(list(Q.values()))), strict=True))
    eye = np.eye(model.num_actions)
    policies = {}
    for name, at_p2 in (("pi_1*", 0), ("pi_2*", 1)):
        table = {}
        for h, g in greedy.items():
            wanted = {0: 1, 1: at_p2}.get(h[-1], 0)
            table[h] = eye[wanted if g[wanted] else 1 - wanted]
        policies[name] = TabularPolicy(table, name)
    return policies


def boat_credit_by_horizon(horizons: Sequence[int], reward_on_entry: bool = True,
                           ) -> dict[int, tuple[int, int]]:
    """``T -> (c(pi_1*), c(pi_2*))`` of :func:`boat_policies` on the boat MDP at each horizon
    ``T`` in ``1 .. 12`` (brute force; :func:`memrl_core.lengths.model.boat_mdp` refuses the
    horizons where the figure's values fail, this shows them)."""
    check_flag("reward_on_entry", reward_on_entry)
    table = {}
    for T in horizons:
        model = boat_model(check_int("horizon", T, 1, 12), reward_on_entry)
        policies = boat_policies(model)
        table[int(T)] = tuple(credit_assignment_length(model, policies[name]).length
                              for name in ("pi_1*", "pi_2*"))
    return table


# --------------------------------------------------------------------------- credit assignment
def _n_step_returns(tree: HistoryTree, pi: np.ndarray) -> list[np.ndarray]:
    """``G^pi_n(h, a)`` for ``n = 0 .. T - t + 1`` as one ``(A, T - t + 2)`` array per node."""
    T, gamma = tree.model.horizon, tree.model.gamma
    G: list[np.ndarray] = [np.empty(0)] * len(tree.histories)
    for level in reversed(tree.levels):
        for i in level:
            t = int(tree.times[i])
            g = np.zeros((tree.model.num_actions, T - t + 2))
            g[:, 1:] = tree.rewards[i][:, None]
            if t < T:
                for a in range(tree.model.num_actions):
                    for o in np.flatnonzero(tree.children[i, a] >= 0):
                        j = tree.children[i, a, o]
                        g[a, 2:] += gamma * tree.obs_probs[i, a, o] * (pi[j] @ G[j][:, 1:])
            G[i] = g
    return G


def history_credit_length(g: np.ndarray, greedy: np.ndarray) -> int:
    """Eq. (2): ``c(h; pi) = min {n : exists a* in A*, G_n(h, a*) > G_n(h, a') for all
    a' not in A*}``; ``g`` is ``G_n(h, a)`` for ``n = 0 .. T - t + 1``. ``A* = A`` gives 1."""
    if greedy.all():
        return 1
    for n in range(1, g.shape[1]):
        if g[greedy, n].max() > g[~greedy, n].max() + TOL:
            return n
    raise AssertionError("a greedy action is strictly best at n = T - t + 1 (its Q-value)")


def _credit_witness(tree, i, G, greedy, n) -> CreditWitness:
    rows = {k: G[i][:, k] for k in (n - 1, n) if k >= 1}
    return CreditWitness(tree.histories[i], n, tuple(int(a) for a in np.flatnonzero(greedy)),
                         rows, tree.model)


def _policy_credit(tree: HistoryTree, pi: np.ndarray) -> tuple[int, CreditWitness]:
    G = _n_step_returns(tree, pi)
    best, arg = 0, 0
    for i in np.flatnonzero(_visited(tree, pi)):
        greedy = greedy_sets(G[i][:, -1][None])[0]
        c = history_credit_length(G[i], greedy)
        if c > best:
            best, arg = c, i
    greedy = greedy_sets(G[arg][:, -1][None])[0]
    return best, _credit_witness(tree, arg, G, greedy, best)


def credit_assignment_length(
    model: TabularPOMDP, policy: Policy, *, max_histories: int = MAX_HISTORIES
) -> CreditResult:
    """Def. 2.B: ``c(pi) = max c(h_{1:t}; pi)`` over histories in the support of ``d_pi``."""
    tree = history_tree(model, max_histories)
    c, witness = _policy_credit(tree, _policy_table(tree, policy))
    return CreditResult(c, witness, c, True, policy=policy)


def credit_lower_bound(tree: HistoryTree, Q: np.ndarray) -> int:
    """A bound ``c(pi*) >= lb`` for every optimal policy, stochastic ones included.

    ``Gmax_n(h, a)`` / ``Gmin_n(h, a)`` are the largest / smallest ``n``-step sums over optimal
    continuations (a DP over the tree). At a history every optimal policy visits (reached by
    unique greedy actions), Eq. (2) can hold at ``n`` only if some ``Gmax_n(h, a*)`` exceeds
    ``max_{a'} Gmin_n(h, a')``; the first such ``n`` bounds ``c(h; pi*)`` from below.
    """
    T, gamma, A = tree.model.horizon, tree.model.gamma, tree.model.num_actions
    greedy = greedy_sets(Q)
    hi: list[np.ndarray] = [np.empty(0)] * len(tree.histories)
    lo: list[np.ndarray] = [np.empty(0)] * len(tree.histories)
    for level in reversed(tree.levels):
        for i in level:
            t = int(tree.times[i])
            gh = np.zeros((A, T - t + 2))
            gh[:, 1:] = tree.rewards[i][:, None]
            gl = gh.copy()
            if t < T:
                for a in range(A):
                    for o in np.flatnonzero(tree.children[i, a] >= 0):
                        j = tree.children[i, a, o]
                        p = gamma * tree.obs_probs[i, a, o]
                        gh[a, 2:] += p * hi[j][greedy[j], 1:].max(axis=0)
                        gl[a, 2:] += p * lo[j][greedy[j], 1:].min(axis=0)
            hi[i], lo[i] = gh, gl
    bound = 1
    frontier = list(tree.levels[0])
    while frontier:
        i = frontier.pop()
        g = greedy[i]
        if not g.all():
            n = next(n for n in range(1, hi[i].shape[1])
                     if hi[i][g, n].max() > lo[i][~g, n].max() + TOL)
            bound = max(bound, n)
        if g.sum() == 1:
            kids = tree.children[i, int(np.argmax(g))]
            frontier.extend(int(j) for j in kids[kids >= 0])
    return bound


def task_credit_assignment_length(
    model: TabularPOMDP,
    *,
    max_policies: int = 256,
    seed: int = 0,
    max_histories: int = MAX_HISTORIES,
) -> CreditResult:
    """Def. 2.B: ``c^M = min c(pi*)`` over optimal policies.

    Searches the deterministic optimal policies of :func:`optimal_policies` (all of them when
    there are at most ``max_policies``) and returns the smallest ``c(pi*)`` with its policy,
    stopping early once a policy attains :func:`credit_lower_bound`, which bounds every optimal
    policy from below; ``exact`` is set when the two meet (otherwise the result is the interval
    ``[lower_bound, length]``).
    """
    tree = history_tree(model, max_histories)
    lower = credit_lower_bound(tree, _evaluate(tree, None))
    found = optimal_policies(model, max_policies=max_policies, seed=seed,
                             max_histories=max_histories)
    best = None
    searched = 0
    for policy in found.policies:
        searched += 1
        c, witness = _policy_credit(tree, _policy_table(tree, policy))
        if best is None or c < best[0]:
            best = (c, witness, policy)
        if c == lower:  # no optimal policy can do better
            break
    c, witness, policy = best
    return CreditResult(c, witness, lower, lower == c, searched, found.complete, policy)


# --------------------------------------------------------------------------- one report
def analyze(model: TabularPOMDP, *, method: str = "auto", max_policies: int = 256,
            same_time: bool = True, include_final_observation: bool = True) -> LengthReport:
    """All lengths of ``model``: ``m_reward``, ``m_transit``, ``m^M``, ``l_mem(pi*)`` of the
    optimal policy with the shortest policy memory, ``l_value`` of that policy, ``c^M`` and
    the optimal return.

    ``method``: ``"exact"`` (brute force, this module), ``"scalable"`` (belief merging,
    :mod:`memrl_core.lengths.scalable`) or ``"auto"`` (brute force up to ``AUTO_HISTORIES``
    histories, else scalable); the report's ``method`` names the one that ran and, for
    ``"auto"``, its ``method_reason`` says why. ``same_time`` and
    ``include_final_observation`` choose the readings (module docstring).
    """
    check_model(model)
    _check_choice("method", method, ("auto", "exact", "scalable"))
    check_int("max_policies", max_policies, 1)
    check_flag("same_time", same_time)
    check_flag("include_final_observation", include_final_observation)
    readings = {"same_time": same_time, "include_final_observation": include_final_observation}
    if method == "scalable":
        return analyze_scalable(model, max_policies=max_policies, **readings)
    try:
        tree = history_tree(model, MAX_HISTORIES if method == "exact" else AUTO_HISTORIES)
    except ModelTooLargeError:
        if method == "exact":
            raise
        report = analyze_scalable(model, max_policies=max_policies, **readings)
        return dataclasses.replace(
            report, method_reason=f"auto: more than {AUTO_HISTORIES} histories")
    reward = reward_memory_length(model, same_time=same_time)
    transition = transition_memory_length(model, **readings)
    policy_mem, pi_min = optimal_policy_memory_length(model, same_time=same_time)
    value = value_memory_length(model, pi_min, same_time=same_time)
    credit = task_credit_assignment_length(model, max_policies=max_policies)
    Q = _evaluate(tree, None)
    optimal_return = float(tree.roots_prob @ Q[tree.levels[0]].max(axis=1))
    details = {"reward_memory": reward, "transition_memory": transition,
               "policy_memory": policy_mem, "value_memory": value, "credit_assignment": credit}
    reason = (f"auto: {len(tree.histories)} histories <= {AUTO_HISTORIES}"
              if method == "auto" else "")
    return LengthReport(reward.length, transition.length, max(reward.length, transition.length),
                        policy_mem.length, value.length, credit.length, credit.exact,
                        optimal_return, "exact", details, method_reason=reason)


# --------------------------------------------------------------------------- the TD(0) remark
def td0_backup_gaps(model: TabularPOMDP, sweeps: int) -> np.ndarray:
    """Sec. 2.2's TD(0) remark on an MDP (observation = state): start from ``Q = 0`` and apply
    ``k = 1 .. sweeps`` expected TD(0) backups with step size 1, backwards along the horizon,
    ``Q_k(s, a) <- r̄(s, a) + gamma sum_s' P(s' | s, a) max_a' Q_{k-1}(s', a')``. After ``k``
    backups ``Q_k`` holds the best ``k``-step reward sums, so the greedy action at the start is
    found exactly when ``k`` reaches the credit-assignment length of the start state.

    Returns ``Q_k(s_1, a) - max_{a' != a} Q_k(s_1, a')`` for each ``k`` and action (rows ``k``),
    ``s_1`` the most likely start state, using the rewards of step ``t = 1``.
    """
    if model.num_obs != model.num_states or not np.allclose(model.O, np.eye(model.num_states)):
        raise ValueError("td0_backup_gaps needs an MDP: O must be the identity")
    if sweeps < 1:
        raise ValueError(f"sweeps must be >= 1, got {sweeps}")
    r = model.reward_table[0]
    Q = np.zeros_like(r)
    s1 = int(np.argmax(model.b0))
    gaps = []
    for _ in range(sweeps):
        Q = r + model.gamma * model.P @ Q.max(axis=1)
        q = Q[s1]
        gaps.append([q[a] - np.delete(q, a).max() for a in range(len(q))])
    return np.array(gaps)
