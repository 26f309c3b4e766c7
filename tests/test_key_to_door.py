"""Key-to-Door: key, door, apples, the greedy reference, errors (paper Sec. 5.2, App. B)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import memrl_core.envs  # noqa: F401  (registers the ids)
from memrl_core.envs.key_to_door import KeyToDoor
from memrl_core.envs.scripted import key_to_door_greedy, key_to_door_oracle, run_episode
from memrl_core.envs.three_phase import DOOR, KEY

BEIGE = (229, 149, 110)
DOOR_AT, DOOR_START = (1, 5), (3, 5)  # from the room drawn in the module docstring


def test_check_env_and_registration() -> None:
    made = gym.make("memrl/KeyToDoor-v0", phase2_len=5, render_mode="rgb_array")
    check_env(made.unwrapped)
    env = gym.make("memrl/KeyToDoor-v0", phase2_len=500)
    assert env.unwrapped.T == 530  # the paper's Table 1 horizon for credit-assignment 500
    assert env.observation_space == gym.spaces.Box(0, 255, (5, 5, 3), np.uint8)
    assert env.action_space == gym.spaces.Discrete(4)


def test_episode_length_and_phases() -> None:
    l1, l2, l3 = 9, 7, 4
    env = KeyToDoor(l2, phase1_len=l1, phase3_len=l3)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    for t in range(1, l1 + l2 + l3 + 1):
        obs, _, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert info["phase"] == (1 if t < l1 else 2 if t < l1 + l2 else 3)
        assert terminated == (t == l1 + l2 + l3) and not truncated
        assert tuple(obs[2, 2]) == BEIGE


def test_oracle_always_opens_the_door_even_at_the_minimum_lengths() -> None:
    """Phase 1 of 8 steps suffices for the farthest key (a start corner to the opposite top
    corner: 4 rows up and 4 columns across, 8 steps), phase 3 of 2 for the door."""
    env = KeyToDoor(3, phase1_len=8, phase3_len=2)
    farthest = 0
    for seed in range(300):
        env.reset(seed=seed)
        start = (env.pos[0], env.pos[1])
        farthest = max(farthest, abs(start[0] - env.key_cell[0]) + abs(start[1] - env.key_cell[1]))
        res = run_episode(env, key_to_door_oracle, seed)
        assert res.success and res.length == 13
        assert res.episode_return == pytest.approx(res.apples_eaten + 5.0)
    assert farthest == 8  # the worst-case layout was among the seeds


def test_greedy_reference_never_succeeds_and_misses_exactly_the_final_reward() -> None:
    env = KeyToDoor(40)
    for seed in range(40):
        oracle = run_episode(env, key_to_door_oracle, seed)
        greedy = run_episode(env, key_to_door_greedy, seed)
        assert not greedy.success and greedy.episode_return == pytest.approx(greedy.apples_eaten)
        # same layout, same apple-eating in phase 2: the returns differ by the door's 5.0
        assert oracle.apples_eaten == greedy.apples_eaten
        assert oracle.episode_return - greedy.episode_return == pytest.approx(5.0)


def test_key_pickup_and_door() -> None:
    env = KeyToDoor(2, phase1_len=15, phase3_len=5)
    _, info = env.reset(seed=5)
    key = env.key_cell
    assert env.board[key] == KEY and not info["has_key"]
    while not env.has_key:
        _, r, *_, info = env.step(key_to_door_oracle(env))
        assert r == 0.0  # the key pays nothing
    assert (info["row"], info["col"]) == key and info["has_key"] and env.board[key] != KEY
    while env.phase != 3:
        env.step(key_to_door_oracle(env))
    assert env.pos == DOOR_START and env.board[DOOR_AT] == DOOR
    phase3 = []
    done = False
    while not done:
        _, r, done, _, info = env.step(key_to_door_oracle(env))
        phase3.append(r)
    assert phase3.count(5.0) == 1 and sum(phase3) == 5.0  # paid once
    assert info["success"] and info["door_open"] and not info["has_key"]
    assert (info["row"], info["col"]) == DOOR_AT


def test_door_is_a_wall_without_the_key() -> None:
    env = KeyToDoor(1, phase1_len=8, phase3_len=6)
    env.reset(seed=0)
    for _ in range(9):
        env.step(1)  # phase 1 pressing right: from the bottom rows the key is never reached
    assert env.phase == 3 and not env.has_key
    rewards = [env.step(2)[1] for _ in range(6)]  # keep walking up into the door
    assert env.pos == (DOOR_AT[0] + 1, DOOR_AT[1]) and sum(rewards) == 0.0
    assert env.board[DOOR_AT] == DOOR


def test_holding_the_key_is_not_observed() -> None:
    """Oracle (with key) and greedy (without) see the same phase-2 and phase-3 pixels until
    the door: the key is memory, not observation."""
    a, b = KeyToDoor(25), KeyToDoor(25)
    a.reset(seed=9)
    b.reset(seed=9)
    while a.phase == 1:
        a.step(key_to_door_oracle(a))
        b.step(key_to_door_greedy(b))
    assert a.has_key and not b.has_key
    while a.phase == 2:
        oa, ra, *_ = a.step(key_to_door_oracle(a))
        ob, rb, *_ = b.step(key_to_door_greedy(b))
        assert np.array_equal(oa, ob) and ra == rb


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"phase1_len": 7}, ValueError, "phase1_len must be an integer >= 8"),
        ({"phase2_len": 0}, ValueError, "phase2_len must be an integer >= 1"),
        ({"phase3_len": 1}, ValueError, "phase3_len must be an integer >= 2"),
        ({"phase2_len": 60.0}, TypeError, "phase2_len"),
        ({"num_apples": 30}, ValueError, "num_apples"),
        ({"final_reward": -5.0}, ValueError, "final_reward must be a finite number > 0"),
    ],
)
def test_bad_input_is_rejected(kwargs: dict, error: type, words: str) -> None:
    with pytest.raises(error, match=words):
        KeyToDoor(**{"phase2_len": 10, **kwargs})
