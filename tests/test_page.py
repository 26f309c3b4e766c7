"""Text and figures fit the book's column: printed text is wrapped to the characters that show,
each figure of the committed results is drawn at the column's width, and each encoder has one
colour in every figure.

The column's size is the built book's, measured in Chromium at a 1280 px window: a 688 px
text column, and 16 px of padding each side of an output block, whose 14 px monospace font is
8.43 px per character ((688 - 32) / 8.43 = 77.8 characters show)."""

from __future__ import annotations

import colorsys
import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from PIL import Image  # noqa: E402

from memrl_core.experiments import load_results  # noqa: E402
from memrl_core.experiments.pixel_figures import (  # noqa: E402
    curves_figure,
    draw_phases,
    phase_frames,
    summary_figure,
)
from memrl_core.experiments.specs import GPT_1, GPT_2, LSTM, Arm  # noqa: E402
from memrl_core.models.history import SEQ_ENCODERS  # noqa: E402
from memrl_core.page import FIGURE_WIDTH, per_seed_text, wrap  # noqa: E402
from memrl_core.plotting import (  # noqa: E402
    ENCODER_COLORS,
    arm_colors,
    decoupling_figure,
    experiment_figure,
    figure_png,
    frames_figure,
)

COLUMN_PX = 688
CHARS_SHOWN = int((COLUMN_PX - 2 * 16) / 8.43)  # 77


def test_wrap_keeps_every_word_in_order_on_lines_that_show_whole():
    words = [f"word{i}" for i in range(60)] + ["passive-reward-memory"]
    text = " ".join(words) + "\n\nsecond paragraph"
    out = wrap(text, indent="   ")
    lines = out.split("\n")
    assert max(len(line) for line in lines) <= CHARS_SHOWN - 1
    assert out.split() == text.split()  # nothing lost, nothing reordered
    assert "" in lines  # the empty line between the paragraphs stays
    first = lines.index("")
    assert all(line.startswith("   ") for line in lines[1:first])  # continuation lines
    assert "passive-reward-memory" in out.split()  # a hyphenated name is not broken
    assert wrap("short line") == "short line"
    with pytest.raises(ValueError, match="indent must be shorter than 38"):
        wrap("x", indent=" " * 40)


def test_per_seed_text_puts_each_arm_over_its_rows_and_fits():
    cap = Arm("gpt", 1, 1, attn_cap=3.0)
    rows = [{"arm": LSTM, "T": 10, "mean": 0.88, "ci95": 0.1712, "values": [1.0, 0.55]},
            {"arm": LSTM, "T": 200, "mean": -0.5, "ci95": 0.0, "values": [-0.5, -0.5]},
            {"arm": cap, "T": 10, "mean": 1.0, "ci95": 0.0, "values": [1.0] * 20}]
    lines = per_seed_text(rows).split("\n")
    assert lines[:3] == ["  LSTM",
                         "    T =  10: +0.880 ± 0.171  (seeds: 1.00, 0.55)",
                         "    T = 200: -0.500 ± 0.000  (seeds: -0.50, -0.50)"]
    assert lines[3] == "  GPT (1 layer, 1 head, cap 3)"
    # 20 seeds do not fit one line: after the 37 characters up to "(seeds: ", 6 values of 6
    # characters fit in 76, then 11 a line after the 6-space indent: 6 + 11 + 3 on 3 lines
    assert len(lines) == 7
    seed_parts = [lines[4].split("(seeds: ")[1], *lines[5:]]
    assert [part.count("1.00") for part in seed_parts] == [6, 11, 3]
    assert all(line.startswith("      1.00") for line in lines[5:])
    assert all(len(line) <= CHARS_SHOWN - 1 for line in lines)
    where = per_seed_text(rows[:1], where=lambda r: f"phase 2 = {r['T'] // 2}", digits=2)
    assert where.split("\n")[1] == "    phase 2 = 5: +0.88 ± 0.17  (seeds: 1.00, 0.55)"
    one = {"arm": LSTM, "T": 50, "mean": 1.0, "ci95": 0.0, "values": [1.0]}
    assert per_seed_text([one], digits=2).split("\n")[1] == "    T =  50: +1.00  (seed: 1.00)"
    with pytest.raises(ValueError, match="digits must be in 1..4"):
        per_seed_text(rows, digits=0)


def _hue(color: str) -> float:
    return colorsys.rgb_to_hsv(*to_rgb(color))[0] * 360


