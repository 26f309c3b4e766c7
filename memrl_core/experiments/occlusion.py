"""The short-term memory benchmark (Ni et al. 2023, Sec. 5.3 and its PyBullet figure): -P / -V
occlusion tasks, TD3 with an LSTM or a GPT encoder, learning curves of return against env steps.

The paper trains TD3 (Fujimoto et al. 2018) on PyBullet's Ant, HalfCheetah, Hopper and Walker
with only positions ("-P") or only velocities ("-V") observed, for 1.5M steps and 10 seeds,
with single-layer encoders, a shared encoder (``L_sha-ours``) and context length 64, and finds
the Transformer less sample-efficient than the LSTM on most of them. Here:

* tasks: ``memrl/Pendulum-P-v0`` and ``memrl/Pendulum-V-v0`` (classic control, 200 steps per
  episode: the task that fits this CPU) and ``memrl/HalfCheetah-P-v0`` (Gymnasium's MuJoCo v5
  cheetah, 1000 steps per episode; see :mod:`memrl_core.envs.occlusion` for why MuJoCo and not
  PyBullet; ``-V`` runs the same way but is left out of the grid for the budget). The cheetah
  is the body chosen because it never terminates early (every episode is 1000 steps, so all
  seeds share one evaluation grid) and it is the cheapest of the four MuJoCo bodies to
  simulate;
* agent: :class:`~memrl_core.agents.td3_context.ContextTD3` (``algo="td3_context"``), TD3 whose
  policy reads the last 64 steps, trained on length-64 windows sampled from the episodic buffer
  (``TrainConfig.context = 64``); one layer, the paper's encoder sizes (Tables 2 and 3) and RL
  hyperparameters (Table 4: MLPs (256, 256), ``gamma = 0.99``, ``tau = 0.005``, exploration
  noise 0.1, target noise 0.2 clipped at 0.5, policy delay 2);
* what is bent to fit a shared 2-core CPU (the ``full`` grid is about 110 CPU-minutes, two
  workers for under an hour): 20000 environment steps per Pendulum-P / -V run and 6000 per
  HalfCheetah-P run (six episodes: enough to run the body end to end, not to learn it) instead
  of 1.5M, 3 seeds instead of 10, 0.5 gradient updates per environment step
  (``OCCLUSION_UPDATES_PER_STEP`` in :mod:`.specs`: the T-Mazes' 0.25 doubled; in a pilot on
  Pendulum-P the LSTM began the swing-up only after about 9000 updates), batches of 32
  sequences (paper: 64), learning rate 1e-3 (paper: 3e-4; more learning per update within the
  budget), bfloat16 autocast in the updates;
* the ``quick`` budget checks the wiring, not the learning: one Pendulum-P run per encoder,
  400 steps and a quarter of that ratio (50 updates).

The spec (:data:`~memrl_core.experiments.specs.OCCLUSION`) sweeps the task itself; a run's
``T`` is the task's episode length. :func:`~memrl_core.experiments.runner.reproduce` trains
the grid resumably into ``runs/<budget>/<run-id>/`` and exports it to ``results/occlusion/``;
:func:`~memrl_core.experiments.results.load_results` reads it back, :func:`learning_curves`
aligns the seeds and :func:`occlusion_figure` draws the paper's figure.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure

from memrl_core.experiments.results import ExperimentResults, RunResult, final_performance
from memrl_core.experiments.specs import (
    CONTEXT,
    GPT_1,
    LSTM,
    OCCLUSION_BATCH,
    OCCLUSION_LR,
    TASK_NAMES,
)
from memrl_core.plotting import plot_mean_ci
from memrl_core.stats import mean_ci95


def learning_curves(runs: list[RunResult]) -> tuple[np.ndarray, np.ndarray]:
    """``(env_steps [E], returns [seeds, E])`` of the greedy evaluations of ``runs``. Seeds
    evaluated at different steps (tasks that end episodes early) are linearly interpolated
    onto the grid of the run with the fewest steps."""
    if not runs:
        raise ValueError("no runs to draw")
    grid = min((r.log["env_steps"] for r in runs), key=lambda s: s[-1])
    curves = [r.log["eval_return"] if np.array_equal(r.log["env_steps"], grid)
              else np.interp(grid, r.log["env_steps"], r.log["eval_return"]) for r in runs]
    return grid, np.stack(curves)


def summary_table(results: ExperimentResults) -> list[dict[str, Any]]:
    """Per task and arm: seeds, the **final return** (mean of the evaluations in the last 5%
    of the interactions, paper App. D) and the **mean return over training** (the area under
    the learning curve divided by its length: higher = more sample-efficient), each as mean
    and 95% CI half-width over seeds."""
    rows = []
    for env in results.grid:
        for arm in results.spec.arms:
            runs = results.select(arm, env)
            if not runs:
                continue
            final = [final_performance(r.log, "eval_return") for r in runs]
            steps, curves = learning_curves(runs)
            auc = np.trapezoid(curves, steps, axis=1) / steps[-1]
            (fm, fh), (am, ah) = mean_ci95(final), mean_ci95(auc)
            rows.append({"task": TASK_NAMES[env], "arm": arm.label, "seeds": len(runs),
                         "env_steps": int(steps[-1]), "final_mean": float(fm),
                         "final_ci95": float(fh), "auc_mean": float(am), "auc_ci95": float(ah)})
    return rows


def encoder_gap(results: ExperimentResults) -> list[dict[str, Any]]:
    """The paper's comparison, per task with both encoders: the LSTM's mean return over
    training minus GPT's (> 0: the LSTM more sample-efficient), with the 95% CI half-width of
    the difference, ``sqrt(h_LSTM^2 + h_GPT^2)`` of the two normal intervals, and a verdict:
    ``"LSTM ahead"`` / ``"GPT ahead"`` if the interval excludes 0, else ``"not resolved"``
    (``"too few seeds"`` below 2 seeds, where the interval is undefined)."""
    by = {(r["task"], r["arm"]): r for r in summary_table(results)}
    rows = []
    for env in results.grid:
        task = TASK_NAMES[env]
        lstm, gpt = by.get((task, LSTM.label)), by.get((task, GPT_1.label))
        if lstm is None or gpt is None:
            continue
        gap = lstm["auc_mean"] - gpt["auc_mean"]
        half = math.hypot(lstm["auc_ci95"], gpt["auc_ci95"])
        seeds = min(lstm["seeds"], gpt["seeds"])
        verdict = ("too few seeds" if seeds < 2 else "LSTM ahead" if gap - half > 0
                   else "GPT ahead" if gap + half < 0 else "not resolved")
        rows.append({"task": task, "seeds": seeds, "gap": gap, "ci95": half,
                     "verdict": verdict})
    return rows


def random_policy_return(env: str, episodes: int = 10, seed: int = 0) -> tuple[float, float]:
    """Mean return and its 95% CI half-width of uniformly random actions on ``env``, over
    ``episodes`` episodes reset with seeds ``seed, seed + 1, ...`` (the reference line)."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    e = gym.make(env)
    e.action_space.seed(seed)
    returns = []
    try:
        for i in range(episodes):
            e.reset(seed=seed + i)
            total, done = 0.0, False
            while not done:
                _, r, term, trunc, _ = e.step(e.action_space.sample())
                total += float(r)
                done = term or trunc
            returns.append(total)
    finally:
        e.close()
    mean, half = mean_ci95(returns)
    return float(mean), float(half)


