"""A finite POMDP with a finite horizon, in the paper's notation (Ni et al. 2023, Sec. 2).

A :class:`TabularPOMDP` has hidden states ``s``, actions ``a`` and observations ``o``:

* ``P[s, a, s']`` = P(s_{t+1} = s' | s_t = s, a_t = a), shape ``(S, A, S)``;
* ``O[s, o]`` = P(o_t = o | s_t = s), shape ``(S, Ob)``; ``o_1`` is emitted from ``s_1`` and
  ``o_{t+1}`` from ``s_{t+1}``;
* ``R``: the reward ``r_t`` of taking ``a_t`` in ``s_t``, either ``R[s, a]`` (shape ``(S, A)``),
  ``R[s, a, s']`` (shape ``(S, A, S)``, the reward may depend on the next state), or the same with
  a leading time axis ``R[t - 1, ...]`` (shape ``(T, S, A)`` or ``(T, S, A, S)``) for rewards
  that depend on the step ``t`` (index 0 is the paper's ``t = 1``);
* ``b0[s]`` = P(s_1 = s);
* ``horizon`` ``T >= 1`` actions per episode and a discount ``0 <= gamma <= 1``.

The paper's history is ``h_{1:t} = (o_1, a_1, ..., a_{t-1}, o_t)`` (Sec. 2): here a tuple of
ints that alternates observations and actions, of length ``2t - 1``. Its length-``n`` suffix
``h_{t-n+1:t}`` holds ``n`` observations and the ``n - 1`` actions between them (:func:`suffix`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

History = tuple[int, ...]
"""``h_{1:t} = (o_1, a_1, ..., a_{t-1}, o_t)``: observations at even, actions at odd indices."""


def history_time(history: History) -> int:
    """The step ``t`` of ``h_{1:t}``: a history of length ``2t - 1``."""
    if len(history) % 2 != 1:
        raise ValueError(
            f"history must have odd length 2t - 1 (o_1, a_1, ..., o_t), got length {len(history)}"
        )
    return (len(history) + 1) // 2


def suffix(history: History, n: int) -> History:
    """The length-``n`` suffix ``h_{t-n+1:t}``: the last ``n`` observations and the ``n - 1``
    actions between them. ``n = 0`` is the empty suffix, ``n >= t`` the full history (the
    conventions of the paper's footnote to Sec. 2)."""
    if n < 0:
        raise ValueError(f"suffix length n must be >= 0, got n={n}")
    if n == 0:
        return ()
    return history[max(0, len(history) - (2 * n - 1)):]


def format_history(
    history: History,
    obs_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
) -> str:
    """``h`` as readable text, e.g. ``"O_up -R-> N -R-> J"``."""
    parts = []
    for i, x in enumerate(history):
        if i % 2 == 0:
            parts.append(obs_names[x] if obs_names is not None else f"o{x}")
        else:
            parts.append(f"-{action_names[x] if action_names is not None else f'a{x}'}->")
    return " ".join(parts) if parts else "(empty)"


def _check_stochastic(name: str, array: np.ndarray) -> None:
    """Raise a ``ValueError`` naming ``array`` and the first row that is negative or does not
    sum to 1 (the last axis is the distribution)."""
    if not np.all(np.isfinite(array)):
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(f"{name}{list(index)} is not finite")
    negative = np.argwhere(array < 0)
    if len(negative):
        index = tuple(int(i) for i in negative[0])
        raise ValueError(f"{name}{list(index)} = {array[index]:.6g} is negative, must be >= 0")
    sums = array.sum(axis=-1)
    bad = np.argwhere(np.abs(sums - 1.0) > 1e-6)
    if len(bad):
        index = tuple(int(i) for i in bad[0])
        where = ", ".join(str(i) for i in index)
        label = f"{name}[{where}, :]" if where else name
        raise ValueError(f"{label} sums to {sums[index]:.6g}, must sum to 1")


def _as_array(name: str, value: object) -> np.ndarray:
    """``value`` as a float64 array, or a ``ValueError`` naming it (ragged rows, strings)."""
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        why = ("its rows have different lengths" if "inhomogeneous" in str(e)
               else "it holds entries that are not numbers")
        raise ValueError(f"{name} must be an array of numbers of one regular shape; "
                         f"{why}") from None


def check_flag(name: str, value: object) -> bool:
    """``value`` if it is a bool, else a ``TypeError`` naming ``name``."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


REWARD_LAYOUTS = ("SA", "SAS", "TSA", "TSAS")
"""The layouts of ``R``: ``R[s, a]``, ``R[s, a, s']``, ``R[t - 1, s, a]`` and
``R[t - 1, s, a, s']``."""


def _reward_layout(shape: tuple[int, ...], S: int, A: int, T: int, layout: str | None) -> str:
    """The layout of a reward array of ``shape`` (:data:`REWARD_LAYOUTS`): ``layout`` if given
    (checked against the shape), else the only one that fits."""
    shapes = {"SA": (S, A), "SAS": (S, A, S), "TSA": (T, S, A), "TSAS": (T, S, A, S)}
    if layout is not None:
        if layout not in shapes:
            raise ValueError(f"reward_layout must be one of {REWARD_LAYOUTS}, got {layout!r}")
        if shape != shapes[layout]:
            raise ValueError(f"R must have shape {shapes[layout]} for reward_layout="
                             f"{layout!r}, got {shape}")
        return layout
    fits = [k for k, v in shapes.items() if v == shape]
    if not fits:
        raise ValueError(
            f"R must have shape (S, A)={S, A}, (S, A, S)={S, A, S}, (T, S, A)="
            f"{T, S, A} or (T, S, A, S)={T, S, A, S}, got {shape}")
    if len(fits) > 1:
        raise ValueError(f"R of shape {shape} reads as (S, A, S) and as (T, S, A) because "
                         f"T = S = A = {S}: pass reward_layout='SAS' or 'TSA'")
    return fits[0]


def check_model(model: object) -> TabularPOMDP:
    """``model`` if it is a :class:`TabularPOMDP`, else a ``TypeError`` saying so."""
    if not isinstance(model, TabularPOMDP):
        raise TypeError(f"model must be a TabularPOMDP, got {type(model).__name__}")
    return model


def _names(kind: str, names: Sequence[str] | None, size: int) -> tuple[str, ...] | None:
    if names is None:
        return None
    names = tuple(str(x) for x in names)
    if len(names) != size:
        raise ValueError(f"{kind} must have {size} entries, got {len(names)}")
    return names


@dataclass(frozen=True, eq=False)
class TabularPOMDP:
    """A finite-horizon POMDP ``(S, A, O, P, O, R, b0, T, gamma)``; see the module docstring.

    ``reward_layout`` (one of :data:`REWARD_LAYOUTS`) says how ``R`` is indexed; it may be
    left out unless ``R`` is 3-axis with ``T = S = A``, where ``(S, A, S)`` and ``(T, S, A)``
    have the same shape. The arrays are validated (shapes, non-negative rows summing to 1,
    ``horizon >= 1``, ``0 <= gamma <= 1``) and stored as read-only float64 copies.
    """

    P: np.ndarray
    O: np.ndarray  # noqa: E741  (the paper's observation kernel)
    R: np.ndarray
    b0: np.ndarray
    horizon: int
    gamma: float = 1.0
    state_names: Sequence[str] | None = None
    obs_names: Sequence[str] | None = None
    action_names: Sequence[str] | None = None
    reward_layout: str | None = None
    _reward_table: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        P = _as_array("P", self.P)
        if P.ndim != 3 or P.shape[0] != P.shape[2] or P.shape[0] < 1 or P.shape[1] < 1:
            raise ValueError(f"P must have shape (S, A, S) with S, A >= 1, got {P.shape}")
        S, A = P.shape[0], P.shape[1]
        O = _as_array("O", self.O)  # noqa: E741
        if O.ndim != 2 or O.shape[0] != S or O.shape[1] < 1:
            raise ValueError(f"O must have shape (S={S}, Ob) with Ob >= 1, got {O.shape}")
        b0 = _as_array("b0", self.b0)
        if b0.shape != (S,):
            raise ValueError(f"b0 must have shape (S={S},), got {b0.shape}")
        horizon = self.horizon
        if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer) or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
        horizon = int(horizon)
        if isinstance(self.gamma, bool) or not isinstance(
                self.gamma, int | float | np.integer | np.floating):
            raise TypeError(f"gamma must be a number in [0, 1], got {self.gamma!r}")
        gamma = float(self.gamma)
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must lie in [0, 1], got {gamma}")
        _check_stochastic("P", P)
        _check_stochastic("O", O)
        _check_stochastic("b0", b0)
        R = _as_array("R", self.R)
        layout = _reward_layout(R.shape, S, A, horizon, self.reward_layout)
        if not np.all(np.isfinite(R)):
            index = tuple(int(i) for i in np.argwhere(~np.isfinite(R))[0])
            raise ValueError(f"R{list(index)} is not finite")
        # r̄_t(s, a) = E[r_t | s_t = s, a_t = a] = sum_{s'} P[s, a, s'] R_t[s, a, s'].
        # A reward that does not depend on t is tabulated once and read at every step.
        table = np.einsum("...saz,saz->...sa", R, P) if layout.endswith("SAS") else np.array(R)
        if not layout.startswith("T"):
            table = np.broadcast_to(table, (horizon, S, A))
        for name, value in (("P", P), ("O", O), ("R", R), ("b0", b0), ("_reward_table", table)):
            value.setflags(write=False)
            set_(self, name, value)
        set_(self, "reward_layout", layout)
        set_(self, "horizon", horizon)
        set_(self, "gamma", gamma)
        set_(self, "state_names", _names("state_names", self.state_names, S))
        set_(self, "obs_names", _names("obs_names", self.obs_names, O.shape[1]))
        set_(self, "action_names", _names("action_names", self.action_names, A))

    @property
    def num_states(self) -> int:
        return self.P.shape[0]

    @property
    def num_actions(self) -> int:
        return self.P.shape[1]

    @property
    def num_obs(self) -> int:
        return self.O.shape[1]

    @property
    def reward_table(self) -> np.ndarray:
        """``r̄[t - 1, s, a] = E[r_t | s_t = s, a_t = a]``, shape ``(T, S, A)``."""
        return self._reward_table

    def expected_reward(self, t: int, s: int, a: int) -> float:
        """``E[r_t | s_t = s, a_t = a]`` at the 1-based step ``1 <= t <= T``."""
        if not 1 <= t <= self.horizon:
            raise ValueError(f"t must lie in 1..{self.horizon} (1-based), got t={t}")
        return float(self._reward_table[t - 1, s, a])

    @cached_property
    def same_successors(self) -> np.ndarray:
        """``[s, a, a']``: whether ``a`` and ``a'`` lead from ``s`` to the same successors
        with the same probabilities (to 12 digits), shape ``(S, A, A)``."""
        S, A = self.num_states, self.num_actions
        rows = self.P.reshape(S * A, S)
        row, nxt = np.nonzero(rows > 0)  # by row (s, a), then successor
        prob = np.round(rows[row, nxt], 12)
        count = np.bincount(row, minlength=S * A).reshape(S, A)
        start = (np.cumsum(count) - count.reshape(-1)).reshape(S, A)
        same = np.zeros((S, A, A), dtype=bool)
        for a in range(A):
            for b in range(A):
                states = np.flatnonzero(count[:, a] == count[:, b])
                n = count[states, a]
                owner = np.repeat(np.arange(len(states)), n)
                j = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
                i, k = start[states, a][owner] + j, start[states, b][owner] + j
                differs = (nxt[i] != nxt[k]) | (prob[i] != prob[k])
                same[states, a, b] = np.bincount(owner, differs, minlength=len(states)) == 0
        return same

    def describe_history(self, history: History) -> str:
        """``h`` with this model's observation and action names."""
        return format_history(history, self.obs_names, self.action_names)

    def action_name(self, a: int) -> str:
        return self.action_names[a] if self.action_names is not None else f"a{a}"

    def obs_name(self, o: int) -> str:
        return self.obs_names[o] if self.obs_names is not None else f"o{o}"

    def check_history(self, history: History) -> int:
        """Return ``t`` of ``h_{1:t}`` after checking its symbols lie in range and ``t <= T``."""
        t = history_time(history)
        if t > self.horizon:
            raise ValueError(f"history has t={t} > horizon T={self.horizon}")
        for i, x in enumerate(history):
            size, kind = ((self.num_obs, "observation") if i % 2 == 0
                          else (self.num_actions, "action"))
            if not 0 <= x < size:
                raise ValueError(f"history[{i}] = {x} is not a valid {kind} (0..{size - 1})")
        return t

    def belief(self, history: History) -> np.ndarray:
        """``b_t(s) = P(s_t = s | h_{1:t})`` by Bayes' rule (forward filtering); raises if
        ``h_{1:t}`` has probability 0 under every policy (it is not feasible)."""
        self.check_history(history)
        b = self.b0 * self.O[:, history[0]]
        for i in range(1, len(history), 2):
            if b.sum() <= 0:
                break
            b = b / b.sum()
            b = (b @ self.P[:, history[i], :]) * self.O[:, history[i + 1]]
        total = b.sum()
        if total <= 0:
            raise ValueError(f"history {self.describe_history(history)} is not feasible")
        return b / total


class ModelTooLargeError(ValueError):
    """The model is too large for the chosen method; the message names a method that can cope."""


def random_pomdp(
    seed: int,
    num_states: int = 3,
    num_actions: int = 2,
    num_obs: int = 2,
    horizon: int = 3,
    gamma: float = 1.0,
) -> TabularPOMDP:
    """A random small POMDP for checking theorems: sparse random ``P`` and ``O`` rows (each
    entry kept with probability 1/2, at least one per row), rewards in ``{-1, -0.5, ..., 1}``
    (so that ties between actions happen), and a random ``b0``; reproducible from ``seed``.

    Appendix B's random MDPs and POMDPs, with dense Dirichlet rows (ties are rare), are
    :func:`memrl_core.lengths.tasks.dirichlet_mdp` and its ``dirichlet_pomdp``."""
    for name, value in (("num_states", num_states), ("num_actions", num_actions),
                        ("num_obs", num_obs), ("horizon", horizon)):
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value}")
    rng = np.random.default_rng(seed)

    def rows(*shape: int) -> np.ndarray:
        w = rng.random(shape) * (rng.random(shape) < 0.5)
        empty = w.sum(axis=-1) == 0
        w[empty, rng.integers(shape[-1], size=int(empty.sum()))] = 1.0
        return w / w.sum(axis=-1, keepdims=True)

    P = rows(num_states, num_actions, num_states)
    O = rows(num_states, num_obs)  # noqa: E741
    R = rng.integers(-2, 3, size=(num_states, num_actions)) / 2
    return TabularPOMDP(P, O, R, rows(num_states), horizon, gamma)


def boat_mdp(horizon: int = 6, reward_on_entry: bool = True) -> TabularPOMDP:
    """The MDP of the paper's Appendix A figure ("c(pi*) may be not unique"), as a POMDP whose
    observation is the state. States P1..P7, actions x, y, start P1, ``gamma = 1``:
    P1 -x-> P1, P1 -y-> P2, P2 -x-> P3, P2 -y-> P5, then P3 -> P4 -> P7, P5 -> P6 -> P7 and P7
    absorbing, whatever the action. The node rewards are 0, 0, -1, +1, +1, -1, +5.

    ``reward_on_entry`` [True] pays a node's reward on entering it, ``r_t = R(s_{t+1})``, the
    reading that gives the paper's ``c(pi1*) = 3``, ``c(pi2*) = 2``; False pays it on leaving,
    ``r_t = R(s_t)``, which delays every difference by one step (4 and 3).

    Those values need ``horizon >= 5`` (``>= 6`` paid on leaving): the comparison at P1 runs
    through the path x, y, x, which is optimal only while P1 at ``t = 2`` has at least four
    actions left (with three, staying at P1 once more is better). At ``T = 4`` the two
    policies of :func:`memrl_core.lengths.exact.boat_policies` have ``c = 4`` and ``2``.
    """
    lowest = 5 if reward_on_entry else 6
    if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer) or (
            horizon < lowest):
        raise ValueError(f"horizon must be an integer >= {lowest} for reward_on_entry="
                         f"{reward_on_entry} (the figure's c(pi1*), c(pi2*) need it), "
                         f"got {horizon!r}")
    return boat_model(int(horizon), check_flag("reward_on_entry", reward_on_entry))


