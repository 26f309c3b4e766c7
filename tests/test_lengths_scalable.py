"""Belief merging (memrl_core.lengths.scalable) agrees with brute force wherever both run, and
reaches horizons brute force cannot."""

import numpy as np
import pytest

from memrl_core.lengths import (
    ModelTooLargeError,
    TabularPOMDP,
    analyze,
    boat_mdp,
    random_pomdp,
    suffix,
)
from memrl_core.lengths.model import history_time
from memrl_core.lengths.scalable import analyze_scalable, belief_graph
from memrl_core.lengths.tasks import active_tmaze, passive_tmaze

FIELDS = ("reward_memory", "transition_memory", "memory", "policy_memory", "value_memory",
          "credit_assignment")


def _same_report(model: TabularPOMDP, **readings) -> None:
    exact = analyze(model, method="exact", **readings)
    fast = analyze(model, method="scalable", **readings)
    assert [getattr(exact, f) for f in FIELDS] == [getattr(fast, f) for f in FIELDS]
    assert fast.optimal_return == pytest.approx(exact.optimal_return)
    assert fast.credit_assignment_exact == exact.credit_assignment_exact


@pytest.mark.parametrize(("T", "active"), [(3, False), (5, False), (5, True), (6, True)])
def test_agrees_with_brute_force_on_tmazes(T, active):
    _same_report(active_tmaze(T) if active else passive_tmaze(T))


@pytest.mark.parametrize("final", [True, False])
def test_agrees_with_brute_force_on_the_final_observation_reading(final):
    _same_report(active_tmaze(5), include_final_observation=final)


def test_agrees_with_brute_force_on_the_boat_mdp():
    _same_report(boat_mdp(6))
    assert analyze(boat_mdp(6), method="scalable").credit_assignment == 2


def test_agrees_with_brute_force_on_40_random_pomdps():
    for seed in range(40):
        _same_report(random_pomdp(1000 + seed, 3, 2, 2, 4))


def test_agrees_with_brute_force_on_random_mdps():
    for seed in range(10):
        base = random_pomdp(seed, 4, 2, 4, 4)
        _same_report(TabularPOMDP(base.P, np.eye(4), base.R, base.b0, 4))


def test_witnesses_share_the_suffix_and_differ():
    """Each witness of length n: two histories of one step t with equal length-(n-1) suffixes
    whose brute-force quantity differs (checked with the model's own Bayes filter)."""
    model = active_tmaze(7)
    report = analyze_scalable(model)
    for name in ("reward_memory", "transition_memory"):
        w = report.details[name].witness
        h1, h2 = w.histories
        assert history_time(h1) == history_time(h2)
        assert suffix(h1, w.n) == suffix(h2, w.n) and h1 != h2
        t = history_time(h1)
        b1, b2 = model.belief(h1), model.belief(h2)
        if name == "reward_memory":
            r = model.reward_table[t - 1][:, w.action]
            assert b1 @ r != pytest.approx(b2 @ r)
        else:
            p1 = b1 @ model.P[:, w.action] @ model.O
            p2 = b2 @ model.P[:, w.action] @ model.O
            assert not np.allclose(p1, p2)


@pytest.mark.parametrize("T", [30])
def test_tmazes_beyond_brute_force(T):
    """The hand derivations of the exact tests at a horizon with ~4^(T-1) histories."""
    p = analyze(passive_tmaze(T), method="scalable")
    assert (p.reward_memory, p.transition_memory, p.policy_memory, p.credit_assignment) == (
        T, T, T, 1)
    a = analyze(active_tmaze(T), method="scalable")
    assert (a.memory, a.policy_memory, a.credit_assignment) == (T, T - 1, T)
    assert a.credit_assignment_exact


def test_auto_method_switches_to_the_scalable_one():
    assert analyze(passive_tmaze(12)).method == "scalable"
    assert analyze(passive_tmaze(3)).method == "exact"


def test_too_large_belief_graph_names_the_sampled_estimator():
    with pytest.raises(ModelTooLargeError, match="memrl_core.lengths.estimate"):
        belief_graph(random_pomdp(0, 6, 3, 3, 8), max_nodes=50)


def test_cross_step_comparison_is_left_to_brute_force():
    with pytest.raises(ValueError, match="memrl_core.lengths.exact"):
        analyze(passive_tmaze(3), method="scalable", same_time=False)
