"""TabularPOMDP validation and the paper's history conventions (Sec. 2 and its footnote)."""

import numpy as np
import pytest

from memrl_core.lengths import TabularPOMDP, random_pomdp, suffix
from memrl_core.lengths.model import history_time


def _arrays(S: int = 2, A: int = 2, Ob: int = 2):
    P = np.full((S, A, S), 1.0 / S)
    O = np.full((S, Ob), 1.0 / Ob)  # noqa: E741
    return P, O, np.zeros((S, A)), np.full(S, 1.0 / S)


def test_valid_model_attributes_and_expected_reward():
    P, O, _, b0 = _arrays(  # noqa: E741
        S=3, A=2, Ob=4)
    R = np.zeros((3, 2, 3))
    R[1, 0, 2] = 6.0  # reward 6 when s=1, a=0 lands in s'=2, which has probability 1/3
    m = TabularPOMDP(P, O, R, b0, horizon=5, gamma=0.9)
    assert (m.num_states, m.num_actions, m.num_obs, m.horizon, m.gamma) == (3, 2, 4, 5, 0.9)
    assert m.expected_reward(1, 1, 0) == pytest.approx(2.0)
    assert m.expected_reward(5, 1, 1) == 0.0
    assert m.reward_table.shape == (5, 3, 2)


def test_rewards_of_next_states_are_expected_at_every_step():
    """r̄_t(s, a) = sum_s' P(s' | s, a) R_t(s, a, s'), by hand, whether or not R depends on t:
    from s = 1 with a = 0 the next state is 2 with probability 1/3."""
    P, O, _, b0 = _arrays(S=3, A=2, Ob=2)  # noqa: E741
    R = np.zeros((3, 2, 3))
    R[1, 0, 2] = 6.0
    m = TabularPOMDP(P, O, R, b0, horizon=4)
    assert [m.expected_reward(t, 1, 0) for t in (1, 2, 3, 4)] == pytest.approx([2.0] * 4)
    by_step = np.zeros((4, 3, 2, 3))
    by_step[:, 1, 0, 2] = [3.0, 6.0, 0.0, 9.0]
    m = TabularPOMDP(P, O, by_step, b0, horizon=4, reward_layout="TSAS")
    assert [m.expected_reward(t, 1, 0) for t in (1, 2, 3, 4)] == pytest.approx([1, 2, 0, 3])


def test_time_dependent_reward_index_zero_is_t_equals_one():
    P, O, _, b0 = _arrays()  # noqa: E741
    R = np.zeros((3, 2, 2))
    R[2] = 1.0  # only the last step t = T = 3 pays
    m = TabularPOMDP(P, O, R, b0, horizon=3)
    assert [m.expected_reward(t, 0, 0) for t in (1, 2, 3)] == [0.0, 0.0, 1.0]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a["P"].__setitem__((1, 0, 0), 0.4), r"P\[1, 0, :\] sums to 0.9"),
        (lambda a: a["O"].__setitem__((0, 0), -0.5), r"O\[0, 0\] = -0.5 is negative"),
        (lambda a: a.__setitem__("b0", np.array([0.2, 0.2])), r"b0 sums to 0.4"),
        (lambda a: a.__setitem__("P", np.ones((2, 2))), r"P must have shape \(S, A, S\)"),
        (lambda a: a.__setitem__("O", np.ones((3, 2))), r"O must have shape \(S=2, Ob\)"),
        (lambda a: a.__setitem__("R", np.zeros((2, 3))), r"R must have shape"),
        (lambda a: a.__setitem__("horizon", 0), r"horizon must be an integer >= 1"),
        (lambda a: a.__setitem__("gamma", 1.5), r"gamma must lie in \[0, 1\]"),
    ],
)
def test_bad_models_are_rejected_with_the_array_and_index(change, message):
    P, O, R, b0 = _arrays()  # noqa: E741
    args = {"P": P, "O": O, "R": R, "b0": b0, "horizon": 3, "gamma": 1.0}
    change(args)
    with pytest.raises(ValueError, match=message):
        TabularPOMDP(**args)


def test_suffix_conventions_of_the_paper():
    h = (7, 0, 8, 1, 9)  # o_1=7, a_1=0, o_2=8, a_2=1, o_3=9: t = 3
    assert history_time(h) == 3
    assert suffix(h, 0) == ()  # empty suffix
    assert suffix(h, 1) == (9,)  # h_{t:t} = o_t
    assert suffix(h, 2) == (8, 1, 9)  # two observations, one action
    assert suffix(h, 3) == h and suffix(h, 10) == h  # n >= t: the full history


def test_belief_is_bayes_rule_on_a_two_state_example():
    # Two states; o=0 is seen w.p. 0.8 in s=0 and 0.3 in s=1; the state never changes.
    P = np.stack([np.eye(2), np.eye(2)], axis=1)
    O = np.array([[0.8, 0.2], [0.3, 0.7]])  # noqa: E741
    m = TabularPOMDP(P, O, np.zeros((2, 2)), [0.5, 0.5], horizon=3)
    # P(s=0 | o=0, o=0) = 0.5*0.64 / (0.5*0.64 + 0.5*0.09)
    assert m.belief((0, 1, 0))[0] == pytest.approx(0.64 / 0.73)
    with pytest.raises(ValueError, match="not a valid action"):
        m.belief((0, 5, 0))


def test_random_pomdp_is_reproducible_and_valid():
    a, b = random_pomdp(3, 4, 2, 3, 5), random_pomdp(3, 4, 2, 3, 5)
    assert np.array_equal(a.P, b.P) and np.array_equal(a.O, b.O)
    assert np.allclose(a.P.sum(axis=2), 1) and a.horizon == 5


def test_a_ragged_array_is_named_in_one_line():
    with pytest.raises(ValueError, match=r"^P must be an array of numbers of one regular "
                                         r"shape; its rows have different lengths$"):
        TabularPOMDP([[[1, 0], [1]], [[0, 1], [0, 1]]], np.eye(2), np.zeros((2, 2)), [1, 0], 2)


def test_a_reward_whose_shape_fits_two_layouts_needs_the_keyword():
    """T = S = A = 2: a 3-axis R is both R[s, a, s'] and R[t - 1, s, a]."""
    P, O, _, b0 = _arrays()  # noqa: E741
    R = np.zeros((2, 2, 2))
    R[1, 0, 0] = 4.0
    with pytest.raises(ValueError, match="reward_layout='SAS' or 'TSA'"):
        TabularPOMDP(P, O, R, b0, horizon=2)
    timed = TabularPOMDP(P, O, R, b0, horizon=2, reward_layout="TSA")
    # read as R[t - 1, s, a]: only t = 2, s = 0, a = 0 pays 4
    assert [timed.expected_reward(t, 0, 0) for t in (1, 2)] == [0.0, 4.0]
    assert timed.expected_reward(2, 1, 0) == 0.0
    # read as R[s, a, s']: s = 1, a = 0 pays 4 on landing in s' = 0, which has probability 1/2
    by_next = TabularPOMDP(P, O, R, b0, horizon=2, reward_layout="SAS")
    assert [by_next.expected_reward(t, 1, 0) for t in (1, 2)] == [2.0, 2.0]
    with pytest.raises(ValueError, match=r"R must have shape \(2, 2\) for reward_layout='SA'"):
        TabularPOMDP(P, O, R, b0, horizon=2, reward_layout="SA")
    with pytest.raises(ValueError, match="reward_layout must be one of"):
        TabularPOMDP(P, O, R, b0, horizon=2, reward_layout="ST")
