"""Plots in the paper's protocol: the mean over seeds with a 95% confidence band.

The paper (Appendix, "Plotting details") shows the mean and its 95% confidence interval over
seeds, as :func:`memrl_core.stats.mean_ci95` computes it (the normal interval).

The experiment figures (below) follow the paper's two kinds of plot: learning curves, and the
aggregation of *final performance* (the mean of the evaluations during the last 5% of
interactions) against the memory length ``T``, with the reference policy as a dashed line.

Every figure is drawn at the width of the book's column (:data:`memrl_core.page.FIGURE_WIDTH`)
and gives each encoder the same colour (:data:`ENCODER_COLORS`, :func:`arm_colors`).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter, MaxNLocator

from memrl_core.page import FIGURE_DPI, FIGURE_WIDTH
from memrl_core.stats import mean_ci95

if TYPE_CHECKING:
    from memrl_core.experiments.results import ExperimentResults, RunResult
    from memrl_core.experiments.specs import Arm


def plot_mean_ci(
    ax: Axes, x: Sequence[float], samples: np.ndarray, label: str, **kwargs
) -> None:
    """Draw the mean of ``samples`` (shape ``[seeds, len(x)]``) against ``x`` with its 95% band."""
    mean, half = mean_ci95(samples, axis=0)
    _band(ax, x, mean, half, label, **kwargs)


def _band(ax: Axes, x: Sequence[float], mean: np.ndarray, half: np.ndarray, label: str,
          **kwargs) -> None:
    (line,) = ax.plot(x, mean, label=label, **kwargs)
    ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.2, linewidth=0)


def plot_final_rows(ax: Axes, rows: Sequence[dict], x: str, label: str, **kwargs) -> None:
    """Draw the final performance of one arm's rows of a final table (``final_table``): the
    mean over seeds against ``row[x]`` (``"T"`` or ``"value"``), with its 95% band."""
    _band(ax, [r[x] for r in rows], np.array([r["mean"] for r in rows]),
          np.array([r["ci95"] for r in rows]), label, **{"marker": "o", **kwargs})


ENCODER_COLORS = {"lstm": "tab:blue", "gpt": "tab:orange"}
"""The colour of each sequence model, in every figure of the book."""
_ENCODER_SHADES = {"lstm": "Blues", "gpt": "Oranges"}


def arm_colors(arms: Sequence[Arm]) -> dict[Arm, str]:
    """A colour for each of ``arms``: its encoder's (:data:`ENCODER_COLORS`) when it is the only
    arm of that encoder, else shades of that encoder's hue, light to dark in the given order
    (e.g. GPT with 1, 2 and 4 layers)."""
    unknown = sorted({a.encoder for a in arms} - set(ENCODER_COLORS))
    if unknown:
        raise ValueError(f"arm encoders must be in {tuple(ENCODER_COLORS)}, got {unknown}")
    colors = {}
    for encoder, base in ENCODER_COLORS.items():
        same = list(dict.fromkeys(a for a in arms if a.encoder == encoder))
        shades = ([base] if len(same) == 1 else
                  [to_hex(colormaps[_ENCODER_SHADES[encoder]](v))
                   for v in np.linspace(0.45, 0.95, len(same))])
        colors.update(zip(same, shades, strict=True))
    return colors


def figure_png(fig: Figure, dpi: int = FIGURE_DPI) -> bytes:
    """``fig`` as PNG bytes (and closed, so that it is not drawn a second time), for an
    ``ipywidgets.Image``; at the default dpi it shows at the size an inline figure would."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def frames_figure(frames: Sequence[np.ndarray], titles: Sequence[str], ncols: int = 1,
                  canvas: tuple[int, int] | None = None, fontsize: float = 9) -> Figure:
    """Rendered frames (``rgb_array`` images) in a grid of ``ncols`` columns at the column's
    width, each on a white canvas of ``canvas = (height, width)`` pixels (default: the
    largest frame's), its top left corner at the canvas's, so that every frame keeps one scale.
    Each row is as tall as the canvas's aspect ratio asks: a long maze fills the width instead
    of shrinking to fit a fixed height."""
    import matplotlib.pyplot as plt

    if len(frames) != len(titles) or not frames:
        raise ValueError(f"frames and titles must be equally many, >= 1; got {len(frames)} "
                         f"frames and {len(titles)} titles")
    if ncols < 1:
        raise ValueError(f"ncols must be an integer >= 1, got {ncols}")
    height, width = canvas or (max(f.shape[0] for f in frames), max(f.shape[1] for f in frames))
    if any(f.shape[0] > height or f.shape[1] > width for f in frames):
        raise ValueError(f"canvas must hold every frame, got {canvas} for frames of shapes "
                         f"{sorted({f.shape[:2] for f in frames})}")
    rows = -(-len(frames) // ncols)
    title_in = 2.2 * fontsize / 72
    fig, axes = plt.subplots(rows, ncols, squeeze=False, figsize=(
        FIGURE_WIDTH, rows * (FIGURE_WIDTH / ncols * height / width + title_in)))
    for i, ax in enumerate(axes.flat):
        ax.axis("off")
        if i < len(frames):
            ax.imshow(frames[i], extent=(0, frames[i].shape[1], frames[i].shape[0], 0))
            ax.set_xlim(0, width)
            ax.set_ylim(height, 0)
            ax.set_title(titles[i], fontsize=fontsize, loc="left")
    fig.tight_layout(pad=0.2)
    return fig


def steps_axis(ax: Axes) -> None:
    """Label the x axis of ``ax`` as environment steps, with at most 5 ticks written short
    (``50k``, ``1.5M``) so that they fit a panel of half the column."""
    ax.set_xlabel("environment steps")
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))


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
    arms = arms or results.spec.arms
    colors = arm_colors(arms)
    for arm in arms:
        rows = [r for r in table if r["arm"] == arm]
        if not rows:
            continue
        plot_final_rows(ax, rows, "T", arm.label, color=colors[arm])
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
    arms = arms or results.spec.arms
    colors = arm_colors(arms)
    for arm in arms:
        runs = results.select(arm, T)
        if not runs:
            continue
        steps = runs[0].log["env_steps"]
        samples = np.stack([r.log[metric] for r in runs])
        plot_mean_ci(ax, steps, samples, label=f"{arm.label} ({len(runs)} seeds)",
                     color=colors[arm])
        drawn += 1
    if not drawn:
        raise ValueError(f"no runs at T={T}; the results have T in {results.Ts}")
    ax.axhline(results.spec.reference, color="gray", linestyle="--",
               label=results.spec.reference_label)
    steps_axis(ax)
    ax.set_ylabel(f"greedy {_metric_label(metric)}")
    ax.set_ylim(-1.05 if metric == "eval_return" else -0.05, 1.05)
    ax.set_title(f"{results.spec.task}, T = {T}")
    ax.grid(alpha=0.3)


