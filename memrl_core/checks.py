"""Argument checks shared by the environments and the task models (no other dependencies)."""

from __future__ import annotations

from typing import Any

import numpy as np


def check_int(name: str, value: Any, lo: int, hi: int | None = None, owner: str = "") -> int:
    """Return ``value`` as an ``int`` or raise a ``TypeError``/``ValueError`` naming it."""
    allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
    prefix = f"{owner}: " if owner else ""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(
            f"{prefix}{name} must be an integer {allowed}, got {value!r} ({type(value).__name__})"
        )
    if value < lo or (hi is not None and value > hi):
        raise ValueError(f"{prefix}{name} must be an integer {allowed}, got {name}={value}")
    return int(value)
