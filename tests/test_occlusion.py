"""-P / -V occlusion wrappers: the hidden half is gone, spaces, index maps, errors (Sec. 5.3)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import memrl_core.envs  # noqa: F401  (registers the ids)
from memrl_core.envs.occlusion import (
    INDEX_MAPS,
    MUJOCO_TASKS,
    ObservationOcclusion,
    make_occluded,
    mujoco_available,
    occlusion_specs,
)
from memrl_core.envs.visual_match import PassiveVisualMatch

needs_mujoco = pytest.mark.skipif(not mujoco_available(), reason="mujoco/imageio not installed")


def test_pendulum_p_is_cos_sin_of_the_true_angle() -> None:
    env = gym.make("memrl/Pendulum-P-v0")
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        theta, _theta_dot = env.unwrapped.state
        assert obs.shape == (2,) and obs.dtype == np.float32
        np.testing.assert_allclose(obs, [np.cos(theta), np.sin(theta)], rtol=0, atol=1e-6)
        obs, *_ = env.step(rng.uniform(-2, 2, size=1).astype(np.float32))


def test_pendulum_p_carries_no_angular_velocity() -> None:
    """Two states with the same angle and different angular velocities look the same."""
    env = gym.make("memrl/Pendulum-P-v0")
    env.reset(seed=1)
    wrapper = env
    while not isinstance(wrapper, ObservationOcclusion):  # below make's own wrappers
        wrapper = wrapper.env
    views = []
    for theta_dot in (-7.0, 0.0, 3.5):
        env.unwrapped.state = np.array([0.7, theta_dot])
        views.append(wrapper.observation(env.unwrapped._get_obs()))
    assert all(np.array_equal(v, views[0]) for v in views)


def test_pendulum_v_is_the_true_angular_velocity() -> None:
    env = gym.make("memrl/Pendulum-V-v0")
    obs, _ = env.reset(seed=2)
    for _ in range(30):
        _theta, theta_dot = env.unwrapped.state
        assert obs.shape == (1,)
        np.testing.assert_allclose(obs, [theta_dot], rtol=0, atol=1e-6)
        obs, *_ = env.step(np.array([1.0], dtype=np.float32))


def test_pendulum_spaces() -> None:
    # Pendulum-v1: cos, sin in [-1, 1]; angular velocity in [-8, 8] (max_speed 8).
    p = gym.make("memrl/Pendulum-P-v0").observation_space
    v = gym.make("memrl/Pendulum-V-v0").observation_space
    assert p == gym.spaces.Box(np.array([-1, -1], np.float32), np.array([1, 1], np.float32))
    assert v == gym.spaces.Box(np.array([-8], np.float32), np.array([8], np.float32))
    assert gym.make("memrl/Pendulum-P-v0").spec.id == "memrl/Pendulum-P-v0"


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
@pytest.mark.parametrize("env_id", [s[0] for s in occlusion_specs()])
def test_check_env(env_id: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    check_env(gym.make(env_id), skip_render_check=True)


def test_registered_ids() -> None:
    ids = {s[0] for s in occlusion_specs()}
    assert {"memrl/Pendulum-P-v0", "memrl/Pendulum-V-v0"} <= ids
    if mujoco_available():
        assert len(ids) == 10
        assert {f"memrl/{t}-{p}-v0" for t in MUJOCO_TASKS for p in "PV"} <= ids
    assert ids <= set(gym.registry)


# Gymnasium v5 layouts: (number of qpos entries dropped from the front, P size, V size,
# whether the observed velocities are clipped to [-10, 10]), from the tasks' documentation.
MUJOCO_LAYOUT = {
    "HalfCheetah": (1, 8, 9, False),
    "Hopper": (1, 5, 6, True),
    "Walker2d": (1, 8, 9, True),
    "Ant": (2, 13, 14, False),
}


@needs_mujoco
@pytest.mark.parametrize("task", MUJOCO_TASKS)
def test_mujoco_p_and_v_are_qpos_and_qvel(task: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    drop, n_pos, n_vel, clipped = MUJOCO_LAYOUT[task]
    env_p, env_v = make_occluded(task, "P"), make_occluded(task, "V")
    assert env_p.observation_space.shape == (n_pos,)
    assert env_v.observation_space.shape == (n_vel,)
    assert env_p.env.observation_space.shape == (n_pos + n_vel,)  # nothing else observed
    obs_p, _ = env_p.reset(seed=3)
    obs_v, _ = env_v.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        qpos = env_p.unwrapped.data.qpos.copy()
        qvel = env_v.unwrapped.data.qvel.copy()
        np.testing.assert_array_equal(obs_p, qpos[drop:])
        np.testing.assert_array_equal(obs_v, np.clip(qvel, -10, 10) if clipped else qvel)
        a = rng.uniform(-1, 1, size=env_p.action_space.shape)
        obs_p, *_ = env_p.step(a)
        obs_v, *_ = env_v.step(a)


def test_index_maps_are_partitions_positions_first() -> None:
    for task, m in INDEX_MAPS.items():
        assert sorted(m.positions + m.velocities) == list(range(m.obs_dim)), task
        assert max(m.positions) < min(m.velocities), task


@pytest.fixture
def pendulum() -> gym.Env:
    return gym.make("Pendulum-v1")


@pytest.mark.parametrize(
    ("positions", "velocities", "error", "words"),
    [
        ((0, 1), (1, 2), ValueError, "overlap"),
        ((0,), (2,), ValueError, r"cover all 3 .*unassigned: \[1\]"),
        ((0, 1), (3,), ValueError, r"velocities must hold integers in \[0, 2\]"),
        ((0, 0, 1), (2,), ValueError, "repeated"),
        ((), (0, 1, 2), TypeError, "positions must be a non-empty sequence"),
        ((0, 1.0), (2,), TypeError, "positions must hold integers"),
        ("01", (2,), TypeError, "positions"),
    ],
)
def test_bad_index_maps_are_rejected(pendulum, positions, velocities, error, words) -> None:
    with pytest.raises(error, match=words):
        ObservationOcclusion(pendulum, positions, velocities, "P")


def test_bad_part_task_and_space_are_rejected(pendulum) -> None:
    with pytest.raises(ValueError, match="part must be 'P'"):
        ObservationOcclusion(pendulum, (0, 1), (2,), "X")
    with pytest.raises(ValueError, match="task must be one of"):
        make_occluded("Humanoid", "P")
    with pytest.raises(TypeError, match="1-D Box"):
        ObservationOcclusion(PassiveVisualMatch(5), (0,), (1,), "P")
    with pytest.raises(TypeError, match="1-D Box"):
        ObservationOcclusion(gym.make("FrozenLake-v1"), (0,), (1,), "P")
