"""Argument checks shared by the environments, the task models and the configs (no other
dependencies): :func:`check_int`, and the :class:`Range` of a number with :func:`check_number`
and :func:`check_fields` (every field of a config dataclass, each against its
``metadata["range"]``), whose errors name the option and its allowed values."""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from typing import Any

import numpy as np

# Upper bounds of the options: far above every run of the paper (T <= 1500, 128-wide models, a
# few thousand episodes), low enough that a typo fails at once instead of exhausting memory or
# running for ever.
MAX_HORIZON = 100_000
MAX_COUNT = 10**9  # episodes, steps, replay slots
MAX_ENVS = 4096  # environments stepped together (collection and evaluation)
MAX_WIDTH = 16_384  # layer widths and embedding sizes
MAX_LAYERS = 64
MAX_BATCH = 65_536
MAX_UPDATE_RATE = 1000.0  # gradient updates per step or per episode
MAX_SEED = 2**32 - 1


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


@dataclass(frozen=True)
class Range:
    """The allowed values of a number: ``lo .. hi``, each end open or closed."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, x: float) -> bool:
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def text(self, integer: bool) -> str:
        kind = "an integer" if integer else "a finite number"
        lo, hi = (f"{v:g}" if isinstance(v, float) else str(v) for v in (self.lo, self.hi))
        if self.lo == -math.inf and self.hi == math.inf:
            return kind
        if self.hi == math.inf:
            return f"{kind} {'>' if self.lo_open else '>='} {lo}"
        if self.lo == -math.inf:
            return f"{kind} {'<' if self.hi_open else '<='} {hi}"
        return f"{kind} in {'(' if self.lo_open else '['}{lo}, {hi}{')' if self.hi_open else ']'}"


def check_render_mode(render_mode: str | None, metadata: dict[str, Any]) -> str | None:
    """``render_mode`` if it is ``None`` or one of ``metadata["render_modes"]`` (Gymnasium's
    convention), else a ``ValueError`` listing them."""
    if render_mode is not None and render_mode not in metadata["render_modes"]:
        raise ValueError(f"render_mode must be one of {metadata['render_modes']} or None, "
                         f"got {render_mode!r}")
    return render_mode


def check_step(done: bool, action_space: Any, action: Any) -> None:
    """The guards of a grid env's ``step`` (four moves): ``RuntimeError`` once the episode has
    ended (or before ``reset()``), ``ValueError`` for an action outside ``action_space``."""
    if done:
        raise RuntimeError(
            "step() called after the episode ended (or before reset()): call reset() first")
    if not action_space.contains(action):
        raise ValueError(
            f"action must be an integer in {{0, 1, 2, 3}} (L, R, U, D), got {action!r}")


def check_number(name: str, value: Any, allowed: Range, integer: bool, owner: str = "") -> None:
    """Raise a ``TypeError`` (not a number, or not an integer where one is needed) or a
    ``ValueError`` (NaN, infinite, or outside ``allowed``) whose message names ``name`` and the
    allowed values; ``owner`` prefixes it (e.g. ``"agent"``)."""
    prefix = f"{owner}: " if owner else ""
    wanted = f"{prefix}{name} must be {allowed.text(integer)}"
    number_types = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool | np.bool_) or not isinstance(value, number_types):
        raise TypeError(f"{wanted}, got {value!r} ({type(value).__name__})")
    if not (integer or math.isfinite(value)) or value not in allowed:
        raise ValueError(f"{wanted}, got {name}={value}")


def check_value(name: str, value: Any, tp: Any, allowed: Range, owner: str = "") -> None:
    """Check ``value`` against a dataclass field's annotation ``tp`` (``int``, ``float``,
    ``bool``, ``str``, ``dict``, ``tuple[int, ...]``, each optionally ``| None``); numbers
    must lie in ``allowed``, and so must each entry of a tuple of integers."""
    args = typing.get_args(tp)
    if type(None) in args:
        if value is None:
            return
        tp = next(a for a in args if a is not type(None))
    prefix = f"{owner}: " if owner else ""
    if tp in (int, float):
        check_number(name, value, allowed, tp is int, owner)
    elif tp is bool and not isinstance(value, bool | np.bool_):
        raise TypeError(f"{prefix}{name} must be true or false, got {value!r}")
    elif tp is str and not isinstance(value, str):
        raise TypeError(f"{prefix}{name} must be a string, got {value!r}")
    elif (tp is dict or typing.get_origin(tp) is dict) and not isinstance(value, dict):
        raise TypeError(f"{prefix}{name} must be a dict (a JSON object), got {value!r}")
    elif typing.get_origin(tp) is tuple:
        if isinstance(value, str) or not isinstance(value, list | tuple) or not value:
            raise TypeError(f"{prefix}{name} must be a non-empty list of integers, "
                            f"got {value!r}")
        for i, v in enumerate(value):
            check_number(f"{name}[{i}]", v, allowed, True, owner)


def check_fields(obj: Any, owner: str = "", limits: dict[str, Range] | None = None) -> None:
    """:func:`check_value` on every field of the dataclass ``obj`` (and of the dataclasses it
    nests); a field's range is its ``metadata["range"]``, else ``limits[name]``, else any
    finite number."""
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(hints[f.name]):
            if not isinstance(value, hints[f.name]):
                raise TypeError(f"{f.name} must be a {hints[f.name].__name__}, got {value!r}")
            check_fields(value, owner, limits)
            continue
        allowed = f.metadata.get("range") or (limits or {}).get(f.name) or Range()
        check_value(f.name, getattr(obj, f.name), hints[f.name], allowed, owner)