def plot_seed_curves(ax: Axes, runs: Sequence[RunResult], continued: Sequence[RunResult] = (),
                     metric: str = "eval_success") -> None:
    """Each run's learning curve on its own (``metric`` of the greedy policy against
    episodes), a colour per seed, and the continuation of a run (a run of ``continued`` with
    the same seed) dashed in its colour from where the run ended."""
    if not runs:
        raise ValueError("no runs to draw")
    colors = dict(zip(sorted({r.seed for r in runs}), colormaps["tab10"].colors, strict=False))
    for r in runs:
        ax.plot(r.log["episodes"], r.log[metric], color=colors[r.seed], linewidth=1.2,
                label=f"seed {r.seed}")
    for c in continued:
        if c.seed in colors:
            end = max(r.log["episodes"].max() for r in runs if r.seed == c.seed)
            on = c.log["episodes"] >= end
            ax.plot(c.log["episodes"][on], c.log[metric][on], color=colors[c.seed],
                    linewidth=1.2, linestyle="--", label=f"seed {c.seed}, continued")
    ax.set_xlabel("episodes")
    ax.set_ylabel(f"greedy {_metric_label(metric)}")
    ax.set_ylim(-1.05 if metric == "eval_return" else -0.05, 1.05)
    ax.grid(alpha=0.3)


def continuation_figure(base: ExperimentResults, more: ExperimentResults) -> Figure | None:
    """A panel of :func:`plot_seed_curves` for each (arm, ``T``) of ``base`` where ``more``
    trains runs on (two panels a row, each seed's line named once beneath them); ``None``
    where it trains none."""
    import matplotlib.pyplot as plt

    drawn = [(arm, T) for arm in base.spec.arms for T in base.Ts if more.select(arm, T)]
    if not drawn:
        return None
    rows = (len(drawn) + 1) // 2
    height = 0.6 + 3.0 * rows
    fig, axes = plt.subplots(rows, min(2, len(drawn)), squeeze=False,
                             figsize=(FIGURE_WIDTH, height))
    for ax, (arm, T) in zip(axes.flat, drawn, strict=False):  # a spare panel stays empty
        plot_seed_curves(ax, base.select(arm, T), more.select(arm, T))
        ax.set_title(f"{arm.label}, T = {T}", fontsize=8)
    for ax in axes.flat[len(drawn):]:
        ax.set_visible(False)
    legend: dict[str, object] = {}  # each seed's line once, whichever panel drew it
    for ax in axes.flat:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, h)
    key = fig.legend(legend.values(), legend.keys(), loc="lower center", ncol=5, fontsize=7)
    fig.suptitle(f"{base.spec.name}, each seed; dashed: trained on ({more.spec.name})",
                 fontsize=9)
    # the panels end just above the legend, however many rows of names it has
    below = key.get_window_extent(fig.canvas.get_renderer()).height / fig.dpi + 0.05
    fig.tight_layout(rect=(0, below / height, 1, 1))
    return fig


