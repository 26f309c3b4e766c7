"""Figures of the pixel-task chapter: the tasks phase by phase, and the experiments' results.

* :func:`phase_frames` plays one episode of a scripted policy and keeps the real frames
  (``render_map`` and ``render_view`` of :class:`~memrl_core.envs.three_phase.ThreePhaseGridEnv`)
  at the start of every phase; :func:`draw_phases` lays them out.
* :func:`plot_final_vs_phase2` is the paper's aggregation plot for these tasks: the final
  performance (mean of the evaluations in the last 5% of interactions, App. D) against the
  phase-2 length, mean over seeds with its 95% band, with the reference policies.
* :func:`plot_pixel_curves` draws learning curves (success *or* return against environment
  steps); :func:`curves_figure` puts success and return side by side, the paper's point being
  that the return can separate the encoders when the success rate does not.
* :func:`phase2_widget` switches precomputed figures with a slider linked in the browser
  (``jslink``), so it keeps working in the static book where no kernel runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from memrl_core.envs.scripted import Policy
from memrl_core.envs.three_phase import ThreePhaseGridEnv
from memrl_core.experiments.pixel import Reference
from memrl_core.experiments.results import ExperimentResults, final_table
from memrl_core.experiments.specs import ExperimentSpec
from memrl_core.page import FIGURE_WIDTH
from memrl_core.plotting import arm_colors, plot_final_rows, plot_mean_ci, steps_axis

METRIC_LABELS = {"eval_success": "success rate", "eval_return": "return"}


@dataclass(frozen=True)
class Frame:
    """One moment of an episode: after ``t`` actions, in ``phase``; the full map (agent's view
    outlined) and the agent's own ``5 x 5`` view, both upscaled RGB images."""

    t: int
    phase: int
    caption: str
    map_image: np.ndarray
    view_image: np.ndarray


