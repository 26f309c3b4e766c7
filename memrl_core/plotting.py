"""Plots in the paper's protocol: the mean over seeds with a 95% confidence band.

The paper (Appendix, "Plotting details") shows the mean and its 95% confidence interval over
seeds, as :func:`memrl_core.stats.mean_ci95` computes it (the normal interval).

The experiment figures (below) follow the paper's two kinds of plot: learning curves, and the
aggregation of *final performance* (the mean of the evaluations during the last 5% of
interactions) against the memory length ``T``, with the reference policy as a dashed line.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from memrl_core.stats import mean_ci95

if TYPE_CHECKING:
    from memrl_core.experiments.results import ExperimentResults
    from memrl_core.experiments.specs import Arm


def plot_mean_ci(
    ax: Axes, x: Sequence[float], samples: np.ndarray, label: str, **kwargs
) -> None:
    """Draw the mean of ``samples`` (shape ``[seeds, len(x)]``) against ``x`` with its 95% band."""
    mean, half = mean_ci95(samples, axis=0)
    (line,) = ax.plot(x, mean, label=label, **kwargs)
    ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.2, linewidth=0)


# --- Experiment figures (the T-Maze sweeps of memrl_core.experiments) -------------------------

METRIC_LABELS = {"eval_success": "success rate", "eval_return": "return"}


def _metric_label(metric: str) -> str:
    if metric not in METRIC_LABELS:
        raise ValueError(f"metric must be one of {tuple(METRIC_LABELS)}, got {metric!r}")
    return METRIC_LABELS[metric]


def plot_final_vs_T(ax: Axes, results: ExperimentResults, metric: str = "eval_success",
                    arms: Sequence[Arm] | None = None) -> None:
    """The paper's aggregation plot (Figs. 2, 4, 5 left): per arm, the final performance
    (mean of the evaluations in the last 5% of interactions) against ``T``, mean over seeds
    with its 95% band; the spec's reference policy as a dashed line."""
    from memrl_core.experiments.results import final_table

    table = final_table(results, metric)
    for arm in arms or results.spec.arms:
        rows = [r for r in table if r["arm"] == arm]
        if not rows:
            continue
        Ts = [r["T"] for r in rows]
        mean = np.array([r["mean"] for r in rows])
        half = np.array([r["ci95"] for r in rows])
        (line,) = ax.plot(Ts, mean, marker="o", label=arm.label)
        ax.fill_between(Ts, mean - half, mean + half, color=line.get_color(), alpha=0.2,
                        linewidth=0)
    ax.axhline(results.spec.reference, color="gray", linestyle="--",
               label=results.spec.reference_label)
    from memrl_core.experiments.specs import ACTIVE

    ax.set_xticks(results.Ts)
    ax.set_xlabel("T (memory and credit-assignment length)" if results.spec.env == ACTIVE
                  else "memory length T")
    ax.set_ylabel(f"final {_metric_label(metric)}")
    ax.set_ylim(-1.05 if metric == "eval_return" else -0.05, 1.05)
    ax.grid(alpha=0.3)


def plot_learning_curves(ax: Axes, results: ExperimentResults, T: int,
                         metric: str = "eval_success", arms: Sequence[Arm] | None = None) -> None:
    """Learning curves at ``T`` (the paper's Figs. 3 and 5 right): ``metric`` of the greedy
    policy against environment steps, mean over seeds with its 95% band, per arm."""
    drawn = 0
    for arm in arms or results.spec.arms:
        runs = results.select(arm, T)
        if not runs:
            continue
        steps = runs[0].log["env_steps"]
        samples = np.stack([r.log[metric] for r in runs])
        plot_mean_ci(ax, steps, samples, label=f"{arm.label} ({len(runs)} seeds)")
        drawn += 1
    if not drawn:
        raise ValueError(f"no runs at T={T}; the results have T in {results.Ts}")
    ax.axhline(results.spec.reference, color="gray", linestyle="--",
               label=results.spec.reference_label)
    ax.set_xlabel("environment steps")
    ax.set_ylabel(f"greedy {_metric_label(metric)}")
    ax.set_ylim(-1.05 if metric == "eval_return" else -0.05, 1.05)
    ax.set_title(f"{results.spec.task}, T = {T}")
    ax.grid(alpha=0.3)


def experiment_figure(results: ExperimentResults, arms: Sequence[Arm] | None = None) -> Figure:
    """The figure of an experiment: final success rate and final return against ``T``."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, metric in zip(axes, ("eval_success", "eval_return"), strict=True):
        plot_final_vs_T(ax, results, metric, arms)
    axes[0].legend(fontsize=8)
    b = results.spec.budget(results.budget)
    fig.suptitle(f"{results.spec.task}: {b.num_episodes} episodes per run, "
                 f"{len({r.seed for r in results.runs})} seeds, mean and 95% CI", fontsize=10)
    fig.tight_layout()
    return fig


def decoupling_figure(passive: ExperimentResults, active: ExperimentResults,
                      passive_arm: Arm, active_arm: Arm) -> Figure:
    """The title's decoupling in one plot: the final success rate of a Transformer on Passive
    T-Maze (memory length ``T``, credit-assignment length 1) and on Active T-Maze (memory and
    credit-assignment length ``T``), against ``T``, at every ``T`` either sweep ran; both
    mazes' reference lines are 0.5."""
    import matplotlib.pyplot as plt

    from memrl_core.experiments.results import final_table

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for results, arm, what in ((passive, passive_arm, "memory T, credit 1"),
                               (active, active_arm, "memory T, credit T")):
        rows = [r for r in final_table(results, "eval_success") if r["arm"] == arm]
        if not rows:
            raise ValueError(f"{results.spec.name} has no results of {arm.label}")
        Ts = [r["T"] for r in rows]
        mean = np.array([r["mean"] for r in rows])
        half = np.array([r["ci95"] for r in rows])
        (line,) = ax.plot(Ts, mean, marker="o",
                          label=f"{results.spec.task}, {arm.label} ({what})")
        ax.fill_between(Ts, mean - half, mean + half, color=line.get_color(), alpha=0.2,
                        linewidth=0)
    ax.axhline(0.5, color="gray", linestyle="--", label="no memory / greedy (0.5)")
    ax.set_xscale("log")
    Ts = sorted(set(passive.Ts) | set(active.Ts))
    ax.set_xticks(Ts, [str(T) for T in Ts])
    ax.minorticks_off()
    ax.set_xlabel("T")
    ax.set_ylabel("final success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return fig