def experiment_figure(results: ExperimentResults, arms: Sequence[Arm] | None = None) -> Figure:
    """The figure of an experiment: final success rate and final return against ``T``."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(FIGURE_WIDTH, 3.2))
    for ax, metric in zip(axes, ("eval_success", "eval_return"), strict=True):
        plot_final_vs_T(ax, results, metric, arms)
    axes[0].legend(fontsize=7)
    b = results.spec.budget(results.budget)
    fig.suptitle(f"{results.spec.task}: {b.num_episodes} episodes per run, "
                 f"{len({r.seed for r in results.runs})} seeds, mean and 95% CI", fontsize=9)
    fig.tight_layout()
    return fig


def ablation_curves(sweeps: Sequence[ExperimentResults], arm: Arm, T: int) -> Figure:
    """One arm at one ``T`` in two or three sweeps that differ from the first in one setting
    each: the greedy success rate and the logged mean ``Q(h_t, a_t)`` against episodes, mean
    over seeds with its 95% band (the first sweep solid, then dashed, then dash-dotted), the Q
    panel with the most any policy's values can average
    (:func:`~memrl_core.experiments.results.q_bound`, dotted)."""
    import matplotlib.pyplot as plt

    from memrl_core.experiments.results import run_bound

    styles = ("-", "--", "-.")
    if not 2 <= len(sweeps) <= len(styles):
        raise ValueError(f"sweeps must hold 2 to {len(styles)} results, got {len(sweeps)}")
    fig, axes = plt.subplots(1, 2, figsize=(FIGURE_WIDTH, 3.2))
    color = arm_colors([arm])[arm]
    for results, style in zip(sweeps, styles[:len(sweeps)], strict=True):
        runs = results.select(arm, T)
        if not runs:
            raise ValueError(f"{results.spec.name} has no runs of {arm.label} at T = {T}")
        for ax, metric in zip(axes, ("eval_success", "q_mean"), strict=True):
            plot_mean_ci(ax, runs[0].log["episodes"], np.stack([r.log[metric] for r in runs]),
                         label=f"{results.spec.name} ({len(runs)} seeds)", color=color,
                         linestyle=style)
    axes[1].axhline(run_bound(sweeps[0].select(arm, T)[0]), color="gray", linestyle=":",
                    label="most any policy averages")
    axes[0].set_ylabel("greedy success rate")
    axes[0].set_ylim(-0.05, 1.05)
    axes[1].set_ylabel("mean Q(h_t, a_t) of the updates")
    for ax in axes:
        ax.set_xlabel("episodes")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle(f"{sweeps[0].spec.task}, {arm.label}, T = {T}: mean and 95% CI",
                 fontsize=9)
    fig.tight_layout()
    return fig


def decoupling_figure(passive: ExperimentResults, active: ExperimentResults,
                      passive_arm: Arm, active_arm: Arm) -> Figure:
    """The title's decoupling in one plot: the final success rate of a Transformer on Passive
    T-Maze (memory length ``T``, credit-assignment length 1) and on Active T-Maze (memory and
    credit-assignment length ``T``), against ``T``, at every ``T`` either sweep ran; both
    mazes' reference lines are 0.5. Each line has its encoder's colour; the two mazes differ
    in line style (Passive solid, Active dashed)."""
    import matplotlib.pyplot as plt

    from memrl_core.experiments.results import final_table

    fig, ax = plt.subplots(figsize=(FIGURE_WIDTH, 3.4))
    for results, arm, what, marker, style in (
            (passive, passive_arm, "memory T, credit 1", "o", "-"),
            (active, active_arm, "memory T, credit T", "s", "--")):
        rows = [r for r in final_table(results, "eval_success") if r["arm"] == arm]
        if not rows:
            raise ValueError(f"{results.spec.name} has no results of {arm.label}")
        plot_final_rows(ax, rows, "T", f"{results.spec.task}, {arm.label} ({what})",
                        color=arm_colors([arm])[arm], marker=marker, linestyle=style)
    ax.axhline(0.5, color="gray", linestyle="--", label="no memory / greedy (0.5)")
    ax.set_xscale("log")
    Ts = sorted(set(passive.Ts) | set(active.Ts))
    ax.set_xticks(Ts, [str(T) for T in Ts])
    ax.minorticks_off()
    ax.set_xlabel("T")
    ax.set_ylabel("final success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig
