"""The ipywidgets controls the chapters share.

Two kinds, for the two ways a chapter is read:

* **static book** (no kernel): :func:`precomputed_pages` shows one of several precomputed
  pages, chosen with a ``SelectionSlider`` ``jslink``-ed to a ``Stack``; the link runs in the
  browser, so the control stays live in the HTML page. :func:`precomputed_switch` does it for
  figures (PNG bytes), :func:`learning_curve_switch` for the learning curves of an experiment by
  ``T``, and :func:`precomputed_grid` for pages indexed by two keys (toggle buttons and a
  slider); :func:`text_page` makes a page of printed text.
* **Jupyter** (a kernel): :func:`live_training` lets the reader choose ``T`` and the encoder,
  trains one run at the spec's ``quick`` budget with a progress bar, and plots its learning
  curve over the committed ``full``-budget curve of the same arm and ``T``
  (:func:`train_live` and :func:`plot_live_vs_committed` do the work, and run without widgets).
  In the static book, controls that no ``jslink`` drives (these, and any ``interact``) are
  shown disabled under a notice that they need a kernel (``_static/static_widgets.js``).
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from pathlib import Path

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from memrl_core.experiments.results import WORK_ROOT, ExperimentResults
from memrl_core.experiments.specs import Arm, ExperimentSpec
from memrl_core.page import FIGURE_WIDTH
from memrl_core.plotting import (
    arm_colors,
    figure_png,
    plot_learning_curves,
    plot_mean_ci,
    steps_axis,
)
from memrl_core.train import TrainResult, train


def text_page(text: str) -> widgets.HTML:
    """``text`` (printed output) as a page for :func:`precomputed_pages`, in a ``<pre>`` block."""
    return widgets.HTML(f"<pre>{html.escape(text)}</pre>")


def precomputed_pages(pages: Mapping[str, widgets.Widget], description: str) -> widgets.VBox:
    """A slider over ``pages`` (label -> widget) that shows the chosen one.

    The slider's ``index`` is ``jslink``-ed to the ``Stack``'s ``selected_index``: the switch
    happens in the browser, with or without a kernel."""
    if not pages:
        raise ValueError("pages must hold at least one (label, widget) pair")
    labels = list(pages)
    slider = widgets.SelectionSlider(options=labels, value=labels[0], description=description,
                                     continuous_update=True)
    stack = widgets.Stack([pages[k] for k in labels], selected_index=0)
    widgets.jslink((slider, "index"), (stack, "selected_index"))
    return widgets.VBox([slider, stack])


def precomputed_switch(images: Mapping[str, bytes], description: str = "T") -> widgets.VBox:
    """:func:`precomputed_pages` over figures: ``images`` maps each label to PNG bytes."""
    return precomputed_pages({k: widgets.Image(value=png, format="png")
                              for k, png in images.items()}, description)


def precomputed_grid(pages: Mapping[str, Mapping[str, widgets.Widget]], row: str,
                     column: str) -> widgets.VBox:
    """Pages indexed by two keys: toggle buttons choose the outer key (``row``), a slider the
    inner one (``column``); every outer key must have the same inner keys, in the same order.

    Both controls are ``jslink``-ed (the buttons to a ``Stack`` of ``Stack`` s, the slider to
    each inner ``Stack``), so the page of the chosen pair shows with or without a kernel."""
    rows = list(pages)
    if not rows or not pages[rows[0]]:
        raise ValueError("pages must hold at least one outer key with at least one page")
    columns = list(pages[rows[0]])
    for r in rows:
        if list(pages[r]) != columns:
            raise ValueError(f"{row} {r!r} has the {column} values {list(pages[r])}, "
                             f"not {columns}")
    buttons = widgets.ToggleButtons(options=rows, value=rows[0], description=row)
    slider = widgets.SelectionSlider(options=columns, value=columns[0], description=column,
                                     continuous_update=True)
    inner = [widgets.Stack([pages[r][c] for c in columns], selected_index=0) for r in rows]
    outer = widgets.Stack(inner, selected_index=0)
    widgets.jslink((buttons, "index"), (outer, "selected_index"))
    for stack in inner:
        widgets.jslink((slider, "index"), (stack, "selected_index"))
    return widgets.VBox([buttons, slider, outer])


def learning_curve_switch(results: ExperimentResults, metric: str = "eval_success",
                          arms: list[Arm] | None = None) -> widgets.VBox:
    """:func:`precomputed_switch` over the learning curves of ``results``, one figure per ``T``."""
    images = {}
    for T in results.Ts:
        fig, ax = plt.subplots(figsize=(FIGURE_WIDTH, 3.4))
        plot_learning_curves(ax, results, T, metric, arms)
        ax.legend(fontsize=8)
        fig.tight_layout()
        images[str(T)] = figure_png(fig)
    return precomputed_switch(images, description="T")


def train_live(spec: ExperimentSpec, arm: Arm, T: int, seed: int = 0,
               work_root: Path | None = None, progress: bool = True) -> TrainResult:
    """Train ``arm`` on the spec's task at ``T`` with the ``quick`` budget's episodes and
    schedule, in ``runs/quick/<run-id>`` (a finished run there is read back, not retrained)."""
    if arm not in spec.arms:
        raise ValueError(f"arm must be one of {[a.label for a in spec.arms]}, got {arm.label}")
    run = spec.run("quick", arm, T, seed)
    root = Path(work_root) if work_root is not None else WORK_ROOT
    return train(run.config(), root / "quick" / run.run_id, progress=progress)


def plot_live_vs_committed(ax: Axes, live: TrainResult, results: ExperimentResults, arm: Arm,
                           T: int, metric: str = "eval_success") -> None:
    """The live run's learning curve over the committed curve (mean and 95% CI over seeds) of
    the same arm at the same ``T``, when the committed results have it."""
    runs = results.select(arm, T)
    if runs:
        plot_mean_ci(ax, runs[0].log["env_steps"], np.stack([r.log[metric] for r in runs]),
                     label=f"committed: {arm.label}, {len(runs)} seeds, "
                           f"{results.spec.full.num_episodes} episodes",
                     color=arm_colors([arm])[arm])
    steps = [row["env_steps"] for row in live.log]
    ax.plot(steps, [row[metric] for row in live.log], color="black", marker=".",
            label=f"live: {arm.label}, 1 seed, {int(live.log[-1]['episodes'])} episodes")
    ax.axhline(results.spec.reference, color="gray", linestyle="--",
               label=results.spec.reference_label)
    steps_axis(ax)
    ax.set_ylabel(metric.replace("eval_", "greedy "))
    ax.set_ylim(-1.05 if metric == "eval_return" else -0.05, 1.05)
    ax.set_title(f"{results.spec.task}, T = {T}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def live_training(spec: ExperimentSpec, results: ExperimentResults) -> widgets.VBox:
    """Choose ``T`` (the committed grid) and the encoder, press *Train*: a quick run trains
    with a progress bar and its learning curve is drawn over the committed one."""
    T_box = widgets.Dropdown(options=list(spec.full.grid), value=spec.full.grid[0],
                             description="T")
    arm_box = widgets.Dropdown(options=[(a.label, a) for a in spec.arms], value=spec.arms[0],
                               description="encoder")
    button = widgets.Button(description=f"Train ({spec.quick.num_episodes} episodes)",
                            button_style="primary", layout=widgets.Layout(width="auto"))
    out = widgets.Output()

    def on_click(_: widgets.Button) -> None:
        button.disabled = True
        out.clear_output()
        with out:
            live = train_live(spec, arm_box.value, T_box.value)
            fig, ax = plt.subplots(figsize=(FIGURE_WIDTH, 3.4))
            plot_live_vs_committed(ax, live, results, arm_box.value, T_box.value)
            fig.tight_layout()
            plt.show()
        button.disabled = False

    button.on_click(on_click)
    return widgets.VBox([widgets.HBox([T_box, arm_box, button]), out])
