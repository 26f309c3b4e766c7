"""Plots in the paper's protocol: the mean over seeds with a 95% confidence band.

The paper (Appendix, "Plotting details") shows the mean and its 95% confidence interval over
seeds. Here the interval is the normal one, ``mean ± 1.96 · s / sqrt(n)`` with the sample standard
deviation ``s`` of ``n`` seeds (zero width for one seed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes


def mean_ci95(
    samples: np.ndarray | Sequence[float], axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and half-width of the normal 95% confidence interval along ``axis``."""
    x = np.asarray(samples, dtype=float)
    n = x.shape[axis]
    if n == 0:
        raise ValueError("samples must hold at least one value along the chosen axis")
    mean = x.mean(axis=axis)
    if n == 1:
        return mean, np.zeros_like(mean)
    return mean, 1.96 * x.std(axis=axis, ddof=1) / np.sqrt(n)


def plot_mean_ci(
    ax: Axes, x: Sequence[float], samples: np.ndarray, label: str, **kwargs
) -> None:
    """Draw the mean of ``samples`` (shape ``[seeds, len(x)]``) against ``x`` with its 95% band."""
    mean, half = mean_ci95(samples, axis=0)
    (line,) = ax.plot(x, mean, label=label, **kwargs)
    ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.2, linewidth=0)
