"""The size of the book's content column, which every printed line and every figure fits.

Measured in the built book (``scripts/check_book_in_browser.py`` fails a page whose outputs
overflow it): at a window of 1280 px the text column of a page is 688 px wide; an output or
code block has 16 px of padding each side and the theme's monospace font (14 px) is 8.43 px
per character, so a line of 77 characters shows whole. Lines are wrapped at
:data:`TEXT_COLUMNS`, one less. Matplotlib's inline backend draws a figure at 100 dpi and crops
it to what it draws plus 0.1 inch each side, so a figure :data:`FIGURE_WIDTH` inches wide is
at most 680 px: drawn at the column's width, never scaled down.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

TEXT_COLUMNS = 76
"""Characters per line of printed text and of code that show whole in the column."""

def row_table(title: str, header: str, rows: Sequence[tuple[str, str]], width: int = TEXT_COLUMNS,
              min_name: int = 0) -> list[str]:
    """The lines of a table with a row per item: its name, then its cells (``title`` heads the
    names, ``header`` the cells), the names in a column at least ``min_name`` wide. Where the
    longest name leaves the cells no room within ``width``, each name stands on a line of its
    own above its cells."""
    column = max([min_name, len(title), *(len(name) for name, _ in rows)])
    if column + 1 + len(header) <= width:
        return [f"{title:{column}s} {header}",
                *(f"{name:{column}s} {cells}" for name, cells in rows)]
    return [*([title] if title else []), f"  {header}",
            *(line for name, cells in rows for line in (name, f"  {cells}"))]


FIGURE_DPI = 100
"""The dots per inch of an inline figure (and of a precomputed figure in a widget)."""

FIGURE_WIDTH = 6.6
"""Inches: a figure this wide at :data:`FIGURE_DPI` fills the column (660 to 680 of its 688 px,
with the inline backend's padding)."""


def wrap(text: str, indent: str = "  ") -> str:
    """``text`` wrapped to :data:`TEXT_COLUMNS`, each paragraph (a line of ``text``) on its
    own, its continuation lines indented by ``indent``."""
    if len(indent) >= TEXT_COLUMNS // 2:
        raise ValueError(f"indent must be shorter than {TEXT_COLUMNS // 2} characters, "
                         f"got {len(indent)}")
    return "\n".join(textwrap.fill(line, width=TEXT_COLUMNS, subsequent_indent=indent,
                                   break_on_hyphens=False) if line.strip() else ""
                     for line in text.split("\n"))


def shell_line(words: Sequence[str], width: int = TEXT_COLUMNS) -> str:
    """The shell command of ``words``, broken after a word with a backslash where the line
    would pass ``width``, its continuation lines indented by 4 (a shell reads it unchanged)."""
    lines = [words[0]]
    for word in words[1:]:
        if len(lines[-1]) + 1 + len(word) + 2 > width:  # room for " \\" at the end
            lines[-1] += " \\"
            lines.append("    " + word)
        else:
            lines[-1] += " " + word
    return "\n".join(lines)


def per_seed_text(rows: Iterable[Mapping[str, Any]],
                  where: Callable[[Mapping[str, Any]], str] | None = None,
                  digits: int = 3) -> str:
    """Rows of final performance (as :func:`memrl_core.experiments.final_table` makes them:
    ``arm``, ``T``, ``mean``, ``ci95``, ``values``) as text that fits the column: each arm's
    label on a line of its own, then a line per row with ``where(row)`` (``T = ...`` by
    default), the mean ± its 95% CI half-width (``digits`` decimals; none for one seed, which
    has no interval) and the per-seed values."""
    if digits not in range(1, 5):
        raise ValueError(f"digits must be in 1..4, got {digits!r}")
    lines, arm = [], None
    for row in rows:
        if row["arm"] != arm:
            arm = row["arm"]
            lines.append(f"  {arm.label}")
        at = where(row) if where is not None else f"T = {row['T']:3d}"
        seeds = ", ".join(f"{v:.2f}" for v in row["values"])
        several = len(row["values"]) > 1
        interval = f" ± {row['ci95']:.{digits}f}" if several else ""
        lines.append(wrap(f"    {at}: {row['mean']:+.{digits}f}{interval}"
                          f"  (seed{'s' * several}: {seeds})", indent=" " * 6))
    return "\n".join(lines)
