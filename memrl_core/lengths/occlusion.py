"""How short is the memory of the -P / -V occlusion tasks? A sampled check (Ni et al. 2023,
Table 1 and Sec. 5.3).

Table 1 gives the PyBullet-P benchmark a memory length of 2 ("the missing velocities can be
readily inferred from two successive positions") and the -V benchmark a short one ("the
missing positions can be approximately deduced by recent velocities"). The sampled
estimators (:mod:`memrl_core.lengths.estimate`, :mod:`memrl_core.lengths.predictive`) need
discrete actions; these tasks are continuous, so we check the argument behind the numbers
instead: **how well
the hidden half of the state is a function of the last ``k`` steps of history**.

For each ``k``, the history window ``h_{t-k+1:t} = (o_{t-k+1}, a_{t-k+1}, ..., a_{t-1}, o_t)``
of the occluded task (its observations ``o`` keep one half of the state, the actions are
included) is mapped through the monomials of degree <= ``degree`` of its entries, and a
least-squares regression predicts each hidden coordinate ``s_t[j]`` from them. The score of
``k`` is the coefficient of determination on held-out steps,

    R^2_j(k) = 1 - sum_t (s_t[j] - s_hat_t[j])^2 / sum_t (s_t[j] - mean s[j])^2,

of every hidden coordinate ``j`` (1 = recovered exactly, 0 = no better than its mean). If the
missing half is (close to) a low-degree function of the last ``m`` steps, ``R^2(k)`` jumps at
``k = m`` and stays there: the policy needs a memory of about ``m`` steps, not more.

What the dynamics predict, for ``Pendulum-v1`` (``dt = 0.05``, ``th_{t+1} = th_t +
dt thdot_{t+1}``): on -P the velocity is ``thdot_t = (th_t - th_{t-1}) / dt``, with
``sin(th_t - th_{t-1}) = sin th_t cos th_{t-1} - cos th_t sin th_{t-1}`` a degree-2 monomial
combination of the 2-step window: ``R^2(1)`` is low (a position says little about the speed),
``R^2(2)`` near 1. On -V, ``thdot_t - thdot_{t-1} = dt (3 g / (2 l) sin th_{t-1} + 3 a_{t-1} /
(m l^2))`` makes ``sin th`` nearly linear in a 2-step window, but ``cos th`` keeps the sign
that only a longer integration of the velocities can tell. MuJoCo -P tasks: the joint
velocities are differences of successive joint angles, but the root's forward velocity is not
(the root's ``x`` position is not observed), so it is only partly recovered.

Rollouts use uniformly random actions (the histories a fresh learner visits).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from memrl_core.envs.occlusion import INDEX_MAPS, MUJOCO_TASKS, PARTS, mujoco_available


@dataclass(frozen=True)
class Recovery:
    """``r2[i, j]``: held-out ``R^2`` of hidden coordinate ``hidden[j]`` from the last
    ``ks[i]`` steps of the ``part`` observations of ``task``."""

    task: str
    part: str
    ks: tuple[int, ...]
    hidden: tuple[int, ...]
    r2: np.ndarray
    samples: int

    def memory_length(self, tol: float = 0.01) -> int:
        """The smallest ``k`` whose mean ``R^2`` over the hidden coordinates is within ``tol``
        of the best over ``ks``: the window beyond which more history does not help."""
        mean = self.r2.mean(axis=1)
        return int(self.ks[int(np.argmax(mean >= mean.max() - tol))])


def rollouts(task: str, episodes: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``episodes`` episodes of the *full* underlying task under uniformly random actions:
    per episode ``(states [n+1, obs_dim], actions [n, act_dim])``."""
    if task not in INDEX_MAPS:
        raise ValueError(f"task must be one of {sorted(INDEX_MAPS)}, got {task!r}")
    if task in MUJOCO_TASKS and not mujoco_available():
        raise ModuleNotFoundError(f"{task} needs the packages mujoco and imageio")
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    index_map = INDEX_MAPS[task]
    env = gym.make(index_map.env_id, **dict(index_map.make_kwargs))
    env.action_space.seed(seed)
    out = []
    try:
        for e in range(episodes):
            s, _ = env.reset(seed=seed + e)
            states, actions = [s], []
            done = False
            while not done:
                a = env.action_space.sample()
                s, _, term, trunc, _ = env.step(a)
                states.append(s)
                actions.append(np.asarray(a, dtype=np.float64).reshape(-1))
                done = term or trunc
            out.append((np.asarray(states, dtype=np.float64), np.asarray(actions)))
    finally:
        env.close()
    return out


