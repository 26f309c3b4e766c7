"""The lengths of :mod:`memrl_core.lengths.exact`, computed by merging histories with equal
beliefs (Ni et al. 2023, Sec. 2, Defs. 1.A-1.D and 2.A-2.B).

Every quantity in the definitions depends on ``h_{1:t}`` only through the step ``t`` and the
belief ``b_t = P(s_t | h_{1:t})``: ``E[r_t | h, a] = b_t . r̄_t(., a)``, ``P(o_{t+1} | h, a)``,
``Q*(h, a)`` and ``A*_t``. So the method works on a **belief graph**: node ``(t, o_t, b_t)``,
edge ``(a_t, o_{t+1})`` to ``(t + 1, o_{t+1}, b_{t+1})`` (Bayes' rule). ``Q*`` is a backward DP
on it.

**Beliefs and nodes.** The Bayes update does not depend on ``t``, and in the tasks of Table 1
the same few beliefs recur at many steps (a T-Maze at ``T = 1500`` has about 3,000 beliefs and
2.3 million nodes). So each distinct ``(o, b)`` is stored once, with its law
``P(o' | b, a)``, its successor under each ``(a, o')`` and its edges (the ``(a, o')`` of
positive probability) (:class:`BeliefGraph`), and the nodes of a step are an array of belief
indices: step ``t + 1`` is the set of successors of step ``t``, in the order a scan of
``(node, a, o')`` first meets them (:func:`belief_graph`). Finding the node of a belief at a
step is a lookup in a table over the beliefs (:meth:`BeliefGraph.locate`). Every later pass
is a numpy operation per step, or per sweep over all steps, never a Python loop over nodes.

**Same-suffix test with synchronised pairs.** Two histories with equal last ``n`` observations
and ``n - 1`` actions reach node pair ``(u, v)``; let ``l_t(u, v)`` be the longest common
suffix over all such history pairs. Then
``l_t(u, v) = max(1 if o_t(u) = o_t(v), 1 + l_{t-1}(u', v'))`` over parent pairs ``(u', v')``
that step to ``(u, v)`` by the *same* ``(a, o)``. A quantity ``f`` has memory length
``1 + max {l_t(u, v) : f(u) != f(v)}`` (0 when ``f`` depends on ``t`` alone), exactly as the
brute-force definition, because histories with equal beliefs are interchangeable. The pairs
are searched by *diagonal* (the step ``t0`` from which their observations agree,
:func:`_search_pairs`), so the search ends once no later start can beat the longest clash.

**Policy memory.** ``min l_mem(pi*)`` needs, in every class of histories sharing a suffix, a
greedy action common to all; the pair test (no two with disjoint greedy sets) is exact when
the greedy sets that occur have the Helly property, else the suffix classes are built
(:func:`_policy_memory`).

**Credit assignment.** For a deterministic optimal policy ``pi`` keyed by ``(t, b_t)``, the
``n``-step sums ``G^pi_n(h, a)`` of Eq. (2) are needed only at the histories ``pi`` visits
and only until Eq. (2) holds there. They are accumulated forward: the law of the node reached
``k`` steps after ``(h, a)`` is pushed one step per ``n`` (:func:`_credit_of_policy`).
``Gmax_n`` / ``Gmin_n`` (maxima and minima over optimal continuations, the lower bound valid
for all optimal policies, :func:`memrl_core.lengths.exact.credit_lower_bound`) need a
backward DP, run on the nodes that optimal continuations from the undecided histories reach
(:func:`_credit_lower_bound`).

Complexity, with ``N = sum_t N_t`` nodes, ``K`` beliefs, ``E`` edges per belief
(``<= A Ob``) and ``P_t`` node pairs met at step ``t``: the graph costs ``O(K E s)`` for the
Bayes updates (``s`` the support size times successors) and ``O(N E)`` for the steps; ``Q*``
``O(N E)``; the pair search ``O(sum_t P_t E log)`` (the pairs of a step are found by a sort),
and it stops after ``d`` diagonals (the T-Mazes: ``d <= 2``, of about ``N_t`` and ``4 N_t``
pairs per step); the suffix classes, when needed, as many per step as there are distinct
undecided suffix sets; the credit of a policy ``O(sum_h c(h) w)`` over the visited histories
``h`` (``w`` the nodes its law reaches per step); the bound ``O(n R)``, ``R`` the nodes that
optimal continuations of the histories undecided after ``n = 1`` reach. For the T-Mazes all
of these are ``O(T^2)`` work in ``O(T)`` numpy passes.
Only same-time comparison (``same_time=True``) is supported; the other reading is brute force.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from memrl_core.checks import check_int
from memrl_core.lengths.model import (
    History,
    ModelTooLargeError,
    TabularPOMDP,
    check_flag,
    check_model,
)
from memrl_core.lengths.results import (
    CreditResult,
    CreditWitness,
    LengthReport,
    MemoryResult,
    MemoryWitness,
)
from memrl_core.lengths.ties import (
    TOL,
    VALUE_TOL,
    differing_action,
    equivalent_actions,
    greedy_sets,
    sparse_belief_key,
    tie_breaks,
    tie_count,
)

MAX_NODES = 4_000_000  # the T-Mazes at T = 1500 have about 2.3M (passive) and 3.4M nodes
MAX_PAIRS = 30_000_000


# --------------------------------------------------------------------------- the belief graph
@dataclass(eq=False)
class BeliefGraph:
    """The belief graph: ``K`` distinct beliefs ``(o, b)`` with what does not depend on the
    step, and ``N`` nodes ``(t, belief)`` numbered step by step (step ``t`` holds the nodes
    ``offsets[t - 1] .. offsets[t] - 1``, :meth:`level`)."""

    model: TabularPOMDP
    states: np.ndarray  # (K, W): the support of each belief, padded with state 0
    probs: np.ndarray  # (K, W): its probabilities P(s_t | h), padded with 0
    obs: np.ndarray  # (K,): its last observation o_t
    law: np.ndarray  # (K, A, Ob): P(o_{t+1} | b, a)
    successor: np.ndarray  # (K, A, Ob): the belief after (a, o_{t+1}), -1 where P <= TOL
    belief: np.ndarray  # (N,): the belief of each node
    offsets: np.ndarray  # (T + 1,)
    parent: np.ndarray  # (N,): parent node * A * Ob + a * Ob + o of a representative history
    rewards: np.ndarray  # (N, A): E[r_t | h, a]
    roots_prob: np.ndarray  # P(o_1) of each node of step 1
    keys: np.ndarray  # (N,): (t - 1) * K + belief, sorted, to find a belief's node at t
    key_nodes: np.ndarray  # (N,): the node of each key
    edge_start: np.ndarray  # (K + 1,): the edges of belief b are edge_start[b] .. [b + 1] - 1
    edge_code: np.ndarray  # (E,): a * Ob + o of each edge (ascending per belief)
    edge_to: np.ndarray  # (E,): the belief it leads to
    first_code: np.ndarray  # (K, A * Ob): the lowest a * Ob + o with the same successor

    @property
    def num_nodes(self) -> int:
        return len(self.belief)

    def level(self, t: int) -> np.ndarray:
        """The nodes of step ``t``."""
        return np.arange(self.offsets[t - 1], self.offsets[t])

    def step_of(self, nodes: np.ndarray) -> np.ndarray:
        """The step ``t`` of each node."""
        return np.searchsorted(self.offsets, nodes, side="right")

    def children(self, nodes: np.ndarray, actions: np.ndarray | None = None) -> np.ndarray:
        """The node after ``(a, o)`` of each of ``nodes``, shape ``(n, A, Ob)``, or after
        ``(actions[i], o)``, shape ``(n, Ob)``; -1 where ``P(o | b, a) <= TOL`` or ``t = T``."""
        b = self.belief[nodes]
        nxt = self.successor[b] if actions is None else self.successor[b, actions]
        out = np.full(nxt.shape, -1, dtype=np.int64)
        if not len(nodes):
            return out
        step = self.step_of(nodes)
        t = step.reshape((-1,) + (1,) * (nxt.ndim - 1))
        ok = (nxt >= 0) & (t < self.model.horizon)
        key = (np.broadcast_to(t, nxt.shape)[ok]) * len(self.obs) + nxt[ok]
        lo = self.offsets[step.min()]  # the keys of steps min + 1 .. max + 1
        hi = self.offsets[min(step.max() + 1, self.model.horizon)]
        out[ok] = self.key_nodes[lo + np.searchsorted(self.keys[lo:hi], key)]
        return out

    def locate(self, t: int, beliefs: np.ndarray) -> np.ndarray:
        """The nodes of step ``t`` that hold ``beliefs`` (each must be one of them), in time
        ``O(N_t + len(beliefs))``: a table over the beliefs, filled only at those of ``t``."""
        nodes = self.level(t)
        table = np.empty(len(self.obs), dtype=np.int64)
        table[self.belief[nodes]] = nodes
        return table[beliefs]

    def edges(self, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The edges ``(a, o)`` of positive probability of each of ``beliefs``, ordered by
        belief then ``a * Ob + o``: ``(index into beliefs, a * Ob + o, belief reached)``."""
        first, count = self.edge_start[beliefs], np.diff(self.edge_start)[beliefs]
        row = np.repeat(np.arange(len(beliefs)), count)
        edge = np.repeat(first - np.cumsum(count) + count, count) + np.arange(len(row))
        return row, self.edge_code[edge], self.edge_to[edge]

    def history(self, node: int) -> History:
        """A representative history ``h_{1:t}`` of ``node``."""
        A, Ob = self.model.num_actions, self.model.num_obs
        out: list[int] = []
        code = int(self.parent[node])
        while code >= 0:
            out = [(code % (A * Ob)) // Ob, code % Ob, *out]
            node = code // (A * Ob)
            code = int(self.parent[node])
        return (int(self.obs[self.belief[node]]), *out)

    def node_of(self, history: History) -> int:
        """The node that ``history`` reaches."""
        first = self.level(1)
        b = int(self.belief[first[self.obs[self.belief[first]] == history[0]][0]])
        for k in range(1, len(history), 2):
            b = int(self.successor[b, history[k], history[k + 1]])
        return int(self.locate((len(history) + 1) // 2, np.array([b]))[0])


def _kernel(model: TabularPOMDP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P(. | s, a)`` as sparse rows, row ``s * A + a``: ``(row starts (S A + 1,), next
    states, probabilities)``."""
    sa, s2 = np.nonzero(model.P.reshape(-1, model.num_states) > 0)
    rows = model.num_states * model.num_actions
    starts = np.concatenate([[0], np.cumsum(np.bincount(sa, minlength=rows))])
    return starts, s2, model.P.reshape(-1, model.num_states)[sa, s2]


def _predict(kernel: tuple[np.ndarray, np.ndarray, np.ndarray], num_actions: int,
             num_states: int, states: np.ndarray, probs: np.ndarray) -> tuple[np.ndarray, ...]:
    """``P(s_{t+1} | b, a)`` for a batch of beliefs (rows ``f`` of ``states`` / ``probs``) and
    every action ``a``, as entries ``(f * A + a, s', p)`` sorted by row and state."""
    starts, nxt, q = kernel
    f = np.repeat(np.nonzero(probs > 0)[0], num_actions)
    sa = np.repeat(states[probs > 0] * num_actions, num_actions) + np.tile(
        np.arange(num_actions), len(f) // num_actions)
    p = np.repeat(probs[probs > 0], num_actions)
    counts = starts[sa + 1] - starts[sa]
    first = np.repeat(np.cumsum(counts) - counts, counts)
    index = np.repeat(starts[sa], counts) + np.arange(len(first)) - first
    row = np.repeat(f * num_actions + sa % num_actions, counts)
    key, inverse = np.unique(row * num_states + nxt[index], return_inverse=True)
    mass = np.bincount(inverse, np.repeat(p, counts) * q[index], minlength=len(key))
    return key // num_states, key % num_states, mass


def _observe(emit: np.ndarray, rows: np.ndarray, states: np.ndarray, mass: np.ndarray,
             num_rows: int) -> tuple[np.ndarray, list[tuple[int, int, tuple, list[float]]]]:
    """Bayes' rule after a prediction ``(rows, states, mass)``: ``P(o | row)``, shape
    ``(num_rows, Ob)``, and for each ``(row, o)`` of probability above ``TOL`` the posterior
    ``(row, o, states, probabilities)``."""
    joint = mass[:, None] * emit[states]
    law = np.zeros((num_rows, emit.shape[1]))
    for o in range(emit.shape[1]):
        law[:, o] = np.bincount(rows, joint[:, o], minlength=num_rows)
    e, o = np.nonzero((emit[states] > 0) & (law[rows] > TOL))
    if not len(e):
        return law, []
    order = np.lexsort((states[e], o, rows[e]))
    e, o = e[order], o[order]
    group = rows[e] * emit.shape[1] + o
    cuts = np.flatnonzero(np.diff(group)) + 1
    starts = np.concatenate([[0], cuts]).astype(np.int64)
    ends = np.concatenate([cuts, [len(e)]]).astype(np.int64)
    values = joint[e, o].tolist()
    kept = states[e].tolist()
    posts = []
    for i, j in zip(starts.tolist(), ends.tolist(), strict=True):
        z = sum(values[i:j])
        posts.append((int(rows[e[i]]), int(o[i]), tuple(kept[i:j]), [v / z for v in values[i:j]]))
    return law, posts


class _Beliefs:
    """The beliefs met so far, growing as the graph is built: each new ``(o, b)`` gets an
    index (keyed by ``o`` and ``b`` rounded to 12 digits) and, once expanded, its support,
    law and successors (arrays of doubling capacity, read through :meth:`arrays`)."""

    def __init__(self, model: TabularPOMDP) -> None:
        self.model = model
        self.kernel = _kernel(model)
        self.index: dict[tuple, int] = {}
        self.rows: list[tuple[int, tuple, list[float]]] = []
        self.expanded = 0
        A, Ob = model.num_actions, model.num_obs
        self.law = np.zeros((16, A, Ob))
        self.successor = np.full((16, A, Ob), -1, dtype=np.int64)
        self.states = np.zeros((16, 1), dtype=np.int64)
        self.probs = np.zeros((16, 1))

    def add(self, o: int, states: tuple, probs: list[float]) -> int:
        key = (o, states, tuple(round(p, 12) for p in probs))
        k = self.index.get(key)
        if k is None:
            k = self.index[key] = len(self.rows)
            self.rows.append((o, states, probs))
        return k

    def _grow(self, K: int, W: int) -> None:
        """Room for ``K`` beliefs of support ``W``."""
        size, width = len(self.law), self.states.shape[1]
        if K <= size and W <= width:
            return
        size, width = max(size, 2 * K), max(width, W)
        law = np.zeros((size, *self.law.shape[1:]))
        successor = np.full((size, *self.successor.shape[1:]), -1, dtype=np.int64)
        states = np.zeros((size, width), dtype=np.int64)
        probs = np.zeros((size, width))
        n = self.expanded
        law[:n], successor[:n] = self.law[:n], self.successor[:n]
        states[:n, :self.states.shape[1]] = self.states[:n]
        probs[:n, :self.probs.shape[1]] = self.probs[:n]
        self.law, self.successor, self.states, self.probs = law, successor, states, probs

    def expand(self) -> None:
        """Law and successors of every belief added since the last call (one batch)."""
        old, K = self.expanded, len(self.rows)
        if old == K:
            return
        new = self.rows[old:]
        self._grow(K, max(len(s) for _, s, _ in new))
        for k, (_, s, p) in enumerate(new, start=old):
            self.states[k, :len(s)] = s
            self.probs[k, :len(p)] = p
        A = self.model.num_actions
        rows, nxt, mass = _predict(self.kernel, A, self.model.num_states, self.states[old:K],
                                   self.probs[old:K])
        law, posts = _observe(self.model.O, rows, nxt, mass, (K - old) * A)
        self.law[old:K] = law.reshape(K - old, A, -1)
        for row, o, s, p in posts:
            self.successor[old + row // A, row % A, o] = self.add(o, s, p)
        self.expanded = K

    def arrays(self) -> tuple[np.ndarray, ...]:
        """Support, probabilities, law and successors of the expanded beliefs."""
        n = self.expanded
        return self.states[:n], self.probs[:n], self.law[:n], self.successor[:n]


def belief_graph(model: TabularPOMDP, max_nodes: int = MAX_NODES) -> BeliefGraph:
    """Build the belief graph forward from ``b0`` (raises past ``max_nodes`` nodes).

    Step ``t + 1`` is the set of successors of the beliefs of step ``t``, in the order in
    which a scan of the nodes of ``t`` by ``(node, a, o)`` first meets them."""
    check_model(model)
    check_int("max_nodes", max_nodes, 1)
    A, Ob, T = model.num_actions, model.num_obs, model.horizon
    AO = A * Ob
    beliefs = _Beliefs(model)
    support = np.flatnonzero(model.b0 > 0)
    p1, posts = _observe(model.O, np.zeros(len(support), dtype=np.int64), support,
                         model.b0[support], 1)
    level = np.array([beliefs.add(o, s, p) for _, o, s, p in posts], dtype=np.int64)
    levels, parents = [level], [np.full(len(level), -1, dtype=np.int64)]
    rewards = []
    total, start = len(level), 0  # start: the first node of step t
    for t in range(1, T + 1):
        beliefs.expand()
        rewards.append(np.einsum("bw,bwa->ba", beliefs.probs[level],
                                 model.reward_table[t - 1][beliefs.states[level]]))
        if t == T:
            break
        nxt = beliefs.successor[level].reshape(-1)
        edges = np.flatnonzero(nxt >= 0)
        reached = nxt[edges]
        first = np.full(len(beliefs.rows), len(reached))
        np.minimum.at(first, reached, np.arange(len(reached)))
        met = np.flatnonzero(first[reached] == np.arange(len(reached)))  # first meetings
        total += len(met)
        if total > max_nodes:
            raise ModelTooLargeError(
                f"the belief graph exceeds max_nodes={max_nodes} nodes by t={t + 1} of "
                f"T={T}; beliefs do not merge enough for memrl_core.lengths.scalable: "
                f"estimate the lengths from samples with memrl_core.lengths.estimate"
            )
        parents.append(start * AO + edges[met])
        start += len(level)
        level = reached[met]
        levels.append(level)
    K = len(beliefs.rows)
    offsets = np.concatenate([[0], np.cumsum([len(x) for x in levels])])
    keys = np.concatenate([(t - 1) * K + np.sort(x) for t, x in enumerate(levels, start=1)])
    key_nodes = np.concatenate([offsets[t - 1] + np.argsort(x) for t, x in
                                enumerate(levels, start=1)])
    states, probs, law, successor = beliefs.arrays()
    flat = successor.reshape(len(law), AO)
    source, code = np.nonzero(flat >= 0)
    edge_start = np.concatenate([[0], np.cumsum(np.bincount(source, minlength=len(law)))])
    order = np.argsort(source * K + flat[source, code], kind="stable")
    ordered = (source * K + flat[source, code])[order]
    group = np.cumsum(np.r_[True, ordered[1:] != ordered[:-1]]) - 1
    first_code = np.full(flat.shape, -1, dtype=np.int64)
    first_code[source[order], code[order]] = code[order][np.r_[0, np.flatnonzero(
        np.diff(group)) + 1]][group]
    return BeliefGraph(model, states, probs,
                       np.array([o for o, _, _ in beliefs.rows], dtype=np.int64), law,
                       successor, np.concatenate(levels), offsets, np.concatenate(parents),
                       np.concatenate(rewards), p1[0][p1[0] > TOL], keys, key_nodes,
                       edge_start, code, flat[source, code], first_code)


def optimal_q(graph: BeliefGraph) -> np.ndarray:
    """``Q*_t(b, a) = r̄_t(b, a) + gamma sum_o P(o | b, a) max_a' Q*_{t+1}(b', a')`` of every
    node, shape ``(N, A)``."""
    T, gamma = graph.model.horizon, graph.model.gamma
    A, Ob = graph.model.num_actions, graph.model.num_obs
    law = graph.law.reshape(len(graph.law), -1)
    Q = graph.rewards.copy()
    for t in range(T - 1, 0, -1):
        nodes = graph.level(t)
        b = graph.belief[nodes]
        row, code, to = graph.edges(b)
        V = Q[graph.level(t + 1)].max(axis=1)
        future = law[b[row], code] * V[graph.locate(t + 1, to) - graph.offsets[t]]
        Q[nodes] += gamma * np.bincount(row * A + code // Ob, future,
                                        minlength=len(nodes) * A).reshape(-1, A)
    return Q


# --------------------------------------------------------------------------- pair search
def _differ(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Pairs whose rows differ (the reward, transition and value tests)."""
    return (np.abs(x - y) > VALUE_TOL).any(axis=tuple(range(1, x.ndim)))


def _disjoint(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Pairs whose greedy sets ``A*`` share no action (the policy-memory test)."""
    return ~(x & y).any(axis=1)


@dataclass
class _Diagonal:
    """The node pairs ``(U, V)`` at each step ``t0, t0 + 1, ...`` that share the
    observations from ``t0`` on (and not from earlier: those belong to an earlier diagonal),
    with back-pointers ``parent`` (``pair index at t - 1 * A * Ob + a * Ob + o``, -1 at
    ``t0``)."""

    t0: int
    U: list[np.ndarray]
    V: list[np.ndarray]
    parent: list[np.ndarray]


@dataclass
class _Quantity:
    """A quantity whose memory length is searched: its rows ``rows(nodes)``, the test
    ``clash`` of two rows, the last step ``t_max`` compared, and the longest shared suffix
    ``n`` of a clashing pair found so far with where it was found (diagonal, ``t``, index)."""

    rows: Callable[[np.ndarray], np.ndarray]
    clash: Callable[[np.ndarray, np.ndarray], np.ndarray]
    t_max: int
    n: int = 0
    where: tuple[_Diagonal, int, int] | None = None


def _search_pairs(graph: BeliefGraph, quantities: list[_Quantity], max_pairs: int) -> None:
    """For each quantity, the clashing pair of nodes with the longest common suffix
    (module docstring), stored in the quantity.

    A pair whose histories share the observations from ``t0`` on is reached from two nodes of
    step ``t0`` with one observation, by the same ``(a, o)`` at every later step: the
    *diagonal* ``t0``. The diagonals are searched in the order ``t0 = 2, 3, ...`` (a pair of
    step 1 has one node: ``o_1`` fixes its belief), each step of each diagonal keeping only
    the pairs not met on an earlier one (those share a longer suffix and have the same
    future), and the search stops once no later diagonal can beat every quantity's best,
    ``n <= t_max - t0 + 1``. So each pair is handled once, as in a sweep over all pairs, and
    a task whose memory is long stops after a few diagonals."""
    T, N = graph.model.horizon, graph.num_nodes
    AO = graph.model.num_actions * graph.model.num_obs
    code_type = np.int16 if AO < 2**15 else np.int64
    seen: list[np.ndarray] = [np.zeros(0, dtype=np.int64) for _ in range(T)]
    stored = 0
    for t0 in range(2, T + 1):
        if all(q.n >= q.t_max - t0 + 1 for q in quantities):
            return
        nodes = graph.level(t0)
        obs = graph.obs[graph.belief[nodes]]
        order = np.argsort(obs, kind="stable")
        seeds = []
        for g in np.split(nodes[order], np.flatnonzero(np.diff(obs[order])) + 1):
            if len(g) > 1:
                a, b = np.triu_indices(len(g), 1)
                seeds.append(np.stack([np.minimum(g[a], g[b]), np.maximum(g[a], g[b])]))
        if not seeds:
            continue
        seed = np.concatenate(seeds, axis=1)
        diagonal = _Diagonal(t0, [], [], [])
        U, V = seed[0], seed[1]
        parent = np.full(len(U), -1, dtype=np.int64)
        for t in range(t0, T + 1):
            key = U * N + V
            order = np.argsort(key, kind="stable")  # the first meeting of each pair
            key = key[order]
            once = np.r_[True, key[1:] != key[:-1]]
            key, first = key[once], order[once]
            if len(seen[t - 1]):
                at = np.minimum(np.searchsorted(seen[t - 1], key), len(seen[t - 1]) - 1)
                new = seen[t - 1][at] != key
                key, first = key[new], first[new]
                seen[t - 1] = np.sort(np.concatenate([seen[t - 1], key]), kind="stable")
            else:
                seen[t - 1] = key
            U, V, parent = U[first], V[first], parent[first]
            if not len(U):
                break
            stored += len(U)
            if stored > max_pairs:
                raise ModelTooLargeError(
                    f"the synchronised pair search exceeds max_pairs={max_pairs} node pairs by "
                    f"t={t} of T={T}; estimate the lengths from samples with "
                    f"memrl_core.lengths.estimate (or raise max_pairs)")
            diagonal.U.append(U)
            diagonal.V.append(V)
            diagonal.parent.append(parent)
            if t == T:
                break
            # the same (a, o) from both: the edges of u, looked up in v's successors
            idx, code, bu = graph.edges(graph.belief[U])
            bv = graph.successor.reshape(len(graph.successor), -1)[graph.belief[V][idx], code]
            first_u = graph.first_code[graph.belief[U][idx], code]
            ok = (bv >= 0) & (bu != bv) & ~(
                (first_u < code) & (first_u == graph.first_code[graph.belief[V][idx], code]))
            # met in the order (a, o), then pair (a radix sort of the small codes)
            met = np.flatnonzero(ok)[np.argsort(code[ok].astype(code_type), kind="stable")]
            idx, code, bu, bv = idx[met], code[met], bu[met], bv[met]
            if not len(idx):
                break
            u, v = graph.locate(t + 1, bu), graph.locate(t + 1, bv)
            U, V, parent = np.minimum(u, v), np.maximum(u, v), idx * AO + code
        if diagonal.U:
            _longest_clashes(diagonal, quantities)


def _longest_clashes(diagonal: _Diagonal, quantities: list[_Quantity]) -> None:
    """Record in each quantity the last step of ``diagonal`` (the longest shared suffix)
    where two of its pairs clash, and the first such pair, if longer than the quantity's
    best. The steps that could beat it are tested from the last back, in blocks of 1, 2,
    4, ... steps, so a memory as long as the diagonal costs one block."""
    sizes = [len(x) for x in diagonal.U]
    starts = np.concatenate([[0], np.cumsum(sizes)])
    U, V = np.concatenate(diagonal.U), np.concatenate(diagonal.V)
    for q in quantities:
        lo = min(q.n, len(sizes))  # the steps (from 0) with n > q.n
        hi = min(max(q.t_max - diagonal.t0 + 1, 0), len(sizes))  # ... and t <= t_max
        block = 1
        while hi > lo:
            j = max(lo, hi - block)
            a, b = starts[j], starts[hi]
            bad = np.flatnonzero(q.clash(q.rows(U[a:b]), q.rows(V[a:b])))
            if len(bad):
                k = j + int(np.searchsorted(starts[j:hi + 1], a + bad[-1], side="right")) - 1
                first = int(bad[np.searchsorted(bad, starts[k] - a)])
                q.n, q.where = k + 1, (diagonal, diagonal.t0 + k, a + first - int(starts[k]))
                break
            hi, block = j, 2 * block


def _pair_histories(graph: BeliefGraph, where: tuple[_Diagonal, int, int],
                    ) -> tuple[History, ...]:
    """Two histories reaching pair ``k`` of step ``t`` of a diagonal, sharing the
    observations from its start on."""
    diagonal, t, k = where
    A, Ob = graph.model.num_actions, graph.model.num_obs
    tail: list[int] = []
    while t > diagonal.t0:
        code = int(diagonal.parent[t - diagonal.t0][k])
        k, a, o = code // (A * Ob), (code % (A * Ob)) // Ob, code % Ob
        tail = [a, o, *tail]
        t -= 1
    u, v = int(diagonal.U[0][k]), int(diagonal.V[0][k])
    return (*graph.history(u), *tail), (*graph.history(v), *tail)


def _memory_result(graph: BeliefGraph, q: _Quantity, quantity: str,
                   per_action: bool) -> MemoryResult:
    """``1 + n`` of the quantity's longest clashing pair, or, when no pair of nodes that
    share ``o_t`` clashes, 1 if two nodes of one step clash (``n = 0``) and 0 otherwise."""
    if q.where is not None:
        n, pair = q.n, _pair_histories(graph, q.where)
    else:
        for t in range(1, q.t_max + 1):
            nodes = graph.level(t)
            f = q.rows(nodes)
            hit = np.flatnonzero(q.clash(np.broadcast_to(f[0], f.shape), f))
            if len(hit):
                n, pair = 0, (graph.history(int(nodes[0])), graph.history(int(nodes[hit[0]])))
                break
        else:
            return MemoryResult(0, quantity, None)
    rows = tuple(q.rows(np.array([graph.node_of(h)]))[0] for h in pair)
    action = None
    if per_action:
        action = differing_action(rows[0], rows[1])
        rows = (rows[0][action], rows[1][action])
    witness = MemoryWitness(quantity, n, pair, rows, action, graph.model)
    return MemoryResult(n + 1, quantity, witness)


# --------------------------------------------------------------------------- policy memory
HELLY_STEPS = 100_000  # the most families the Helly check tries before the class test runs
MAX_CLASSES = 2_000_000  # the most suffix classes the class test builds before it gives up


def _helly(greedy: np.ndarray) -> bool:
    """Whether every family of the greedy sets that occur, whose members share an action two by
    two, has an action common to all (then the pair test is the class test). Always true for
    ``A <= 2`` or nested sets; checked by a search over pairwise-meeting families (``False``
    when the search is longer than ``HELLY_STEPS``)."""
    packed = np.packbits(greedy, axis=1, bitorder="little")  # action a is bit a
    words = np.zeros((len(packed), -(-packed.shape[1] // 8) * 8), dtype=np.uint8)
    words[:, :packed.shape[1]] = packed
    codes = words.view("<u8")  # each row as 64-bit words, the first the lowest
    rows = np.unique(codes[:, 0])[:, None] if codes.shape[1] == 1 else np.unique(codes, axis=0)
    masks = sorted(sum(int(w) << (64 * i) for i, w in enumerate(row)) for row in rows)
    steps = 0

    def extend(start: int, common: int, chosen: list[int]) -> bool:
        nonlocal steps
        for j in range(start, len(masks)):
            m = masks[j]
            if all(m & c for c in chosen):
                steps += 1
                if not common & m or steps > HELLY_STEPS or not extend(j + 1, common & m,
                                                                       [*chosen, m]):
                    return False
        return True

    return extend(0, -1, [])


@dataclass
class _Classes:
    """The suffix classes of one length ``k`` from a start step ``t0``: class ``i`` is the set
    of nodes ``members[starts[i]:starts[i + 1]]`` (ascending) of step ``t0 + k`` that the
    histories ending with one suffix reach; ``parent[i]`` is its class at ``k - 1`` and
    ``step[i]`` the ``a * Ob + o`` that extends it (-1 at ``k = 0``)."""

    members: np.ndarray
    starts: np.ndarray
    parent: np.ndarray
    step: np.ndarray

    def common(self, greedy: np.ndarray) -> np.ndarray:
        """The greedy actions shared by all members of each class, shape ``(C, A)``."""
        return np.logical_and.reduceat(greedy[self.members], self.starts[:-1], axis=0)

    def nodes(self, i: int) -> np.ndarray:
        return self.members[self.starts[i]:self.starts[i + 1]]


def _distinct(x: np.ndarray) -> np.ndarray:
    """The distinct values of ``x``, ascending (``np.unique`` by a sort)."""
    x = np.sort(x)
    return x[np.r_[True, x[1:] != x[:-1]]] if len(x) else x


def _first_rows(rows: np.ndarray) -> np.ndarray:
    """Whether each row of ``rows`` is the first of those equal to it."""
    order = np.lexsort(rows.T[::-1])  # stable: equal rows keep their order
    ordered = rows[order]
    first = np.ones(len(rows), dtype=bool)
    first[order[1:]] = (ordered[1:] != ordered[:-1]).any(axis=1)
    return first


def _images(graph: BeliefGraph, classes: _Classes) -> _Classes:
    """The classes one step longer: the image of each class under each ``(a, o)``, in the
    order (class, ``a``, ``o``), keeping those of two nodes or more (a class of one node
    cannot fail) and the first of equal images (equal sets have equal futures)."""
    N, AO = graph.num_nodes, graph.model.num_actions * graph.model.num_obs
    t = int(graph.step_of(classes.members[:1])[0])
    member, code, to = graph.edges(graph.belief[classes.members])
    owner = np.repeat(np.arange(len(classes.parent)), np.diff(classes.starts))[member]
    key = _distinct((owner * AO + code) * N + graph.locate(t + 1, to))
    combo, child = key // N, key % N
    first = np.flatnonzero(np.r_[True, combo[1:] != combo[:-1]])
    size = np.diff(np.r_[first, len(combo)])
    keep = size >= 2
    for s in np.unique(size[keep]):
        same = np.flatnonzero(keep & (size == s))
        keep[same] = _first_rows(child[first[same][:, None] + np.arange(s)])
    kept = np.flatnonzero(keep)
    members = child[np.repeat(keep, size)]
    starts = np.concatenate([[0], np.cumsum(size[kept])])
    return _Classes(members, starts, combo[first[kept]] // AO, combo[first[kept]] % AO)


def _start_classes(graph: BeliefGraph, t0: int) -> _Classes:
    """The classes of length 1 at step ``t0``: its nodes grouped by ``o_t0``."""
    nodes = graph.level(t0)
    obs = graph.obs[graph.belief[nodes]]
    order = np.argsort(obs, kind="stable")
    cuts = np.flatnonzero(np.diff(obs[order])) + 1
    C = len(cuts) + 1
    return _Classes(nodes[order], np.concatenate([[0], cuts, [len(nodes)]]),
                    np.full(C, -1), np.full(C, -1))


def _class_memory(graph: BeliefGraph, greedy: np.ndarray, known: int,
                  max_classes: int) -> tuple[int, tuple | None] | None:
    """``1 + max n`` over suffix classes of length ``n`` whose greedy sets have no common
    action (the definition's test, Def. 1.C with ``min`` over optimal policies), searching only
    ``n > known`` (a length already shown to fail), and where it was found:
    ``(t0, classes of each length, length index)``. ``None`` when more than ``max_classes``
    classes are needed.

    The classes of length ``n`` at step ``t`` are the images of those of length ``n - 1`` at
    ``t - 1`` under each ``(a, o)``, so one forward pass from each start step ``t0`` (the
    nodes of ``t0`` grouped by ``o_t0``) gives the classes of every length ending ``t0 + k``,
    one numpy pass per step (:func:`_images`). Histories from ``t0 = 1`` are whole
    histories, one node each, and never fail."""
    T = graph.model.horizon
    best, where, built = known, None, 0
    for t0 in range(2, T + 1):
        if T - t0 + 1 <= best:  # no class from t0 is longer than the failure known
            break
        levels = [_start_classes(graph, t0)]
        for k in range(T - t0 + 1):
            if k + 1 > best and not levels[k].common(greedy).any(axis=1).all():
                best, where = k + 1, (t0, levels, k)
            if t0 + k == T:
                break
            levels.append(_images(graph, levels[k]))
            built += len(levels[-1].parent)
            if built > max_classes:
                return None
            if not len(levels[-1].parent):
                break
    return best, where


def _class_witness(graph: BeliefGraph, greedy: np.ndarray,
                   where: tuple) -> tuple[tuple[History, ...], tuple[np.ndarray, ...]]:
    """Histories of a failing class (a few members whose greedy sets share no action, each
    reached by the class's suffix) and their greedy sets."""
    t0, levels, k = where
    Ob = graph.model.num_obs
    c = int(np.flatnonzero(~levels[k].common(greedy).any(axis=1))[0])
    steps = []
    i = c
    for j in range(k, 0, -1):
        steps.append(divmod(int(levels[j].step[i]), Ob))
        i = int(levels[j].parent[i])
    steps.reverse()
    chosen, common = [], np.ones(graph.model.num_actions, dtype=bool)
    for w in levels[k].nodes(c):
        if (common & greedy[w]).sum() < common.sum():
            chosen.append(int(w))
            common &= greedy[w]
            if not common.any():
                break
    tail = [x for step in steps for x in step]
    histories = []
    for w in chosen:
        for u in levels[0].nodes(i):  # a start node whose walk along the suffix ends at w
            v = int(u)
            for a, o in steps:
                v = int(graph.children(np.array([v]))[0, a, o])
                if v < 0:
                    break
            if v == w:
                histories.append((*graph.history(int(u)), *tail))
                break
    return tuple(histories), tuple(greedy[w].astype(int) for w in chosen)


def _policy_memory(graph: BeliefGraph, pairs: MemoryResult, greedy: np.ndarray,
                   max_classes: int) -> MemoryResult:
    """``min l_mem(pi*)``: the smallest ``n`` such that in every class of histories sharing
    a length-``n`` suffix the greedy sets have a common action. The pair test (no two members
    with disjoint greedy sets) is a lower bound and is exact when the greedy sets have the
    Helly property (:func:`_helly`); otherwise the classes themselves are built. ``pairs``
    is the pair test's result. If that needs more than ``max_classes`` classes the result is
    the pair bound, marked inexact."""
    quantity = pairs.quantity
    length, witness = pairs.length, pairs.witness
    T = graph.model.horizon
    if length == 0:  # n = 0: the class of a step is all its nodes
        empty = [t for t in range(1, T + 1)
                 if not greedy[graph.level(t)].all(axis=0).any()]
        if empty:
            nodes = graph.level(empty[0])
            start = _Classes(nodes, np.array([0, len(nodes)]), np.array([-1]), np.array([-1]))
            histories, values = _class_witness(graph, greedy, (empty[0], [start], 0))
            length = 1
            witness = MemoryWitness(quantity, 0, histories, values, None, graph.model)
    if not _helly(greedy):
        found = _class_memory(graph, greedy, length - 1, max_classes)
        if found is None:
            return MemoryResult(length, quantity, witness, exact=False)
        best, where = found
        if where is not None:
            histories, values = _class_witness(graph, greedy, where)
            length = best + 1
            witness = MemoryWitness(quantity, best, histories, values, None, graph.model)
    return MemoryResult(length, quantity, witness)


def _check_same_time(same_time: bool) -> None:
    if not same_time:
        raise ValueError(
            "same_time=False (comparing histories across steps) is only supported by the brute "
            "force in memrl_core.lengths.exact"
        )


# --------------------------------------------------------------------------- credit assignment
def _policy_visits(graph: BeliefGraph, action: np.ndarray) -> np.ndarray:
    """The nodes that the deterministic policy ``action[node]`` reaches with positive
    probability."""
    seen = np.zeros(graph.num_nodes, dtype=bool)
    seen[graph.level(1)] = True
    for t in range(1, graph.model.horizon):
        nodes = graph.level(t)
        nodes = nodes[seen[nodes]]
        kids = graph.children(nodes, action[nodes])
        seen[kids[kids >= 0]] = True
    return seen


def _decided(greedy: np.ndarray, top: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Eq. (2) at each row: a greedy action's sum in ``top`` beats every other's in ``rest``."""
    best = np.where(greedy, top, -np.inf).max(axis=1)
    other = np.where(~greedy, rest, -np.inf).max(axis=1)
    return best > other + TOL


def _credit_of_policy(graph: BeliefGraph, greedy: np.ndarray,
                      action: np.ndarray) -> tuple[int, CreditWitness]:
    """``c(pi)`` of the deterministic policy ``action[node]`` (Def. 2.B).

    ``G^pi_n(h, a) = G^pi_{n-1}(h, a) + gamma^(n-1) E[r_{t+n-1} | h, a, pi]`` at the visited
    histories ``h`` where some action is not greedy, for ``n = 1, 2, ...`` until Eq. (2)
    holds at each: the law of the node ``n - 1`` steps after ``(h, a)`` (a few nodes, merged
    by node) is pushed one step per ``n``. The witness is the first history, by step and
    node, of the largest ``c(h; pi)``."""
    T, gamma, A, N = (graph.model.horizon, graph.model.gamma, graph.model.num_actions,
                      graph.num_nodes)
    sources = np.flatnonzero(_policy_visits(graph, action) & ~greedy.all(axis=1))
    options = greedy[sources]
    last = T - graph.step_of(sources) + 1  # the largest n of each: G_n is its Q^pi
    G = graph.rewards[sources]
    alive = ~_decided(options, G, G) & (last > 1)
    best, where = 1, None
    kids = graph.children(sources)
    s, a, o = np.nonzero(kids >= 0)
    flow, node = s * A + a, kids[s, a, o]  # the law after (h, a): flow h * A + a, node, mass
    mass = gamma * graph.law[graph.belief[sources[s]], a, o]
    for n in range(2, T + 1):
        if not alive.any():
            break
        keep = alive[flow // A]
        flow, node, mass = flow[keep], node[keep], mass[keep]
        act = action[node]
        before = G
        G = G + np.bincount(flow, mass * graph.rewards[node, act],
                            minlength=G.size).reshape(G.shape)
        rows = np.flatnonzero(alive)
        done = rows[_decided(options[rows], G[rows], G[rows])]
        alive[done] = False
        alive[last <= n] = False
        if len(done) and n > best:
            best, where = n, (int(sources[done[0]]), before[done[0]], G[done[0]])
        kids = graph.children(node, act)
        e, o = np.nonzero(kids >= 0)
        key, inverse = np.unique(flow[e] * N + kids[e, o], return_inverse=True)
        mass = np.bincount(inverse, gamma * mass[e] * graph.law[graph.belief[node[e]], act[e], o],
                           minlength=len(key))
        flow, node = key // N, key % N
    if where is None:
        witness = CreditWitness(graph.history(0), 1, tuple(
            int(a) for a in np.flatnonzero(greedy[0])), {1: graph.rewards[0]}, graph.model)
        return 1, witness
    h, g0, g1 = where
    rows = {best - 1: g0, best: g1} if best > 1 else {best: g1}
    witness = CreditWitness(graph.history(h), best,
                            tuple(int(a) for a in np.flatnonzero(greedy[h])), rows, graph.model)
    return best, witness


def _continuations(graph: BeliefGraph, greedy: np.ndarray,
                   sources: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nodes reached from ``sources`` by any first action and greedy actions after,
    ascending, and the actions needed at each (all at a source, the greedy ones elsewhere)."""
    steps = graph.step_of(sources)
    parts, frontier = [], np.zeros(0, dtype=np.int64)
    for t in range(int(steps.min()), graph.model.horizon + 1):
        here = np.union1d(frontier, sources[steps == t])
        parts.append(here)
        allowed = greedy[here] | np.isin(here, sources)[:, None]
        kids = graph.children(here)
        frontier = np.unique(kids[allowed[:, :, None] & (kids >= 0)])
    region = np.concatenate(parts)
    return region, greedy[region] | np.isin(region, sources)[:, None]


def _credit_lower_bound(graph: BeliefGraph, greedy: np.ndarray) -> int:
    """The bound of :func:`memrl_core.lengths.exact.credit_lower_bound` on the belief graph:
    ``Gmax_n`` / ``Gmin_n`` at the histories every optimal policy visits.

    ``n = 1`` needs the rewards alone. The histories still undecided then need the DP
    ``Gmax_n(u, a) = r(u, a) + gamma sum_o P(o | u, a) max_{a' in A*} Gmax_{n-1}(u', a')``
    only on the nodes their optimal continuations reach (:func:`_continuations`); each sweep
    updates, in one numpy pass over their edges, the nodes of the steps from the earliest
    undecided history up to ``T - n + 1`` (later steps keep their full sums)."""
    T, gamma, A = graph.model.horizon, graph.model.gamma, graph.model.num_actions
    always = np.zeros(graph.num_nodes, dtype=bool)
    always[graph.level(1)] = True
    for t in range(1, T):
        nodes = graph.level(t)
        nodes = nodes[always[nodes] & (greedy[nodes].sum(axis=1) == 1)]
        kids = graph.children(nodes, greedy[nodes].argmax(axis=1))
        always[kids[kids >= 0]] = True
    sources = np.flatnonzero(always & ~greedy.all(axis=1))
    last = T - graph.step_of(sources) + 1
    r = graph.rewards[sources]
    undecided = ~_decided(greedy[sources], r, r) & (last > 1)
    sources, last = sources[undecided], last[undecided]
    if not len(sources):
        return 1
    region, allowed = _continuations(graph, greedy, sources)
    kids = graph.children(region)
    row, act, o = np.nonzero(allowed[:, :, None] & (kids >= 0))
    child = np.searchsorted(region, kids[row, act, o])
    p = gamma * graph.law[graph.belief[region[row]], act, o]
    steps = graph.step_of(region)
    rewards = graph.rewards[region]
    hi, lo = rewards.copy(), rewards.copy()
    g_region = greedy[region]
    vh = np.where(g_region, hi, -np.inf).max(axis=1)  # max over A* of Gmax_{n-1}
    vl = np.where(g_region, lo, np.inf).min(axis=1)
    at = np.searchsorted(region, sources)
    src_steps = graph.step_of(sources)
    alive = np.ones(len(sources), dtype=bool)
    bound = 1
    for n in range(2, T + 1):
        if not alive.any():
            break
        r0 = np.searchsorted(steps, src_steps[alive].min())
        r1 = np.searchsorted(steps, T - n + 1, side="right")
        e0, e1 = np.searchsorted(row, [r0, r1])
        flat = (row[e0:e1] - r0) * A + act[e0:e1]
        size = (r1 - r0) * A
        hi[r0:r1] = rewards[r0:r1] + np.bincount(
            flat, p[e0:e1] * vh[child[e0:e1]], minlength=size).reshape(-1, A)
        lo[r0:r1] = rewards[r0:r1] + np.bincount(
            flat, p[e0:e1] * vl[child[e0:e1]], minlength=size).reshape(-1, A)
        vh[r0:r1] = np.where(g_region[r0:r1], hi[r0:r1], -np.inf).max(axis=1)
        vl[r0:r1] = np.where(g_region[r0:r1], lo[r0:r1], np.inf).min(axis=1)
        rows = np.flatnonzero(alive)
        done = rows[_decided(greedy[sources[rows]], hi[at[rows]], lo[at[rows]])]
        if len(done):
            bound = n
        alive[done] = False
        alive[last <= n] = False
    return bound


class _TiePoints:
    """The choice points of the deterministic optimal policies: one per ``(t, b_t)`` (beliefs
    equal to 9 digits, :func:`memrl_core.lengths.ties.sparse_belief_key`), numbered by step
    and first node, with their options: the greedy actions, one per class of equivalent ones
    (:func:`memrl_core.lengths.ties.equivalent_actions`), ascending. The first option of
    every point is the lowest greedy action, so the first tie-break of
    :func:`memrl_core.lengths.ties.tie_breaks` needs no point at all; the points are built
    step by step, only as far as they are asked for."""

    def __init__(self, graph: BeliefGraph, greedy: np.ndarray) -> None:
        self.graph, self.greedy = graph, greedy
        keys: dict[tuple, int] = {}
        self.tie_key = np.array([keys.setdefault(sparse_belief_key(0, dict(zip(
            graph.states[b][graph.probs[b] > 0].tolist(),
            graph.probs[b][graph.probs[b] > 0].tolist(), strict=True)))[1], len(keys))
            for b in range(len(graph.states))], dtype=np.int64)

    def level(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """The points of step ``t``: the index (from 0) of each node's point and the options
        of each point, shape ``(P_t, A)``, padded with -1."""
        graph, A = self.graph, self.graph.model.num_actions
        nodes = graph.level(t)
        _, first, inverse = np.unique(self.tie_key[graph.belief[nodes]], return_index=True,
                                      return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first)] = np.arange(len(first))
        firsts = nodes[np.sort(first)]
        b = graph.belief[firsts]
        support = np.where(graph.probs[b] > TOL, graph.states[b], -1)
        kept = equivalent_actions(graph.model, np.full(len(firsts), t), support,
                                  self.greedy[firsts])
        reps = np.sort(np.where(kept, np.arange(A), A), axis=1)
        return rank[inverse.reshape(-1)], np.where(reps < A, reps, -1)

    def count(self, cap: int) -> int:
        """The number of tie-breaks, or ``cap + 1`` once it is known to exceed ``cap``."""
        total = 1
        for t in range(1, self.graph.model.horizon + 1):
            sizes = (self.level(t)[1] >= 0).sum(axis=1)
            total = tie_count([total, *sizes[sizes > 1].tolist()], cap)
            if total > cap:
                break
        return total

    def all(self) -> tuple[np.ndarray, np.ndarray]:
        """The point of each node and the options of every point."""
        point, options, count = [], [], 0
        for t in range(1, self.graph.model.horizon + 1):
            rank, reps = self.level(t)
            point.append(count + rank)
            options.append(reps)
            count += len(reps)
        return np.concatenate(point), np.concatenate(options)


def task_credit_assignment_length(
    model: TabularPOMDP,
    *,
    max_policies: int = 16,
    seed: int = 0,
    graph: BeliefGraph | None = None,
    Q: np.ndarray | None = None,
) -> CreditResult:
    """``c^M`` (Def. 2.B) over deterministic optimal policies whose tie-breaks are functions of
    ``(t, b_t)`` (all of them when there are at most ``max_policies``, else the lowest-index
    tie-break and random ones drawn with ``seed``), stopping once one attains the lower bound
    valid for all optimal policies. The first, in both cases, takes the lowest greedy action
    everywhere."""
    check_int("max_policies", max_policies, 1)
    graph = belief_graph(model) if graph is None else graph
    Q = optimal_q(graph) if Q is None else Q
    greedy = greedy_sets(Q)
    lower = _credit_lower_bound(graph, greedy)
    best = _credit_of_policy(graph, greedy, greedy.argmax(axis=1))
    points = _TiePoints(graph, greedy)
    if best[0] == lower:  # no optimal policy can do better
        total = points.count(max_policies)
        return CreditResult(best[0], best[1], lower, True, 1, total <= max_policies)
    point, reps = points.all()
    sizes = (reps >= 0).sum(axis=1)
    ties = np.flatnonzero(sizes > 1)
    total = tie_count(sizes[ties].tolist(), max_policies)
    searched = 1
    choice = np.zeros(len(reps), dtype=np.int64)
    for picks in itertools.islice(tie_breaks(sizes[ties], total, max_policies, seed), 1, None):
        searched += 1
        choice[ties] = picks
        c, witness = _credit_of_policy(graph, greedy, reps[point, choice[point]])
        if c < best[0]:
            best = (c, witness)
        if c == lower:
            break
    c, witness = best
    return CreditResult(c, witness, lower, lower == c, searched, total <= max_policies)


# --------------------------------------------------------------------------- the report
def analyze_scalable(
    model: TabularPOMDP,
    *,
    same_time: bool = True,
    include_final_observation: bool = True,
    max_policies: int = 16,
    max_nodes: int = MAX_NODES,
    max_pairs: int = MAX_PAIRS,
    max_classes: int = MAX_CLASSES,
) -> LengthReport:
    """The :class:`~memrl_core.lengths.results.LengthReport` of ``model`` by belief merging.

    ``policy_memory`` is ``min l_mem(pi*)`` of the brute force: the smallest ``n`` such that
    the greedy sets of every class of histories sharing a length-``n`` suffix have a common
    action (:func:`_policy_memory`; ``policy_memory_exact`` is False, and the value a lower
    bound, only if that needs more than ``max_classes`` suffix classes).
    """
    check_model(model)
    check_flag("same_time", same_time)
    check_flag("include_final_observation", include_final_observation)
    for name, value in (("max_policies", max_policies), ("max_nodes", max_nodes),
                        ("max_pairs", max_pairs), ("max_classes", max_classes)):
        check_int(name, value, 1)
    _check_same_time(same_time)
    graph = belief_graph(model, max_nodes)
    Q = optimal_q(graph)
    T = model.horizon
    greedy = greedy_sets(Q)
    t_obs = T if include_final_observation else T - 1
    searched = {
        "reward": _Quantity(lambda nodes: graph.rewards[nodes], _differ, T),
        "transition": _Quantity(lambda nodes: graph.law[graph.belief[nodes]], _differ, t_obs),
        "value": _Quantity(lambda nodes: Q[nodes], _differ, T),
        "policy": _Quantity(lambda nodes: greedy[nodes], _disjoint, T)}
    _search_pairs(graph, list(searched.values()), max_pairs)
    reward = _memory_result(graph, searched["reward"], "expected reward", True)
    transition = _memory_result(graph, searched["transition"], "next-observation law", True)
    value = _memory_result(graph, searched["value"], "value Q^pi", True)
    pairs = _memory_result(graph, searched["policy"], "greedy action set A*", False)
    policy = _policy_memory(graph, pairs, greedy, max_classes)
    credit = task_credit_assignment_length(model, max_policies=max_policies, graph=graph, Q=Q)
    optimal_return = float(graph.roots_prob @ Q[graph.level(1)].max(axis=1))
    details = {"reward_memory": reward, "transition_memory": transition,
               "policy_memory": policy, "value_memory": value, "credit_assignment": credit}
    return LengthReport(reward.length, transition.length, max(reward.length, transition.length),
                        policy.length, value.length, credit.length, credit.exact,
                        optimal_return, "scalable", details, policy.exact)
