"""The predictive estimator on rollouts whose memory lengths are known by hand (cue chains, a
memoryless env with noisy rewards, CartPole with and without its velocities) and by the exact
calculators (the Passive T-Maze); bad arguments get errors naming them."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from cue_chains import last_step_cue, noisy_memoryless, reward_cue, transition_cue

from memrl_core.envs.tmaze_policies import TMazeProbe
from memrl_core.lengths import predictive, reward_memory_length, transition_memory_length
from memrl_core.lengths.predictive import predictive_memory_lengths
from memrl_core.lengths.tasks import active_tmaze, passive_tmaze

FAST = {"progress": False}  # the default 800 training steps


@pytest.mark.parametrize(("rollouts", "lengths"), [
    *[(reward_cue(k, 1500, 5, seed=k), (k, 0)) for k in (1, 2, 3)],
    *[(transition_cue(k, 1000, 5, seed=k), (0, k)) for k in (1, 2, 3)],
    (noisy_memoryless(1000, 5, seed=0), (0, 0)),
], ids=["reward-1", "reward-2", "reward-3", "transit-1", "transit-2", "transit-3",
        "memoryless"])
def test_known_chains(rollouts, lengths):
    est = predictive_memory_lengths(rollouts, ks=[0, 1, 2, 3, 4, 5], **FAST)
    assert (est.reward_memory, est.transition_memory) == lengths
    assert est.covers_history and "an estimate, not a bound" in est.summary


@pytest.mark.parametrize(("env_id", "build", "active"),
                         [("memrl/PassiveTMaze-v0", passive_tmaze, False),
                          ("memrl/ActiveTMaze-v0", active_tmaze, True)])
def test_tmazes_against_the_exact_calculators(env_id, build, active):
    """Under the probe the dependences that make the exact lengths are frequent, and the
    last step, where both lie, is compared apart from the others: both lengths are found."""
    T = 6
    est = predictive_memory_lengths(env_id, env_kwargs={"T": T}, episodes=1000,
                                    policy=TMazeProbe(T, active), **FAST)
    model = build(T)
    assert est.reward_memory == reward_memory_length(model).length
    assert est.transition_memory == transition_memory_length(model).length


def test_a_dependence_at_one_step_is_found_at_that_step():
    """The chain's mean reward reads o_{T-2} at the last step only (``last_step_cue``): in
    the average over all steps the dependence is within the tolerance, at t = T it is not."""
    r = last_step_cue(3, 1500, 12, share=0.6, seed=1)
    ks = [0, 1, 2, 3, 4]
    assert predictive_memory_lengths(r, ks=ks, time_groups=1, **FAST).reward_memory < 3
    est = predictive_memory_lengths(r, ks=ks, **FAST)
    assert est.reward_memory == 3
    assert est.reward.worst[2] == (12, 12)  # k = 2 falls short at t = T


def _positions(env):
    """CartPole showing only the cart position and the pole angle."""
    return gym.wrappers.TransformObservation(env, lambda o: o[[0, 2]],
                                             gym.spaces.Box(-np.inf, np.inf, (2,)))


@pytest.mark.parametrize(("occlude", "m_transit"), [(False, 1), (True, 2)])
def test_cartpole_with_and_without_velocities(occlude, m_transit):
    """CartPole's Euler step: x_{t+1} = x_t + tau v_t, v_{t+1} = v_t + tau acc(state, a_t)
    (the same for the angle). With the full state observed, o_{t+1} is a function of o_t and
    a_t: m_transit = 1. Seeing positions only, v_{t-1} = (x_t - x_{t-1}) / tau and v_t = v_{t-1}
    + tau acc(o_{t-1}, velocities_{t-1}, a_{t-1}), so o_{t+1} is a function of h_{t-1:t}:
    m_transit = 2 (one observation does not give the velocity). The reward is 1 at every
    step: m_reward = 0."""
    env = gym.make("CartPole-v1")
    est = predictive_memory_lengths(_positions(env) if occlude else env, episodes=200,
                                    ks=[0, 1, 2, 3], **FAST)
    assert est.reward is None and est.reward_memory == 0
    assert est.transition_memory == m_transit


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"ks": [2, 1]}, ValueError, "ks must be distinct and increasing"),
    ({"ks": "12"}, TypeError, "ks must be None or a non-empty list"),
    ({"ks": [-1, 0]}, ValueError, "ks\\[0\\] must be an integer in \\[0, "),
    ({"tolerance": -0.1}, ValueError, "tolerance must be a finite number >= 0"),
    ({"confidence": 1.5}, ValueError, "confidence must be a finite number in \\(0, 1\\)"),
    ({"test_fraction": 0}, ValueError, "test_fraction must be a finite number in \\(0, 1\\)"),
    ({"train_steps": 0}, ValueError, "train_steps must be an integer in \\[1, "),
    ({"time_groups": 0}, ValueError, "time_groups must be an integer in \\[1, "),
])
def test_bad_arguments_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        predictive_memory_lengths(noisy_memoryless(10, 3, seed=0), **kwargs)


def test_the_stacked_fits_are_the_fits_of_each_window_alone():
    """The windows' MLPs train together, each on its own columns of the longest window's
    inputs. Those columns are the window's own inputs, and each stacked fit follows the plain
    loop of one MLP: the same initial weights under its seed, the same batches and Adam steps,
    so the held-out losses agree to float rounding."""
    r = noisy_memoryless(200, 5, seed=0)
    obs_table, _ = predictive._tables(r)
    groups = predictive._time_groups(r, 16)
    ks, steps, seeds = [0, 1, 3], 30, [7, 9, 11]
    x, cols = predictive._window_inputs(r, ks, obs_table, groups)
    y = torch.as_tensor(r.rewards, dtype=torch.float32)[:, None]
    train = torch.arange(r.steps) % 3 > 0
    stacked = predictive._fit_and_score(x, cols, y, train, 0, 16, steps, seeds)
    for k, c, seed, loss in zip(ks, cols, seeds, stacked, strict=True):
        alone, (own,) = predictive._window_inputs(r, [k], obs_table, groups)
        assert torch.equal(own, torch.arange(alone.shape[1]))
        assert torch.equal(x[:, c], alone)
        torch.manual_seed(seed)
        model = torch.nn.Sequential(torch.nn.Linear(alone.shape[1], 16), torch.nn.ReLU(),
                                    torch.nn.Linear(16, 16), torch.nn.ReLU(),
                                    torch.nn.Linear(16, 1))
        optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, steps)
        rows = torch.nonzero(train).squeeze(1)
        for _ in range(steps):
            batch = rows[torch.randint(len(rows), (256,))]
            optimiser.zero_grad()
            ((model(alone[batch]) - y[batch]) ** 2).sum(dim=1).mean().backward()
            optimiser.step()
            schedule.step()
        with torch.no_grad():
            assert torch.allclose(loss, ((model(alone) - y) ** 2).sum(dim=1), atol=1e-5)