def window_features(obs: np.ndarray, actions: np.ndarray, k: int, degree: int) -> np.ndarray:
    """Features of every length-``k`` history window of one episode: row ``i`` is for
    ``t = i + k - 1`` (0-based, ``t = k-1 .. n``), built from ``o_{t-k+1} .. o_t`` and the
    ``k - 1`` actions between them, then all monomials of degree ``<= degree`` (with a
    constant). ``obs [n+1, d]``, ``actions [n, m]``."""
    if k < 1 or degree not in (1, 2):
        raise ValueError(f"k must be >= 1 and degree 1 or 2, got k={k}, degree={degree}")
    n1 = len(obs)
    if n1 < k or len(actions) != n1 - 1:
        raise ValueError(f"need >= k={k} observations and one action fewer, got {n1} and "
                         f"{len(actions)}")
    rows = n1 - k + 1
    parts = [obs[i: i + rows] for i in range(k)]
    parts += [actions[i: i + rows] for i in range(k - 1)]
    x = np.concatenate(parts, axis=1)
    feats = [np.ones((rows, 1)), x]
    if degree == 2:
        iu = np.triu_indices(x.shape[1])
        feats.append((x[:, :, None] * x[:, None, :])[:, iu[0], iu[1]])
    return np.concatenate(feats, axis=1)


def r2_scores(y: np.ndarray, y_hat: np.ndarray) -> np.ndarray:
    """``1 - SS_res / SS_tot`` per column."""
    ss_res = ((y - y_hat) ** 2).sum(axis=0)
    ss_tot = ((y - y.mean(axis=0)) ** 2).sum(axis=0)
    return 1.0 - ss_res / np.maximum(ss_tot, 1e-12)


def hidden_recovery(
    task: str, part: str, ks: tuple[int, ...] = (1, 2, 3), episodes: int = 20, seed: int = 0,
    degree: int = 2, test_fraction: float = 0.25,
) -> Recovery:
    """Fit, for each ``k`` in ``ks``, the least-squares map from the degree-``degree`` window
    features of the occluded observations (and actions) to the hidden coordinates, on the
    first episodes; score it by held-out ``R^2`` on the last ``test_fraction`` of them."""
    if part not in PARTS:
        raise ValueError(f"part must be 'P' or 'V', got {part!r}")
    if not ks or min(ks) < 1 or len(set(ks)) != len(ks):
        raise ValueError(f"ks must be distinct integers >= 1, got {ks}")
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction}")
    if task not in INDEX_MAPS:
        raise ValueError(f"task must be one of {sorted(INDEX_MAPS)}, got {task!r}")
    if episodes < 2:
        raise ValueError(f"episodes must be >= 2 (train and held-out), got {episodes}")
    index_map = INDEX_MAPS[task]
    eps = rollouts(task, episodes, seed)
    kept = list(index_map.positions if part == "P" else index_map.velocities)
    hidden = list(index_map.velocities if part == "P" else index_map.positions)
    n_test = max(1, round(test_fraction * episodes))
    k_max = max(ks)
    r2 = np.zeros((len(ks), len(hidden)))
    samples = 0
    for i, k in enumerate(ks):
        xs, ys = [], []
        for states, actions in eps:
            # drop the first k_max - k windows so that every k scores the same time steps
            x = window_features(states[:, kept], actions, k, degree)[k_max - k:]
            xs.append(x)
            ys.append(states[k_max - 1:, hidden])
        x_tr, y_tr = np.concatenate(xs[:-n_test]), np.concatenate(ys[:-n_test])
        x_te, y_te = np.concatenate(xs[-n_test:]), np.concatenate(ys[-n_test:])
        coef, *_ = np.linalg.lstsq(x_tr, y_tr, rcond=None)
        r2[i] = r2_scores(y_te, x_te @ coef)
        samples = len(x_tr) + len(x_te)
    return Recovery(task, part, tuple(ks), tuple(hidden), r2, samples)