def test_each_encoder_has_its_colour_in_every_figure():
    assert set(ENCODER_COLORS) == set(SEQ_ENCODERS)
    assert to_rgb(arm_colors([LSTM, GPT_1])[LSTM]) == to_rgb("tab:blue")
    assert to_rgb(arm_colors([GPT_1])[GPT_1]) == to_rgb("tab:orange")
    assert arm_colors([GPT_1, LSTM]) == arm_colors([LSTM, GPT_1])  # order of the arms
    gpts = [Arm("gpt", 1, 1), Arm("gpt", 2, 2), Arm("gpt", 4, 4)]
    shades = arm_colors(gpts)
    assert len(set(shades.values())) == 3  # three arms of one encoder, told apart
    # ... by lightness (light to dark in order), in orange's hue range (tab:orange is 28°)
    value = [colorsys.rgb_to_hsv(*to_rgb(shades[a]))[2] for a in gpts]
    assert value == sorted(value, reverse=True)
    assert all(15 <= _hue(c) <= 40 for c in shades.values())
    assert all(195 <= _hue(c) <= 225 for c in arm_colors([Arm("lstm", 1), Arm("lstm", 2)])
               .values())  # tab:blue is 205°
    with pytest.raises(ValueError, match="arm encoders must be in"):
        arm_colors([Arm("rnn")])


def _width_px(fig) -> int:
    """The width the figure is shown at in a notebook: the inline backend's tight box."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return Image.open(io.BytesIO(buf.getvalue())).size[0]


def test_the_chapters_figures_are_drawn_at_the_columns_width():
    passive = load_results("passive-tmaze", "full")
    active = load_results("active-tmaze", "full")
    vm = load_results("visual-match", "full")
    p = vm.grid[0]
    from memrl_core.envs.scripted import visual_match_oracle
    from memrl_core.envs.visual_match import PassiveVisualMatch

    frames = phase_frames(PassiveVisualMatch(phase2_len=10, phase1_len=2, phase3_len=9),
                          visual_match_oracle, seed=1)
    figures = {
        "experiment": experiment_figure(passive),
        "decoupling": decoupling_figure(passive, active, GPT_1, GPT_2),
        "pixel summary": summary_figure(vm, {}),
        "pixel curves": curves_figure(vm, p),
        "phases": draw_phases(frames, "Passive Visual Match, the oracle playing"),
    }
    widths = {name: _width_px(fig) for name, fig in figures.items()}
    # Not wider than the column (never scaled down), and not much narrower.
    assert all(0.85 * COLUMN_PX <= w <= COLUMN_PX for w in widths.values()), widths


def test_a_precomputed_figure_shows_at_the_columns_width():
    fig, ax = plt.subplots(figsize=(FIGURE_WIDTH, 3))
    ax.plot([0, 1])
    width = Image.open(io.BytesIO(figure_png(fig))).size[0]
    assert 0.95 * COLUMN_PX <= width <= COLUMN_PX, width


@pytest.mark.parametrize("shape, ncols", [((48, 48), 1), ((48, 960), 1), ((48, 112), 3)])
def test_rendered_frames_fill_the_column_whatever_their_aspect(shape, ncols):
    """A square cell, a 20:1 corridor and a grid of frames: each figure is drawn between 0.85
    of the column and the column, cropped tight as an inline figure is."""
    frames = [np.zeros((*shape, 3), dtype=np.uint8)] * (2 * ncols)
    fig = frames_figure(frames, [f"frame {i}" for i in range(len(frames))], ncols=ncols)
    assert 0.85 * COLUMN_PX <= _width_px(fig) <= COLUMN_PX


def test_frames_keep_one_scale_on_a_shared_canvas():
    small, large = np.zeros((10, 20, 3), np.uint8), np.zeros((10, 200, 3), np.uint8)
    fig = frames_figure([small, large], ["small", "large"])
    a, b = fig.axes
    assert a.get_xlim() == b.get_xlim() == (0.0, 200.0)
    plt.close(fig)
    with pytest.raises(ValueError, match="canvas must hold every frame"):
        frames_figure([large], ["large"], canvas=(10, 100))
    with pytest.raises(ValueError, match="ncols must be an integer >= 1"):
        frames_figure([small], ["small"], ncols=0)


def test_shell_line_breaks_a_long_command_where_a_shell_joins_it_again():
    import shlex

    from memrl_core.page import shell_line

    words = ["python", "-m", "memrl_core", "reproduce", "passive-long-half-fp32-continued",
             "--budget", "full"]
    text = shell_line(words)
    assert max(map(len, text.splitlines())) <= 76 and len(text.splitlines()) == 2
    # a shell drops each backslash-newline, so the words come back whole
    assert shlex.split(text.replace("\\\n", " ")) == words
    assert shell_line(words[:4]) == "python -m memrl_core reproduce"
    assert shell_line(["a", "b", "c"], width=6) == "a b \\\n    c"


def test_row_table_puts_each_name_above_its_cells_only_where_they_do_not_fit():
    from memrl_core.page import row_table

    rows = [("a", "1  2"), ("bbb", "3  4")]
    assert row_table("run", "x  y", rows, width=20) == ["run x  y", "a   1  2", "bbb 3  4"]
    assert row_table("", "x  y", rows, width=20, min_name=5) == [
        "      x  y", "a     1  2", "bbb   3  4"]
    # 3 + 1 + 4 = 8 characters do not fit in 7
    assert row_table("run", "x  y", rows, width=7) == ["run", "  x  y", "a", "  1  2",
                                                       "bbb", "  3  4"]
    assert row_table("", "x  y", rows, width=7)[0] == "  x  y"
