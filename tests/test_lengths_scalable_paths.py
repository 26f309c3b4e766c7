"""The parts of the belief-merging method one at a time, each against brute force or a fact
derived by hand: the graph that stores each belief once, the credit of one policy pushed
forward, the credit bound on optimal continuations only, the tie-breaks, the action
equivalence and the Helly check."""

import numpy as np
import pytest

from memrl_core.lengths import TabularPOMDP, analyze, random_pomdp
from memrl_core.lengths.exact import (
    TabularPolicy,
    _evaluate,
    _n_step_returns,
    _policy_table,
    credit_assignment_length,
    credit_lower_bound,
    history_tree,
)
from memrl_core.lengths.scalable import (
    _credit_lower_bound,
    _credit_of_policy,
    _distinct,
    _first_rows,
    _helly,
    belief_graph,
    optimal_q,
)
from memrl_core.lengths.tasks import active_tmaze, n_order_mdp, passive_tmaze
from memrl_core.lengths.ties import equivalent_actions, greedy_sets


@pytest.mark.parametrize("T", [2, 5, 40])
def test_passive_tmaze_graph_has_the_counted_nodes_and_beliefs(T):
    """By hand: o_1 tells the goal and every move is seen, so after t - 1 actions the belief
    is a point mass on (x, goal) with x in 0 .. t - 1: 2t nodes at step t, T(T + 1) in all,
    and 2T distinct beliefs (x in 0 .. T - 1 = L, two goals), each stored once."""
    graph = belief_graph(passive_tmaze(T))
    assert [len(graph.level(t)) for t in range(1, T + 1)] == [2 * t for t in range(1, T + 1)]
    assert graph.num_nodes == T * (T + 1)
    assert len(np.unique(graph.belief)) == 2 * T
    assert (graph.probs[graph.belief].max(axis=1) == 1.0).all()


def test_graph_nodes_are_the_beliefs_of_brute_force():
    """Each step's nodes are the distinct beliefs of brute force's histories of that step,
    and a node's history has the node's belief."""
    for seed in range(20):
        model = random_pomdp(300 + seed, 3, 2, 2, 4)
        tree = history_tree(model)
        graph = belief_graph(model)
        for t in range(1, model.horizon + 1):
            ids = tree.levels[t - 1]
            brute = {(tree.histories[i][-1], tuple(np.round(tree.beliefs[i], 9))) for i in ids}
            ours = set()
            for node in graph.level(t):
                b = np.zeros(model.num_states)
                k = graph.belief[node]
                np.add.at(b, graph.states[k], graph.probs[k])  # padding adds 0
                h = graph.history(int(node))
                assert np.allclose(model.belief(h), b)
                assert graph.node_of(h) == node
                ours.add((int(graph.obs[k]), tuple(np.round(b, 9))))
            assert ours == brute


def _lowest_greedy_policy(model: TabularPOMDP) -> TabularPolicy:
    """Brute force's optimal policy that takes the lowest greedy action everywhere."""
    tree = history_tree(model)
    greedy = greedy_sets(_evaluate(tree, None))
    eye = np.eye(model.num_actions)
    return TabularPolicy({h: eye[np.argmax(greedy[i])] for i, h in enumerate(tree.histories)})


@pytest.mark.parametrize("seeds, shape", [(range(60), (3, 3, 2, 4)), (range(30), (4, 2, 3, 4))])
def test_credit_of_a_policy_pushed_forward_is_brute_forces(seeds, shape):
    """c(pi) of the lowest-greedy policy: the forward sums of the scalable method against the
    backward n-step returns of brute force, at the witness history too."""
    for seed in seeds:
        model = random_pomdp(seed, *shape)
        graph = belief_graph(model)
        greedy = greedy_sets(optimal_q(graph))
        c, witness = _credit_of_policy(graph, greedy, greedy.argmax(axis=1))
        policy = _lowest_greedy_policy(model)
        assert c == credit_assignment_length(model, policy).length == witness.n
        tree = history_tree(model)
        G = _n_step_returns(tree, _policy_table(tree, policy))[tree.index[witness.history]]
        for k, row in witness.returns.items():
            assert np.allclose(row, G[:, k])


@pytest.mark.parametrize("shape", [(3, 3, 2, 4), (4, 2, 2, 5)])
def test_credit_bound_on_continuations_is_brute_forces(shape):
    """The bound valid for every optimal policy, from the DP on optimal continuations only,
    against brute force's DP over every history."""
    for seed in range(50):
        model = random_pomdp(seed, *shape)
        tree = history_tree(model)
        graph = belief_graph(model)
        assert _credit_lower_bound(graph, greedy_sets(optimal_q(graph))) == credit_lower_bound(
            tree, _evaluate(tree, None))


def test_credit_bound_of_the_active_tmaze_is_the_horizon():
    """By hand (Example 2): only the first step's left turn, which every optimal policy
    takes, is credited, and only by the final reward: Eq. (2) holds at n = T."""
    graph = belief_graph(active_tmaze(40))
    assert _credit_lower_bound(graph, greedy_sets(optimal_q(graph))) == 40


def test_tie_breaks_searched_as_brute_force_does():
    """The policies searched (how many, and whether all of them were) and c^M agree with
    brute force, whose optimal policies are enumerated independently."""
    for seed in range(60):
        model = random_pomdp(seed, 3, 3, 2, 3)
        fast = analyze(model, method="scalable", max_policies=4).details["credit_assignment"]
        exact = analyze(model, method="exact", max_policies=4).details["credit_assignment"]
        assert (fast.length, fast.lower_bound, fast.policies_searched, fast.complete_search) == (
            exact.length, exact.lower_bound, exact.policies_searched, exact.complete_search)


