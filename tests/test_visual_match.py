"""Passive Visual Match: phases, views, rewards, scripted references, errors (paper App. B)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import memrl_core.envs  # noqa: F401  (registers the ids)
from memrl_core.envs.scripted import (
    evaluate,
    run_episode,
    visual_match_memoryless,
    visual_match_oracle,
    walk_to_square,
)
from memrl_core.envs.three_phase import APPLE, FLOOR
from memrl_core.envs.visual_match import SQUARE_CELLS, PassiveVisualMatch

# The colours as the docstring specifies them (RGB), written out independently of the palette.
BEIGE, BLACK, GREY = (229, 149, 110), (25, 25, 25), (204, 204, 204)
TARGET_RGB = {0: (230, 40, 40), 1: (40, 90, 230), 2: (240, 210, 40)}  # red, blue, yellow


def expected_phase(t: int, l1: int, l2: int) -> int:
    """Phase after ``t`` actions: 1 for t < l1, 2 for t < l1 + l2, else 3."""
    return 1 if t < l1 else 2 if t < l1 + l2 else 3


def test_check_env_and_registration() -> None:
    made = gym.make("memrl/PassiveVisualMatch-v0", phase2_len=5, render_mode="rgb_array")
    check_env(made.unwrapped)  # unwrapped keeps the spec: the render modes are checked too
    env = gym.make("memrl/PassiveVisualMatch-v0", phase2_len=100)
    assert env.unwrapped.T == 15 + 100 + 15
    assert gym.make("memrl/PassiveVisualMatch-v0").unwrapped.T == 90  # default phase 2: 60
    assert env.observation_space == gym.spaces.Box(0, 255, (5, 5, 3), np.uint8)
    assert env.action_space == gym.spaces.Discrete(4)


def test_episode_length_and_phase_schedule() -> None:
    l1, l2, l3 = 3, 11, 8
    env = PassiveVisualMatch(l2, phase1_len=l1, phase3_len=l3)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=1)
    assert info["phase"] == 1 and info["t"] == 0
    for t in range(1, l1 + l2 + l3 + 1):
        obs, r, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert info["phase"] == expected_phase(t, l1, l2) and info["t"] == t
        assert terminated == (t == l1 + l2 + l3) and not truncated
        assert obs.shape == (5, 5, 3) and obs.dtype == np.uint8
        assert tuple(obs[2, 2]) == BEIGE  # the agent is always the centre pixel
    assert "success" in info
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_phase1_view_shows_the_target_colour_once_and_the_agent_cannot_move() -> None:
    env = PassiveVisualMatch(5)
    for seed in range(30):
        obs, info = env.reset(seed=seed)
        ring = [tuple(obs[r, c]) for r in range(1, 4) for c in range(1, 4) if (r, c) != (2, 2)]
        assert ring.count(TARGET_RGB[info["target"]]) == 1 and ring.count(BLACK) == 7
        outer = [tuple(obs[r, c]) for r in range(5) for c in range(5)
                 if not (1 <= r <= 3 and 1 <= c <= 3)]
        assert outer == [GREY] * 16
        for a in range(4):  # shut in: every move is blocked and pays nothing
            _, r, *_, info2 = env.step(a)
            assert (info2["row"], info2["col"]) == (info["row"], info["col"]) and r == 0.0


def test_target_and_square_order_are_uniform() -> None:
    env = PassiveVisualMatch(1)
    n = 600
    targets, orders = np.zeros(3), set()
    for seed in range(n):
        env.reset(seed=seed)
        targets[env.target] += 1
        orders.add(env.square_colours)
    tol = 4 * math.sqrt(n * (1 / 3) * (2 / 3))  # 4 binomial standard deviations
    assert np.all(np.abs(targets - n / 3) < tol)
    assert len(orders) == 6  # all permutations of the three colours occur


def test_oracle_succeeds_every_time_and_its_return_is_apples_plus_final() -> None:
    for lengths in [(15, 30, 15), (1, 1, 7)]:  # defaults-like and the minimum lengths
        env = PassiveVisualMatch(lengths[1], phase1_len=lengths[0], phase3_len=lengths[2])
        for seed in range(40):
            res = run_episode(env, visual_match_oracle, seed)
            assert res.success and res.length == sum(lengths)
            assert res.episode_return == pytest.approx(res.apples_eaten * 1.0 + 5.0)


def test_memoryless_policy_succeeds_at_chance() -> None:
    """Without the phase-1 colour, a fixed square is the target with probability 1/3."""
    env = PassiveVisualMatch(10)
    n = 300
    for square in (0, 2):
        res = evaluate(env, visual_match_memoryless(square), range(n))
        sd = math.sqrt((1 / 3) * (2 / 3) / n)  # binomial standard deviation of the rate
        assert abs(res["success"].mean() - 1 / 3) < 4 * sd  # tolerance: 4 sd = 0.109
        np.testing.assert_allclose(res["episode_return"],
                                   res["apples_eaten"] + 5.0 * res["success"])
        for seed in range(20):  # it really picks the square at its place, no other first
            run_episode(env, visual_match_memoryless(square), seed)
            assert env.chosen == env.square_colours[square]
    with pytest.raises(ValueError, match="square"):
        visual_match_memoryless(3)


def test_wrong_square_pays_nothing_and_removes_all_squares() -> None:
    env = PassiveVisualMatch(2, phase1_len=1, phase3_len=10)
    env.reset(seed=4)
    wrong = next(i for i, k in enumerate(env.square_colours) if k != env.target)
    for _ in range(3):  # phase 1 (1 step) and phase 2 (2 steps)
        env.step(0)
    assert env.phase == 3
    rewards, done = [], False
    while not done:
        action = walk_to_square(env, wrong) if env.chosen < 0 else 2
        _, r, done, _, info = env.step(action)
        rewards.append(r)
    assert sum(rewards) == 0.0 and not info["success"]
    assert info["chosen"] == env.square_colours[wrong]
    assert all(env.board[cell] == FLOOR for cell in SQUARE_CELLS)


def test_apple_room_layout_rewards_and_respawn() -> None:
    R = 5
    env = PassiveVisualMatch(40, phase1_len=1, respawn_time=R, num_apples=7)
    env.reset(seed=2)
    env.step(0)  # end of phase 1: the agent is placed in the apple room
    apples = np.argwhere(env.board == APPLE)
    assert len(apples) == 7
    # apple cells: interior of the walled 7 x 11 room, even row + col, not the start (5, 5)
    assert all(1 <= r <= 5 and 1 <= c <= 9 and (r + c) % 2 == 0 and (r, c) != (5, 5)
               for r, c in apples)
    eaten_at: dict[tuple[int, int], int] = {}
    for k in range(1, 41):
        before = env.apples_eaten
        _, reward, *_ = env.step(visual_match_oracle(env))
        ate = env.apples_eaten - before
        assert reward == pytest.approx(1.0 * ate) and ate in (0, 1)
        for cell, k0 in list(eaten_at.items()):
            if k == k0 + R:  # back on the board exactly R phase-2 steps after being eaten
                assert env.board[cell] == APPLE
                del eaten_at[cell]
            elif k0 <= k < k0 + R:
                assert env.board[cell] != APPLE
        if ate:
            eaten_at[env.pos] = k
    assert env.apples_eaten > 7  # respawned apples were eaten too


def test_same_seed_same_episode() -> None:
    a, b = PassiveVisualMatch(20), PassiveVisualMatch(20)
    actions = np.random.default_rng(3).integers(4, size=50)
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    assert np.array_equal(oa, ob)
    for act in actions:
        oa, ra, *_ = a.step(int(act))
        ob, rb, *_ = b.step(int(act))
        assert np.array_equal(oa, ob) and ra == rb


def test_render_map_and_view() -> None:
    env = PassiveVisualMatch(5, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    img = env.render()
    assert img.shape == (7 * 16, 11 * 16, 3) and img.dtype == np.uint8
    # the view is outlined in white: agent at (2, 5), view rows 0..4, cols 3..7
    assert tuple(img[0, 3 * 16]) == (255, 255, 255) and tuple(img[5 * 16 - 1, 8 * 16 - 1]) == (
        255, 255, 255)
    assert tuple(img[2 * 16 + 8, 5 * 16 + 8]) == BEIGE
    assert np.array_equal(env.render_view(4)[::4, ::4], obs)
    assert PassiveVisualMatch(5).render() is None


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"phase1_len": 0}, ValueError, "phase1_len must be an integer >= 1"),
        ({"phase2_len": 0}, ValueError, "phase2_len must be an integer >= 1"),
        ({"phase3_len": 6}, ValueError, "phase3_len must be an integer >= 7"),
        ({"phase2_len": 2.5}, TypeError, "phase2_len"),
        ({"phase2_len": "60"}, TypeError, "phase2_len"),
        ({"phase1_len": True}, TypeError, "phase1_len"),
        ({"num_apples": 0}, ValueError, r"num_apples must be an integer in \[1, 22\]"),
        ({"num_apples": 23}, ValueError, r"num_apples must be an integer in \[1, 22\]"),
        ({"apple_reward": 0.0}, ValueError, "apple_reward must be a finite number > 0"),
        ({"final_reward": float("nan")}, ValueError, "final_reward"),
        ({"respawn_time": 0}, ValueError, "respawn_time must be an integer >= 1"),
        ({"render_mode": "human"}, ValueError, "render_mode"),
    ],
)
def test_bad_input_is_rejected(kwargs: dict, error: type, words: str) -> None:
    with pytest.raises(error, match=words):
        PassiveVisualMatch(**{"phase2_len": 10, **kwargs})


def test_bad_actions_are_rejected() -> None:
    env = PassiveVisualMatch(5)
    env.reset(seed=0)
    for bad in (4, -1, 1.5):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