def occlusion_figure(results: ExperimentResults,
                     references: dict[str, float] | None = None) -> Figure:
    """The paper's Sec. 5.3 figure at our scale: one panel per task, greedy return against
    environment steps, LSTM and GPT mean and 95% band over seeds; ``references[env]`` (e.g.
    the random policy's return) as a dashed line."""
    import matplotlib.pyplot as plt

    from memrl_core.page import FIGURE_WIDTH
    from memrl_core.plotting import arm_colors, steps_axis

    envs = results.grid
    if not envs:
        raise ValueError("the results hold no runs")
    # At the column's width: two panels a row, each with its own axis labels.
    ncols = min(len(envs), 2)
    nrows = -(-len(envs) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(FIGURE_WIDTH, 0.4 + 2.6 * nrows),
                             squeeze=False)
    colors = arm_colors(results.spec.arms)
    for ax, env in zip(axes.flat[:len(envs)], envs, strict=True):
        for arm in results.spec.arms:
            runs = results.select(arm, env)
            if runs:
                steps, curves = learning_curves(runs)
                plot_mean_ci(ax, steps, curves, label=f"{arm.label} ({len(runs)} seeds)",
                             color=colors[arm])
        if references and env in references:
            ax.axhline(references[env], color="gray", linestyle="--", label="random policy")
        ax.set_title(TASK_NAMES[env], fontsize=9)
        steps_axis(ax)
        ax.set_ylabel("greedy return")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(envs):]:
        fig.delaxes(ax)
    axes[0, 0].legend(fontsize=7)
    b = results.spec.budget(results.budget)
    fig.suptitle(f"TD3, context {CONTEXT}, batch {OCCLUSION_BATCH}, lr {OCCLUSION_LR:g}, "
                 f"{b.updates_per_step:g} updates/step; {results.budget} budget "
                 f"({len(b.seeds)} seeds): mean and 95% CI over the seeds run", fontsize=8,
                 wrap=True)
    fig.tight_layout()
    return fig