def boat_model(horizon: int, reward_on_entry: bool) -> TabularPOMDP:
    """:func:`boat_mdp` at any horizon ``>= 1``, for showing where its values fail."""
    names = ("P1", "P2", "P3", "P4", "P5", "P6", "P7")
    node_reward = np.array([0, 0, -1, 1, 1, -1, 5], dtype=float)
    nxt = {0: (0, 1), 1: (2, 4), 2: (3, 3), 3: (6, 6), 4: (5, 5), 5: (6, 6), 6: (6, 6)}
    P = np.zeros((7, 2, 7))
    for s, (sx, sy) in nxt.items():
        P[s, 0, sx] = P[s, 1, sy] = 1.0
    if reward_on_entry:
        R = np.broadcast_to(node_reward, (7, 2, 7)).copy()
    else:
        R = np.broadcast_to(node_reward[:, None], (7, 2)).copy()
    b0 = np.eye(7)[0]
    return TabularPOMDP(P, np.eye(7), R, b0, horizon, 1.0, names, names, ("x", "y"))


def delayed_choice_mdp(n: int, horizon: int | None = None) -> TabularPOMDP:
    """A choice credited ``n`` steps later (the sparse-reward case of Sec. 2.2): at the start
    ``s_0`` action ``good`` (1) or ``bad`` (0) enters one of two corridors of ``n - 1`` cells;
    only leaving the end of the good corridor pays 1 (at step ``n``), then an absorbing cell.
    Observations are the states (an MDP). ``horizon`` defaults to ``n + 1``.

    ``c(s_0) = n``: the two actions' ``G_k`` agree for ``k < n`` and differ at ``k = n``.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    T = n + 1 if horizon is None else horizon
    # states: 0 start, 1..n-1 good corridor, n..2n-2 bad corridor, 2n-1 absorbing end
    S = 2 * n
    end = S - 1
    P = np.zeros((S, 2, S))
    R = np.zeros((S, 2, S))
    good = [*range(1, n), end]  # cells after the start, the last "cell" is the end
    bad = [*range(n, 2 * n - 1), end]
    P[0, 1, good[0]] = P[0, 0, bad[0]] = 1.0
    if n == 1:
        R[0, 1, end] = 1.0
    for path, pays in ((good, 1.0), (bad, 0.0)):
        for here, there in zip(path[:-1], path[1:], strict=True):
            P[here, :, there] = 1.0
            if there == end:
                R[here, :, there] = pays
    P[end, :, end] = 1.0
    return TabularPOMDP(P, np.eye(S), R, np.eye(S)[0], T, 1.0, action_names=("bad", "good"),
                        reward_layout="SAS")