def test_memory_in_the_middle_of_the_horizon_agrees_with_brute_force():
    """Second-order MDPs: the reward and transition memory (at most 2) is found long before
    the last step, so the clash tests go back from the end over several blocks."""
    fields = ("reward_memory", "transition_memory", "policy_memory", "value_memory",
              "credit_assignment")
    for seed in range(8):
        model = n_order_mdp(2, 2, 2, 6, seed)
        fast, exact = analyze(model, method="scalable"), analyze(model, method="exact")
        assert [getattr(fast, f) for f in fields] == [getattr(exact, f) for f in fields]
        assert fast.reward_memory <= 2


def _two_state_model(rewards: np.ndarray, T: int = 2) -> TabularPOMDP:
    """Two states; actions 0 and 2 move alike (stay), action 1 swaps the state."""
    P = np.zeros((2, 3, 2))
    for s in (0, 1):
        P[s, 0, s] = P[s, 2, s] = P[s, 1, 1 - s] = 1.0
    return TabularPOMDP(P, np.eye(2), rewards, np.array([1.0, 0.0]), T)


def test_equivalent_actions_by_hand():
    """Actions 0 and 2 stay, 1 swaps: with equal rewards 0 and 2 are one class before the last
    step, and at the last step (successors no longer matter) all three are."""
    model = _two_state_model(np.zeros((2, 3)))
    options = np.ones((2, 3), dtype=bool)
    kept = equivalent_actions(model, np.array([1, 2]), np.array([[0, 1], [0, -1]]), options)
    assert kept.tolist() == [[True, True, False], [True, False, False]]
    close = _two_state_model(np.array([[0.0, 0.0, 1e-12], [0.0, 0.0, 0.0]]))
    assert equivalent_actions(close, [1], [[0]], [[True, False, True]]).tolist() == [
        [True, False, False]]
    apart = _two_state_model(np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 0.0]]))
    assert equivalent_actions(apart, [1], [[0]], [[True, False, True]]).tolist() == [
        [True, False, True]]


def test_same_successors_is_equality_of_the_rows_of_p():
    """Against the definition: the same support and the same probabilities to 12 digits.
    Action 2 differs from action 0 by 1e-14 (the same), action 1 differs except at s = 2."""
    P = np.zeros((3, 3, 3))
    P[:, 0] = [0.5, 0.5, 0.0]
    P[:, 2] = [0.5 + 1e-14, 0.5 - 1e-14, 0.0]
    P[:, 1] = [0.5, 0.25, 0.25]
    P[2, 1] = [0.5, 0.5, 0.0]
    model = TabularPOMDP(P, np.eye(3), np.zeros((3, 3)), np.eye(3)[0], 2)
    for s in range(3):
        for a in range(3):
            for b in range(3):
                expected = (np.array_equal(P[s, a] > 0, P[s, b] > 0)
                            and np.array_equal(np.round(P[s, a], 12), np.round(P[s, b], 12)))
                assert model.same_successors[s, a, b] == expected
    assert model.same_successors[:, 0, 2].all() and model.same_successors[:, 0, 1].tolist() == [
        False, False, True]


def _greedy_rows(sets: list[set[int]], A: int) -> np.ndarray:
    rows = np.zeros((len(sets), A), dtype=bool)
    for i, s in enumerate(sets):
        rows[i, list(s)] = True
    return rows


@pytest.mark.parametrize("A", [3, 9, 70])
def test_helly_check_by_hand(A):
    """{a, b}, {b, c}, {a, c} meet two by two but not all three (not Helly); nested sets are
    Helly; for any number of actions (several bytes, several 64-bit words per set)."""
    a, b, c = 0, A // 2, A - 1
    assert not _helly(_greedy_rows([{a, b}, {b, c}, {a, c}], A))
    assert _helly(_greedy_rows([{a}, {a, b}, {a, b, c}], A))
    assert _helly(_greedy_rows([{a, b}, {b, c}], A))


def test_distinct_and_first_rows():
    assert _distinct(np.array([3, 1, 3, 2, 1])).tolist() == [1, 2, 3]
    assert _distinct(np.zeros(0, dtype=np.int64)).tolist() == []
    rows = np.array([[1, 2], [0, 5], [1, 2], [0, 5], [4, 4]])
    assert _first_rows(rows).tolist() == [True, True, False, False, True]


@pytest.mark.parametrize("T", [100])
def test_tmazes_at_a_horizon_far_beyond_brute_force(T):
    """Examples 1 and 2 by hand (as in the exact tests): Passive m^M = l_mem = T, c^M = 1;
    Active m_transit = T, m_reward = l_mem = T - 1, c^M = T, exact."""
    p = analyze(passive_tmaze(T), method="scalable")
    assert (p.reward_memory, p.transition_memory, p.policy_memory, p.credit_assignment) == (
        T, T, T, 1)
    a = analyze(active_tmaze(T), method="scalable")
    assert (a.reward_memory, a.transition_memory, a.policy_memory, a.credit_assignment) == (
        T - 1, T, T - 1, T)
    assert a.credit_assignment_exact and a.policy_memory_exact
