"""Passive and Active T-Mazes against the paper's Examples 1 and 2, worked by hand."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import memrl_core  # noqa: F401  (registers the envs)
from memrl_core.envs import ActiveTMaze, ActiveTMazeVectorEnv, PassiveTMaze, PassiveTMazeVectorEnv
from memrl_core.envs.tmaze_policies import (
    MarkovianPolicy,
    OptimalPolicy,
    RandomPolicy,
    WorstPolicy,
    episode_returns,
)

L_, R_, U_, D_ = 0, 1, 2, 3
PASSIVE_T = [2, 3, 5, 20, 101]
ACTIVE_T = [4, 5, 20, 101]


def rollout(env: gym.Env, actions: list[int], seed: int):
    obs, info = env.reset(seed=seed)
    observations, rewards = [obs], []
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        observations.append(obs)
        rewards.append(r)
    return np.array(observations), np.array(rewards), terminated, truncated, info


def goal_seed(env: gym.Env, goal: int) -> int:
    """A seed whose episode has the wanted goal (0 = G1 up, 1 = G2 down)."""
    return next(s for s in range(100) if env.reset(seed=s)[1]["goal"] == goal)


@pytest.mark.parametrize("env_id", sorted(i for i in gym.registry if i.startswith("memrl/")))
def test_check_env_on_every_registered_id(env_id, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    env = gym.make(env_id)
    # the render check opens every render mode; "human" needs a display, which CI has not
    headless = "human" not in env.metadata.get("render_modes", [])
    check_env(env.unwrapped, skip_render_check=not headless)


def test_passive_hand_worked_episodes():
    env = PassiveTMaze(T=3)  # L = 2: O at x=0, corridor x=1, J at x=2
    obs, rew, term, trunc, info = rollout(env, [R_, R_, U_], goal_seed(env, 0))
    # o1 = O showing G1, o2 = N, o3 = J, o4 = the G1 cell
    np.testing.assert_array_equal(obs, [[0, 1], [0, 0], [1, 0], [1, 1]])
    np.testing.assert_array_equal(rew, [0, 0, 1])
    assert term and not trunc and info["success"]
    # left into the wall, then right: x2 = 0 < 1 and x3 = 1 < 2, two penalties of 1/(T-1)
    obs, rew, term, _, info = rollout(env, [L_, R_, U_], goal_seed(env, 0))
    np.testing.assert_allclose(rew, [-0.5, -0.5, 0.0])
    assert term and not info["success"] and (info["x"], info["y"]) == (1, 0)


def test_active_hand_worked_episodes():
    env = ActiveTMaze(T=4)  # L = 2: O at x=0, S at x=1, J at x=2
    obs, rew, term, _, info = rollout(env, [L_, R_, R_, D_], goal_seed(env, 1))
    np.testing.assert_array_equal(obs, [[0, 0], [0, -1], [0, 0], [1, 0], [1, -1]])
    np.testing.assert_array_equal(rew, [0, 0, 0, 1])
    assert term and info["success"]
    # right at once: never penalised (x_{t+1} >= t-1), but blind at the junction
    obs, rew, _, _, info = rollout(env, [R_, U_, L_, L_], goal_seed(env, 1))
    np.testing.assert_array_equal(rew, [0, 0, 0, 0])
    assert (info["x"], info["y"]) == (2, 1) and not info["success"]
    # always left: penalties at t = 2 and 3 only (R_1 = 0), each 1/(T-2)
    _, rew, _, _, _ = rollout(env, [L_] * 4, 0)
    np.testing.assert_allclose(rew, [0, -0.5, -0.5, 0])


@pytest.mark.parametrize(
    ("active", "T"), [(False, T) for T in PASSIVE_T] + [(True, T) for T in ACTIVE_T]
)
def test_reference_policy_returns(active, T):
    env = (ActiveTMazeVectorEnv if active else PassiveTMazeVectorEnv)(num_envs=2000, T=T)
    assert np.all(episode_returns(env, OptimalPolicy(active), seed=0) == 1.0)
    np.testing.assert_allclose(episode_returns(env, WorstPolicy(), seed=0), -1.0, atol=1e-12)
    markov = episode_returns(env, MarkovianPolicy(), seed=0)
    env.reset(seed=0)
    goals = env._goal.copy()
    np.testing.assert_allclose(markov, (goals == 0).astype(float), atol=1e-12)
    # 2000 fair coins: standard error 0.011; 4 standard errors
    assert abs(markov.mean() - 0.5) < 0.045


def test_vector_env_replays_single_envs():
    n, T, seed = 6, 7, 123
    for single_cls, vec_cls in [(PassiveTMaze, PassiveTMazeVectorEnv),
                                (ActiveTMaze, ActiveTMazeVectorEnv)]:
        actions = np.random.default_rng(0).integers(0, 4, size=(T, n))
        vec = vec_cls(num_envs=n, T=T)
        obs_v, _ = vec.reset(seed=seed)
        traj_v = [obs_v]
        rew_v = []
        for t in range(T):
            obs_v, r, term, trunc, infos = vec.step(actions[t])
            traj_v.append(obs_v)
            rew_v.append(r)
        assert term.all() and not trunc.any()
        for i in range(n):
            obs_s, rew_s, _, _, info = rollout(single_cls(T=T), list(actions[:, i]), seed + i)
            np.testing.assert_array_equal(np.array(traj_v)[:, i], obs_s)
            np.testing.assert_array_equal(np.array(rew_v)[:, i], rew_s)
            assert infos["success"][i] == info["success"]
        # NEXT_STEP autoreset: the following step restarts every maze with reward 0
        obs_v, r, term, _, infos = vec.step(np.zeros(n, dtype=np.int64))
        assert not term.any() and (r == 0).all() and (infos["t"] == 0).all()
        np.testing.assert_array_equal(infos["x"], vec.k)


def test_make_vec_uses_the_numpy_batch():
    vec = gym.make_vec("memrl/ActiveTMaze-v0", num_envs=3, T=9)
    assert isinstance(vec, ActiveTMazeVectorEnv) and vec.T == 9 and vec.L == 7


def test_determinism_same_seed_same_trajectory():
    env = gym.make("memrl/PassiveTMaze-v0", T=15)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        policy, traj = RandomPolicy(seed=3), [obs]
        for _ in range(15):
            obs, r, *_ = env.step(int(policy(obs[None])[0]))
            traj.append(np.append(obs, r))
        runs.append(np.concatenate(traj))
    np.testing.assert_array_equal(runs[0], runs[1])
    goals = {env.reset(seed=s)[1]["goal"] for s in range(20)}
    assert goals == {0, 1}


@pytest.mark.parametrize(("cls", "bad_T"), [(PassiveTMaze, 1), (ActiveTMaze, 3), (PassiveTMaze, 0)])
def test_too_small_horizon_is_rejected(cls, bad_T):
    with pytest.raises(ValueError, match=r"T must be an integer >= \d"):
        cls(T=bad_T)


@pytest.mark.parametrize("bad_T", [2.5, "5", True, None])
def test_non_integer_horizon_is_rejected(bad_T):
    with pytest.raises(TypeError, match="T must be an integer"):
        PassiveTMaze(T=bad_T)


@pytest.mark.parametrize("bad_action", [4, -1, 1.5, "L"])
def test_bad_action_is_rejected(bad_action):
    env = PassiveTMaze(T=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an integer in"):
        env.step(bad_action)


def test_step_outside_an_episode_is_rejected():
    env = ActiveTMaze(T=4)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for _ in range(4):
        env.step(1)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(1)
    vec = PassiveTMazeVectorEnv(num_envs=2, T=3)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros(2, dtype=np.int64))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="actions must"):
        vec.step(np.array([0, 7]))


def test_renderings():
    env = ActiveTMaze(T=6, render_mode="ansi")  # L = 4
    env.reset(seed=goal_seed(env, 0))
    assert env.render() == "    G\nO@..J\n    g\n"
    env = PassiveTMaze(T=4, render_mode="rgb_array")  # L = 3, cells of 16 px
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (48, 64, 3) and img.dtype == np.uint8
    assert (img[24, 8] == 0).all()  # the agent (black) at x = 0 on the middle row
    assert tuple(img[24, 56]) == (240, 200, 60)  # the junction (yellow) at x = 3
    with pytest.raises(ValueError, match="render_mode"):
        PassiveTMaze(T=4, render_mode="human")
