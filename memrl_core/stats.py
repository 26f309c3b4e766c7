"""Statistics over seeds: the mean and its 95% confidence interval, the paper's protocol.

The paper (Appendix, "Plotting details") reports the mean over seeds with its 95% confidence
interval. Here the interval is the normal one, ``mean ± 1.96 · s / sqrt(n)`` with the sample
standard deviation ``s`` of ``n`` seeds (zero width for one seed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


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