def phase_frames(env: ThreePhaseGridEnv, policy: Policy, seed: int, scale: int = 12
                 ) -> list[Frame]:
    """Play one episode of ``policy`` on ``env`` from ``seed``; keep the frames at ``t = 0``
    (phase 1), on entering phase 2, in the middle of phase 2, on entering phase 3, and at the
    end (``t = T``)."""
    if not isinstance(env, ThreePhaseGridEnv):
        raise TypeError(f"env must be a three-phase pixel task, got {env!r}")
    p1, p2 = env.phase1_len, env.phase2_len
    keep = {0: "phase 1: start", p1: "phase 2: enter the apple room",
            p1 + max(p2 // 2, 1): "phase 2: middle", p1 + p2: "phase 3: enter",
            env.T: "end of the episode"}
    env.reset(seed=seed)
    frames = []
    for t in range(env.T + 1):
        if t in keep:
            frames.append(Frame(t, env.phase, f"t = {t}, {keep[t]}", env.render_map(scale),
                                env.render_view(scale)))
        if t < env.T:
            env.step(policy(env))
    return frames


def draw_phases(frames: Sequence[Frame], title: str) -> Figure:
    """The frames side by side, at the column's width: the full map above, the agent's view
    below (each caption on two lines: the time, then the phase)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(frames), figsize=(FIGURE_WIDTH, 2.9),
                             gridspec_kw={"height_ratios": (7, 5)}, squeeze=False)
    for col, fr in zip(axes.T, frames, strict=True):
        col[0].imshow(fr.map_image)
        col[0].set_title(fr.caption.replace(", ", "\n", 1), fontsize=7)
        col[1].imshow(fr.view_image)
        col[1].set_title("agent's view", fontsize=7)
        for ax in col:
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def _label(metric: str) -> str:
    if metric not in METRIC_LABELS:
        raise ValueError(f"metric must be one of {tuple(METRIC_LABELS)}, got {metric!r}")
    return METRIC_LABELS[metric]


def _seeds(counts: Sequence[int]) -> str:
    """``"3 seeds"``, ``"1 seed"``, or ``"1-3 seeds"`` when the points have different counts."""
    lo, hi = min(counts), max(counts)
    return f"{lo}-{hi} seeds" if lo != hi else f"{lo} seed{'s' * (lo != 1)}"


def _ref_value(ref: Reference, metric: str) -> float:
    return ref.success if metric == "eval_success" else ref.episode_return


def plot_final_vs_phase2(
    ax: Axes, results: ExperimentResults, metric: str,
    references: Mapping[int, Sequence[Reference]],
) -> None:
    """Final ``metric`` against the phase-2 length per arm (mean over seeds, 95% band), and
    each scripted reference (``references[phase2_len]``) as a dashed line; on the success
    panel the spec's reference rate (the paper's line) too."""
    _label(metric)
    spec = results.spec
    table = final_table(results, metric)
    colors = arm_colors(spec.arms)
    for arm in spec.arms:
        rows = [r for r in table if r["arm"] == arm]
        if not rows:
            continue
        seeds = sorted({row["n"] for row in rows})
        plot_final_rows(ax, rows, "value", f"{arm.label} ({_seeds(seeds)})", color=colors[arm])
    lens = sorted(references)
    labels = [ref.label for ref in references[lens[0]]] if lens else []
    for i, label in enumerate(labels):
        ys = [_ref_value(references[p][i], metric) for p in lens]
        ax.plot(lens, ys, linestyle="--", color=("gray", "black")[i % 2], marker=".",
                label=label)
    if metric == "eval_success":
        ax.axhline(spec.reference, color="tab:red", linestyle=":", label=spec.reference_label)
        ax.set_ylim(-0.05, 1.05)
    ax.set_xticks(sorted(set(lens) | set(results.grid)))
    ax.set_xlabel("phase-2 length")
    ax.set_ylabel(f"final {_label(metric)}")
    ax.grid(alpha=0.3)


def plot_pixel_curves(
    ax: Axes, results: ExperimentResults, phase2_len: int, metric: str,
    references: Sequence[Reference] = (),
) -> None:
    """Learning curves at ``phase2_len``: the greedy ``metric`` against environment steps,
    mean over seeds with its 95% band, per arm; the scripted references as dashed lines."""
    _label(metric)
    spec = results.spec
    drawn, T = 0, 0
    colors = arm_colors(spec.arms)
    for arm in spec.arms:
        runs = results.select(arm, phase2_len)
        if not runs:
            continue
        T = runs[0].T
        samples = np.stack([r.log[metric] for r in runs])
        plot_mean_ci(ax, runs[0].log["env_steps"], samples,
                     label=f"{arm.label} ({_seeds([len(runs)])})", color=colors[arm])
        drawn += 1
    if not drawn:
        raise ValueError(f"no runs at phase2_len={phase2_len}; the results have "
                         f"{results.grid}")
    for i, ref in enumerate(references):
        ax.axhline(_ref_value(ref, metric), color=("gray", "black")[i % 2], linestyle="--",
                   label=ref.label)
    if metric == "eval_success":
        ax.axhline(spec.reference, color="tab:red", linestyle=":", label=spec.reference_label)
        ax.set_ylim(-0.05, 1.05)
    steps_axis(ax)
    ax.set_ylabel(f"greedy {_label(metric)}")
    ax.set_title(f"{spec.task}, phase 2 = {phase2_len} (T = {T})", fontsize=8)
    ax.grid(alpha=0.3)


def _caption(spec: ExperimentSpec, budget_name: str) -> str:
    b = spec.budget(budget_name)
    phases = dict(b.env_kwargs)
    return (f"{b.num_episodes} episodes per run, {len(b.seeds)} seeds, {b.eval_episodes} "
            f"greedy episodes per evaluation; phase lengths ({phases['phase1_len']}, L, "
            f"{phases['phase3_len']}); entropy temperature {dict(spec.agent)['alpha']:g}; "
            "mean and 95% CI")


def summary_figure(results: ExperimentResults,
                   references: Mapping[int, Sequence[Reference]]) -> Figure:
    """Final success rate and final return against the phase-2 length."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(FIGURE_WIDTH, 3.8))
    for ax, metric in zip(axes, ("eval_success", "eval_return"), strict=True):
        plot_final_vs_phase2(ax, results, metric, references)
    _legend_below(fig, axes[0])
    fig.suptitle(f"{results.spec.task}: {_caption(results.spec, results.budget)}", fontsize=8,
                 wrap=True)
    return fig


def _legend_below(fig: Figure, ax: Axes) -> None:
    """One legend for the figure (the entries of ``ax``), under the panels."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=7, frameon=False)
    rows = -(-len(labels) // 2)
    fig.tight_layout(rect=(0, 0.045 * rows + 0.01, 1, 0.95))


def curves_figure(results: ExperimentResults, phase2_len: int,
                  references: Sequence[Reference] = ()) -> Figure:
    """Learning curves of success rate and return at ``phase2_len``, side by side."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(FIGURE_WIDTH, 3.8))
    for ax, metric in zip(axes, ("eval_success", "eval_return"), strict=True):
        plot_pixel_curves(ax, results, phase2_len, metric, references)
    fig.suptitle(_caption(results.spec, results.budget), fontsize=8, wrap=True)
    _legend_below(fig, axes[0])
    return fig


def phase2_widget(images: Mapping[int, bytes], description: str = "phase-2 length"):
    """A slider over the phase-2 lengths that shows the precomputed PNG of each: a ``Stack``
    of ``Image`` s whose ``selected_index`` is ``jslink`` ed to the slider's ``index``, so it
    switches in the browser, without a kernel."""
    import ipywidgets as widgets

    if not images:
        raise ValueError("images must hold at least one phase-2 length")
    lens = sorted(images)
    slider = widgets.SelectionSlider(options=[str(p) for p in lens], value=str(lens[0]),
                                     description=description,
                                     style={"description_width": "initial"})
    stack = widgets.Stack([widgets.Image(value=images[p], format="png") for p in lens],
                          selected_index=0)
    widgets.jslink((slider, "index"), (stack, "selected_index"))
    return widgets.VBox([slider, stack])
