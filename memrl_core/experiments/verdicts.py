"""Whether our numbers reproduce a claim of the paper, decided by a rule instead of by hand.

A :class:`Claim` is one sentence of the paper as data: the experiment it is about, the arms it
names, the metric, the range of lengths it speaks of, the kind of statement it is
(:class:`Kind`) and the paper's own number, as text. :func:`verdict` applies the rule of the
claim's kind to our :class:`Estimate` s (mean and 95% interval over seeds of the final
performance, at each length we ran) and returns one of four words: ``reproduced``,
``partly reproduced``, ``not reproduced`` or ``untested``. :class:`ClaimTable` shows the claims
of a chapter, their verdicts and the rules that decided them, as HTML and as text.

Which lengths count (the same for every kind, :data:`TESTED_RULE`): a length is *tested* when
it lies in the claim's range and every arm the claim names has results there from at least two
seeds (one seed has no interval). No tested length: ``untested``. The rule of each kind is the
docstring of its condition below (:data:`RULES`), so the chapters print the very text that the
code applies.

:data:`CLAIMS` holds the claims of the four experiment chapters; :func:`sweep_estimates` and
:func:`occlusion_estimates` turn their results into estimates.

The results page of the book: :func:`findings` judges every claim on the committed results
(:func:`judge`: ``untested`` while a sweep has no run of an arm yet), with the scale of each
experiment (:func:`scale_of`) and its chapter (:data:`CHAPTERS`), adds the Table 1 row
(:func:`table1_finding`, by :data:`TABLE1_RULE`), and :class:`FindingsTable` shows them.
"""

from __future__ import annotations

import html
import math
import textwrap
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from memrl_core.experiments.occlusion import summary_table
from memrl_core.experiments.results import (
    ExperimentResults,
    RunResult,
    final_table,
    load_results,
    milestones,
    overestimate,
    peak,
    run_bound,
    solved_spells,
    with_continuations,
)
from memrl_core.experiments.specs import (
    GPT_1,
    GPT_1_QK,
    GPT_2,
    GPT_2_QK,
    GPT_4,
    GPT_4_QK,
    LSTM,
    NSTEP,
    OCCLUSION_ARMS,
    TASK_NAMES,
    Arm,
    get_experiment,
)
from memrl_core.lengths.table1 import TABLE1, Table1Entry, compute_table1
from memrl_core.page import row_table
from memrl_core.stats import mean_ci95

REPRODUCED = "reproduced"
PARTLY = "partly reproduced"
NOT_REPRODUCED = "not reproduced"
UNTESTED = "untested"
MIN_SEEDS = 2

Point = int | str
"""Where a number was measured: a length (``T``, a phase-2 length) or the name of a task."""


@dataclass(frozen=True)
class Estimate:
    """The final performance of one arm at one point: mean over ``n`` seeds and the half-width
    ``ci95`` of its normal 95% interval."""

    mean: float
    ci95: float
    n: int

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.ci95)):
            raise ValueError(f"an estimate needs a finite mean and interval, got {self}")
        if self.ci95 < 0 or self.n < 1:
            raise ValueError(f"an estimate needs ci95 >= 0 and n >= 1, got {self}")

    @property
    def low(self) -> float:
        return self.mean - self.ci95

    @property
    def high(self) -> float:
        return self.mean + self.ci95


Estimates = Mapping[Arm, Mapping[Point, Estimate]]
"""Our numbers for one experiment and metric: ``estimates[arm][point]``."""


class Kind(Enum):
    """What a claim says, and so which rule judges it."""

    AT_LEAST = "at least"
    AT_LINE = "at the line"
    ABOVE = "above"
    NOT_ABOVE = "not above"
    DEGRADES = "degrades"


def _at_least(e: Sequence[Estimate], level: float) -> bool:
    """At least a level (for example "success ≈ 1 at every T"): at a tested length, the claim
    holds if every arm's mean is at least the level. Reproduced: it holds at every tested
    length; partly reproduced: at some; not reproduced: at none."""
    return all(x.mean >= level for x in e)


def _at_line(e: Sequence[Estimate], level: float) -> bool:
    """No better than a reference line (for example "falls to the Markovian 0.5"): at a tested
    length, the claim holds if every arm's 95% interval reaches down to the line or below it
    (mean − half-width ≤ line). Reproduced: it holds at every tested length; partly reproduced:
    at some; not reproduced: at none."""
    return all(x.low <= level for x in e)


def _above(e: Sequence[Estimate], level: float) -> bool:
    """A above B (the first arm named above the second): at a tested length, the claim holds if
    A's 95% interval lies wholly above B's (the intervals do not overlap). Reproduced: it holds
    at every tested length; partly reproduced: at some; not reproduced: at none (overlapping
    intervals do not show an ordering)."""
    a, b = e
    return a.low > b.high


def _not_above(e: Sequence[Estimate], level: float) -> bool:
    """A no better than B: at a tested length, the claim holds unless A's 95% interval lies
    wholly above B's. Reproduced: it holds at every tested length; partly reproduced: at some;
    not reproduced: at none."""
    a, b = e
    return a.low <= b.high


def _degrades(first: Estimate, last: Estimate) -> int:
    """Degrades as the length grows: each arm is compared at the shortest and the longest
    tested length (at least two are needed, else untested). Reproduced: for every arm the 95%
    interval at the longest length lies wholly below the one at the shortest; not reproduced:
    no arm's mean is lower at the longest length; partly reproduced: in between."""
    return 2 if last.high < first.low else 1 if last.mean < first.mean else 0


TESTED_RULE = ("A length counts as tested when it lies in the range the claim speaks of and "
               f"every arm the claim names has results there from at least {MIN_SEEDS} seeds "
               "(one seed has no interval). No tested length: untested.")
PointRule = Callable[[Sequence[Estimate], float], bool]
_POINT_RULES: dict[Kind, PointRule] = {
    Kind.AT_LEAST: _at_least, Kind.AT_LINE: _at_line, Kind.ABOVE: _above,
    Kind.NOT_ABOVE: _not_above,
}
RULES: dict[Kind, str] = {
    kind: " ".join((fn.__doc__ or "").split())
    for kind, fn in (*_POINT_RULES.items(), (Kind.DEGRADES, _degrades))
}
"""Each kind's rule in words: the docstring of the function that applies it."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper as data.

    ``arms``: the arms it names (for :attr:`Kind.ABOVE` and :attr:`Kind.NOT_ABOVE`, A then B);
    ``level``: the threshold or reference line of :attr:`Kind.AT_LEAST` / :attr:`Kind.AT_LINE`;
    ``lengths``: the inclusive range ``(low, high)`` of lengths it speaks of (``None``: open);
    ``task``: for results by task (the occlusion tasks), the task it speaks of;
    ``axis``: how the chapter names a length (``"T"``, ``"phase 2"``); ``digits``: decimals."""

    experiment: str
    statement: str
    paper: str
    kind: Kind
    arms: tuple[Arm, ...]
    metric: str = "eval_success"
    level: float | None = None
    lengths: tuple[int | None, int | None] = (None, None)
    task: str | None = None
    axis: str = "T"
    digits: int = 2

    def __post_init__(self) -> None:
        pair = self.kind in (Kind.ABOVE, Kind.NOT_ABOVE)
        if pair and len(self.arms) != 2:
            raise ValueError(f"a {self.kind.value!r} claim compares two arms, got {self.arms}")
        if not self.arms:
            raise ValueError("a claim names at least one arm")
        if (self.kind in (Kind.AT_LEAST, Kind.AT_LINE)) != (self.level is not None):
            raise ValueError(f"a level belongs to 'at least' and 'at the line' claims only, "
                             f"got kind {self.kind.value!r} and level {self.level}")

    def covers(self, point: Point) -> bool:
        """Whether the claim speaks of ``point``: a length in :attr:`lengths`, or its task."""
        if isinstance(point, str):
            return self.task is None or point == self.task
        low, high = self.lengths
        return (low is None or point >= low) and (high is None or point <= high)

    def where(self, point: Point) -> str:
        """``point`` in words: ``T = 50``, ``phase 2 = 10`` or a task's name."""
        return point if isinstance(point, str) else f"{self.axis} = {point}"


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`verdict`: the word, the tested points where the claim holds and
    where it fails, and our numbers at the tested points as text."""

    claim: Claim
    word: str
    holds: tuple[Point, ...]
    fails: tuple[Point, ...]
    ours: str

    @property
    def reason(self) -> str:
        """Why, in a few words: where the claim holds and where it does not."""
        c = self.claim
        if self.word == UNTESTED:
            return self.ours
        if c.kind is Kind.DEGRADES:
            return f"from {c.where(self.holds[0])} to {c.where(self.holds[-1])}"
        parts = []
        if self.holds:
            parts.append("holds at " + ", ".join(c.where(p) for p in self.holds))
        if self.fails:
            parts.append("not at " + ", ".join(c.where(p) for p in self.fails))
        return "; ".join(parts)


def _fmt(e: Estimate, digits: int) -> str:
    return f"{e.mean:.{digits}f} ± {e.ci95:.{digits}f}"


def verdict(claim: Claim, estimates: Estimates) -> Verdict:
    """Apply the rule of ``claim.kind`` (:data:`RULES`, :data:`TESTED_RULE`) to ``estimates``.
    Raises ``ValueError`` if ``estimates`` holds no number at all, or none for an arm the claim
    names (a results folder that does not match the claim)."""
    if not any(estimates.values()):
        raise ValueError(f"no results to judge the claim {claim.statement!r} on")
    missing = [a.label for a in claim.arms if not estimates.get(a)]
    if missing:
        raise ValueError(f"no results for {', '.join(missing)} (claim {claim.statement!r})")
    seen = dict.fromkeys(p for a in claim.arms for p in estimates[a])
    measured = (sorted(p for p in seen if isinstance(p, int))
                + [p for p in seen if isinstance(p, str)])
    tested = [p for p in measured if claim.covers(p)
              and all(p in estimates[a] and estimates[a][p].n >= MIN_SEEDS for a in claim.arms)]
    if claim.kind is Kind.DEGRADES:
        if any(isinstance(p, str) for p in tested):
            raise ValueError("a 'degrades' claim needs lengths, not tasks")
        tested = tested[:1] + tested[-1:] if len(tested) >= 2 else []
    if not tested:
        need = ("fewer than two tested lengths" if claim.kind is Kind.DEGRADES
                else "no tested length")
        def seeds(p: Point) -> str:  # a length in range that lacks seeds says how many
            n = min(estimates[a][p].n if p in estimates[a] else 0 for a in claim.arms)
            return (f" with only {n} seed{'s' * (n != 1)}"
                    if claim.covers(p) and n < MIN_SEEDS else "")

        ours = (f"{need} in the claim's range (ours: "
                + ", ".join(claim.where(p) + seeds(p) for p in measured) + ")")
        return Verdict(claim, UNTESTED, (), (), ours)
    ours = "; ".join(
        f"{a.label}: " + ", ".join(f"{_fmt(estimates[a][p], claim.digits)} at {claim.where(p)}"
                                   for p in tested) for a in claim.arms)
    if claim.kind is Kind.DEGRADES:
        scores = [_degrades(estimates[a][tested[0]], estimates[a][tested[-1]])
                  for a in claim.arms]
        word = (REPRODUCED if min(scores) == 2 else NOT_REPRODUCED if max(scores) == 0
                else PARTLY)
        return Verdict(claim, word, tuple(tested), (), ours)
    rule = _POINT_RULES[claim.kind]
    level = math.nan if claim.level is None else claim.level  # the pair rules take none
    ok = {p: rule([estimates[a][p] for a in claim.arms], level) for p in tested}
    holds = tuple(p for p in tested if ok[p])
    fails = tuple(p for p in tested if not ok[p])
    word = REPRODUCED if not fails else NOT_REPRODUCED if not holds else PARTLY
    return Verdict(claim, word, holds, fails, ours)


# -- our numbers ------------------------------------------------------------------------------

def sweep_estimates(results: ExperimentResults, metric: str) -> dict[Arm, dict[int, Estimate]]:
    """The final performance in ``metric`` of every arm at every grid value of a sweep over a
    length (``T`` of the T-Mazes, the phase-2 length of the pixel tasks)."""
    out: dict[Arm, dict[int, Estimate]] = {}
    for row in final_table(results, metric):
        out.setdefault(row["arm"], {})[row["value"]] = Estimate(row["mean"], row["ci95"],
                                                                row["n"])
    return out


def ablation_text(base: ExperimentResults, variant: ExperimentResults,
                  metric: str = "eval_success", width: int = 76) -> str:
    """Whether a deviation from a protocol changes the outcome: at every (arm, grid value)
    that sweeps ``base`` and ``variant`` share with at least :data:`MIN_SEEDS` seeds each, the
    two final ``metric`` values side by side, and whether their 95% intervals overlap (no
    evidence of a difference) or not (the deviation changed the outcome there)."""
    ours, theirs = sweep_estimates(base, metric), sweep_estimates(variant, metric)
    axis = base.spec.sweep
    head = f"final {metric}: {base.spec.name} | {variant.spec.name}"
    if len(head) > width:  # the two names on a line of their own
        head = f"final {metric}:\n  {base.spec.name} | {variant.spec.name}"
    lines, differ, shared = [head], [], 0
    for arm, points in ours.items():
        pairs = [(p, e, theirs[arm][p]) for p, e in points.items()
                 if p in theirs.get(arm, {}) and min(e.n, theirs[arm][p].n) >= MIN_SEEDS]
        if pairs:
            lines.append(f"  {arm.label}")
        for p, e, f in pairs:
            overlap = _not_above((e, f), math.nan) and _not_above((f, e), math.nan)
            if not overlap:
                differ.append(f"{arm.label} at {axis} = {p}")
            lines.append(f"    {axis} = {p:3d}: {_fmt(e, 2)} | {_fmt(f, 2)}"
                         f"{'' if overlap else '  (differ)'}")
        shared += len(pairs)
    if not shared:
        return textwrap.fill(f"{base.spec.name} and {variant.spec.name} share no arm and "
                             f"{axis} with {MIN_SEEDS} seeds each yet", width)
    verdict_line = (f"The 95% intervals overlap at all {shared} shared points: no evidence "
                    "that the deviation changes the outcome." if not differ else
                    f"The 95% intervals do not overlap at {len(differ)} of {shared} shared "
                    "points: " + ", ".join(differ) + ".")
    return "\n".join([*lines, textwrap.fill(verdict_line, width)])


def milestone_table(results: ExperimentResults, solved: float = 0.95) -> str:
    """The :func:`~.results.milestones` of a Passive T-Maze sweep per arm and ``T``: the
    episodes at which its seeds first reached the junction, first walked the corridor to a
    goal (first and last seed) and first solved the task, with how many of them did each."""
    def span(values: list[int | None]) -> str:
        done = sorted(v for v in values if v is not None)
        if not done:
            return "-"
        first_last = str(done[0]) if done[0] == done[-1] else f"{done[0]}-{done[-1]}"
        return f"{first_last} ({len(done)}/{len(values)})"

    lines = [f"{'':12s} {'first reaches J':>18s} {'first walks':>18s} {'first solves':>18s}"]
    for arm in results.spec.arms:
        rows = [f"  T = {T:<6d} {span([m['reaches'] for m in ms]):>18s} "
                f"{span([m['walks'] for m in ms]):>18s} {span([m['solves'] for m in ms]):>18s}"
                for T in results.Ts
                if (ms := [milestones(r, solved) for r in results.select(arm, T)])]
        lines += [arm.label, *rows] if rows else []
    return "\n".join(lines)


def budget_text(runs: Sequence[RunResult], continued: Sequence[RunResult] = (),
                solved: float = 0.95, width: int = 76) -> str:
    """Whether the runs of one arm at one ``T`` of Passive T-Maze that end below ``solved``
    ran out of episodes: a line per seed with its :func:`~.results.milestones`, then, for each
    such run, how many episodes it had left after it first walked the corridor beside how many
    the runs that solved the task took from there, and what its continuation (a run of
    ``continued`` with the same seed) did with more episodes."""
    ms = [milestones(r, solved) for r in runs]
    lines = [f"{'seed':>4s} {'walks':>6s} {'solves':>6s} {'final':>6s} {'of':>5s}"]
    for m in ms:
        walks, solves = ("-" if v is None else v for v in (m["walks"], m["solves"]))
        lines.append(f"{m['seed']:4d} {walks:>6} {solves:>6} "
                     f"{m['final']:6.2f} {m['episodes']:5d}")
    low = [m for m in ms if m["final"] < solved]
    if not low:
        return "\n".join(lines) + "\n\n" + textwrap.fill(
            f"Every run ends at a final success of {solved:g} or more.", width)
    gaps = [m["solves"] - m["walks"] for m in ms
            if m["final"] >= solved and None not in (m["walks"], m["solves"])]
    text = []
    if len(gaps) == 1:
        text.append(f"The run that ends at {solved:g} or more first solved the task {gaps[0]} "
                    "episodes after it first walked the corridor.")
    elif gaps:
        text.append(f"The {len(gaps)} runs that end at {solved:g} or more first solved the "
                    f"task {min(gaps)} to {max(gaps)} episodes after they first walked the "
                    "corridor.")
    later = {r.seed: milestones(r, solved) for r in continued}
    for m in low:
        if m["walks"] is None:
            text.append(f"Seed {m['seed']} never walked the whole corridor in its "
                        f"{m['episodes']} episodes.")
        else:
            left = m["episodes"] - m["walks"]
            text.append(f"Seed {m['seed']} first walked it at episode {m['walks']} and had "
                        f"{left} episodes left" + (
                            "" if not gaps else f", {'fewer' if left < max(gaps) else 'no fewer'}"
                            f" than the slowest of those needed") + ".")
        c = later.get(m["seed"])
        if c is not None:
            text.append(f"Trained on to {c['episodes']} episodes, it " + (
                f"first solves it at episode {c['solves']}, "
                f"{c['solves'] - (c['walks'] or 0)} after it first walked, and ends at "
                f"{c['final']:.2f}." if c["solves"] is not None else
                f"still does not solve it, and ends at {c['final']:.2f}."))
    on = [later[m["seed"]] for m in low if m["seed"] in later]
    if len(on) == len(low):
        text.append("Given more episodes, every run that fell short ends at "
                    f"{solved:g} or more: what they lacked was episodes." if all(
                        c["final"] >= solved for c in on) else
                    f"More episodes do not bring every run that fell short to {solved:g}.")
    return "\n".join(lines) + "\n\n" + textwrap.fill(" ".join(text), width)


def kept_text(runs: Sequence[RunResult], solved: float = 0.95, width: int = 76) -> str:
    """Whether the Passive T-Maze runs that solved the task kept it solved: per seed, from its
    first evaluation at ``solved`` or more on, how many of its evaluations held it there, in
    how many spells (:func:`~.results.solved_spells`), the longest, and its final success;
    then how many of the runs that solved it fell below ``solved`` again."""
    lines, lost, solvers = [], 0, 0
    for r in sorted(runs, key=lambda r: r.seed):
        spells = solved_spells(r, solved)
        final = milestones(r, solved)["final"]
        if not spells:
            lines.append(textwrap.fill(
                f"seed {r.seed}: never at {solved:g} or more in its "
                f"{int(r.log['episodes'].max())} episodes; ends at {final:.2f}.", width))
            continue
        solvers += 1
        episodes = r.log["episodes"]
        after = np.asarray(r.log["eval_success"])[episodes >= spells[0][0]]
        held = int((after >= solved).sum())
        lost += held < after.size
        a, b = max(spells, key=lambda s: s[1] - s[0])
        lines.append(textwrap.fill(
            f"seed {r.seed}: first at {solved:g} or more at episode {spells[0][0]}; there "
            f"at {held} of the {after.size} evaluations from then on, in "
            f"{len(spells)} spell{'s' if len(spells) > 1 else ''}, the longest "
            f"{a}-{b}; ends at {final:.2f}.", width, subsequent_indent="  "))
    if solvers:
        lines.append(textwrap.fill(
            f"{lost} of the {solvers} runs that reached {solved:g} fell below it again.",
            width))
    return "\n".join(lines)


def _span(values: Sequence[int], unit: int = 1, suffix: str = "") -> str:
    """``"8000"`` where every value is 8000, ``"2000-4000"`` where they range (in ``unit``)."""
    lo, hi = min(values) // unit, max(values) // unit
    return f"{lo}{suffix}" if lo == hi else f"{lo}{suffix}-{hi}{suffix}"


def levers_text(sweeps: Sequence[ExperimentResults], arm: Arm, T: int, solved: float = 0.95,
                width: int = 76) -> str:
    """The sweeps of ``sweeps`` that trained ``arm`` at ``T`` side by side, a row each: the
    episodes and updates of its runs, their number, their mean final success with its 95%
    interval, how many end at ``solved`` or more (``end``) and how many were there at some
    evaluation (``ever``); then how many of the runs that got there fell back by their end, and
    which sweeps end with every run at ``solved`` or more."""
    rows, ever, kept, whole = [], 0, 0, []
    for res in sweeps:
        runs = res.select(arm, T)
        if not runs:
            continue
        marks = [milestones(r, solved) for r in runs]
        finals = [m["final"] for m in marks]
        mean, ci = mean_ci95(finals)
        reached = [m for m in marks if m["solves"] is not None]
        end = sum(f >= solved for f in finals)
        ever, kept = ever + len(reached), kept + end
        if end == len(runs):
            whole.append(res.spec.name)
        rows.append((res.spec.name,
                     f"{_span([m['episodes'] for m in marks]):>9s} "
                     f"{_span([int(r.log['updates'].max()) for r in runs], 1000, 'k'):>7s} "
                     f"{len(runs):2d} {float(mean):4.2f} ± {float(ci):4.2f} {end:3d} "
                     f"{len(reached):4d}"))
    if not rows:
        return f"No sweep here trained {arm.label} at T = {T} yet."
    lines = row_table("sweep", f"{'episodes':>9s} {'updates':>7s} {'n':>2s} {'final':>11s} "
                      f"{'end':>3s} {'ever':>4s}", rows, width)
    text = (f"Of the {ever} runs of the table that reached {solved:g} at some evaluation, "
            f"{ever - kept} ended below it. " +
            (f"Every run ends at {solved:g} or more in {', '.join(whole)}." if whole else
             f"No sweep ends with every run at {solved:g} or more."))
    return "\n".join(lines) + "\n\n" + textwrap.fill(text, width)


def overestimate_text(runs: Sequence[RunResult], width: int = 76) -> str:
    """The T-Maze runs of ``runs`` whose logged mean ``Q(h_t, a_t)`` rose above the most any
    policy's values can average (:func:`~.results.overestimate`): a line each, with the
    episode of the first evaluation above the bound, the bound, the highest mean logged and
    the final greedy return; then how many of the runs did."""
    hits = [(r, o) for r in runs if (o := overestimate(r)) is not None]
    lines = row_table(
        "run", f"{'above at':>8s} {'bound':>6s} {'max Q':>6s} {'return':>7s}",
        [(r.run_id, f"{o['episode']:8d} {o['bound']:6.2f} {o['q_max']:6.2f} "
                    f"{o['return_final']:7.2f}") for r, o in hits], width, min_name=36)
    text = ("No policy's values average more than (1 - gamma^T) / (T (1 - gamma)) over the "
            "T steps of an episode; a run whose logged mean Q(h_t, a_t) rises above it "
            f"overestimates its values. {len(hits)} of {len(runs)} runs did.")
    return ("\n".join(lines) + "\n\n" if hits else "") + textwrap.fill(text, width)


def collapse_text(runs: Sequence[RunResult], drop: float = 0.25, width: int = 76) -> str:
    """The T-Maze runs of ``runs`` whose final success lies at least ``drop`` below the best
    stretch of their training (:func:`~.results.peak`): a line each, with that stretch's
    success and last episode, the final success, and the mean logged Q over both beside the
    bound; then how many of the runs did."""
    hits = [(r, p) for r in runs if (p := peak(r))["success"] - p["final"] >= drop]
    lines = row_table(
        "run",
        f"{'best':>5s} {'at':>5s} {'final':>5s} {'Q best':>6s} {'Q end':>6s} {'bound':>5s}",
        [(r.run_id, f"{p['success']:5.2f} {p['episode']:5d} {p['final']:5.2f} "
                    f"{p['q']:6.2f} {p['q_final']:6.2f} {p['bound']:5.2f}") for r, p in hits],
        width, min_name=36)
    text = (f"{len(hits)} of {len(runs)} runs end at least {drop:g} below the best success "
            "they held over as many evaluations as the final performance averages.")
    return ("\n".join(lines) + "\n\n" if hits else "") + textwrap.fill(text, width)


def mean_q_text(sweeps: Sequence[ExperimentResults], arm: Arm, T: int,
                width: int = 76) -> str:
    """For each sweep, the episode at which the mean over the seeds of ``arm`` at ``T`` of the
    logged ``Q(h_t, a_t)`` first rose above :func:`~.results.q_bound` (or that it did not),
    and the highest that mean reached; a sweep's line that is longer than ``width`` goes on
    indented below."""
    swept = [(res, runs) for res in sweeps if (runs := res.select(arm, T))]
    if not swept:
        return f"no runs of {arm.label} at T = {T}"
    bound = run_bound(swept[0][1][0])
    lines = [f"{arm.label} at T = {T}",
             f"  mean logged Q over the seeds against the bound {bound:.2f}:"]
    for res, runs in swept:
        q = np.mean(np.stack([r.log["q_mean"] for r in runs]), axis=0)  # nan before updates
        above = np.nan_to_num(q, nan=-np.inf) > bound
        when = (f"above it from episode {int(runs[0].log['episodes'][np.argmax(above)])}"
                if above.any() else "never above it")
        lines += textwrap.wrap(f"    {res.spec.name} ({len(runs)} seed{'s' * (len(runs) > 1)}): "
                               f"{when}, at most {np.nanmax(q):.2f}", width,
                               subsequent_indent=" " * 6)
    return "\n".join(lines)


def ablation_report(base: ExperimentResults, variant: ExperimentResults, arm: Arm,
                    T: int) -> str:
    """The evidence on one deviation of a T-Maze protocol: the final success and return of
    both sweeps side by side (:func:`ablation_text`), the runs of ``variant`` that end well
    below their best (:func:`collapse_text`) and, where ``variant`` trained ``arm`` at ``T``,
    where its mean logged Q crosses the bound in each sweep (:func:`mean_q_text`)."""
    parts = [ablation_text(base, variant, metric) for metric in ("eval_success", "eval_return")]
    parts.append(collapse_text(sorted(variant.runs, key=lambda r: r.run_id)))
    if variant.select(arm, T):
        parts.append(mean_q_text([base, variant], arm, T))
    return "\n\n".join(parts)


def occlusion_estimates(results: ExperimentResults,
                        metric: str) -> dict[Arm, dict[str, Estimate]]:
    """Per arm and task: ``metric`` ``"final"`` (the final return) or ``"auc"`` (the mean
    return over training, the chapter's measure of sample efficiency)."""
    if metric not in ("final", "auc"):
        raise ValueError(f"metric must be 'final' or 'auc', got {metric!r}")
    arms = {a.label: a for a in OCCLUSION_ARMS}
    out: dict[Arm, dict[str, Estimate]] = {}
    for row in summary_table(results):
        out.setdefault(arms[row["arm"]], {})[row["task"]] = Estimate(
            row[f"{metric}_mean"], row[f"{metric}_ci95"], row["seeds"])
    return out


# -- the table --------------------------------------------------------------------------------

def as_text(header: Sequence[str], rows: Sequence[Sequence[str]], rules: Sequence[str],
            width: int) -> str:
    """A table as text that fits ``width`` columns: each row as ``name: cell`` lines, then the
    rules that decided its verdicts."""
    lines = []
    for row in rows:
        for name, cell in zip(header, row, strict=True):
            lines += textwrap.wrap(cell, width, initial_indent=f"{name}: ",
                                   subsequent_indent="    ")
        lines.append("")
    lines.append("How the verdicts are decided:")
    for r in rules:
        lines += textwrap.wrap(r, width, initial_indent="- ", subsequent_indent="  ")
    return "\n".join(lines)


def rules_html(rules: Sequence[str]) -> str:
    """The rules that decided a table's verdicts, as the HTML list under it."""
    items = "".join(f"<li>{html.escape(r)}</li>" for r in rules)
    return f"<p><b>How the verdicts are decided</b></p><ul>{items}</ul>"


class ClaimTable:
    """Claims beside our numbers and their verdicts, with the rules used, for a notebook: HTML
    in the book, the same content as text (``repr``) where HTML is not shown (and for nbval,
    which compares the text)."""

    HEADER = ("the paper's claim", "the paper's number", "ours", "verdict")

    def __init__(self, verdicts: Sequence[Verdict], width: int = 88) -> None:
        self.verdicts = list(verdicts)
        self.width = width

    def _rows(self) -> list[tuple[str, str, str, str]]:
        return [(v.claim.statement, v.claim.paper, v.ours, f"{v.word} ({v.reason})")
                if v.word != UNTESTED else (v.claim.statement, v.claim.paper, v.ours, v.word)
                for v in self.verdicts]

    def rules(self) -> list[str]:
        """The rule of each kind in the table, then which lengths count as tested."""
        kinds = dict.fromkeys(v.claim.kind for v in self.verdicts)
        return [f"{kind.value}: {RULES[kind]}" for kind in kinds] + [TESTED_RULE]

    def _repr_html_(self) -> str:
        th = "".join(f"<th>{h}</th>" for h in self.HEADER)
        body = "".join(
            "<tr>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row[:3])
            + f"<td><b>{html.escape(v.word)}</b>"
            + (f" ({html.escape(v.reason)})" if v.word != UNTESTED else "") + "</td></tr>"
            for row, v in zip(self._rows(), self.verdicts, strict=True))
        return (f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"
                + rules_html(self.rules()))

    def __repr__(self) -> str:
        return as_text(self.HEADER, self._rows(), self.rules(), self.width)


def claims_of(experiment: str) -> list[Claim]:
    """The claims of :data:`CLAIMS` about ``experiment``, in their order."""
    return [c for c in CLAIMS if c.experiment == experiment]


# -- the claims of the experiment chapters ----------------------------------------------------

CLAIMS: tuple[Claim, ...] = (
    *(c for name, gpt in (("passive-tmaze", GPT_1), ("passive-long", GPT_1_QK)) for c in (
        Claim(name, "GPT keeps solving Passive T-Maze as the memory length grows",
              "success ≈ 1 at every T up to 1500 (Figs. 2 and 3: T = 50 to 1500)",
              Kind.AT_LEAST, (gpt,), level=0.95, lengths=(None, 1500)),
        Claim(name, "the LSTM falls to the optimal Markovian success rate 0.5",
              "from T = 250 on (Fig. 2)", Kind.AT_LINE, (LSTM,), level=0.5,
              lengths=(250, None)),
        Claim(name, "GPT is ahead of the LSTM on Passive T-Maze",
              "clearly, at T ≥ 500 (Figs. 2 and 3)", Kind.ABOVE, (gpt, LSTM),
              lengths=(500, None)))),
    *(Claim(name, "GPT keeps solving Passive T-Maze as the memory length grows "
            f"(at half the paper's widths{also})",
            "success ≈ 1 at every T up to 1500 (Figs. 2 and 3: T = 50 to 1500)",
            Kind.AT_LEAST, (GPT_1_QK,), level=0.95, lengths=(None, 1500))
      for name, also in (("passive-long-half", ""),
                         ("passive-long-half-lr", " and its learning rate 3e-4"),
                         ("passive-long-half-continued",
                          ", each run below 0.95 trained on to 4000 episodes"),
                         ("passive-long-half-target", " and a target update rate of 1/32"),
                         ("passive-long-half-updates", " and 32 updates per episode"),
                         ("passive-long-half-fp32", ", in float32"),
                         ("passive-long-half-fp32-continued",
                          ", in float32, trained on to 8000 episodes"),
                         ("passive-long-half-fp32-lr",
                          ", in float32, at learning rate 3e-4 for 8000 episodes"),
                         ("passive-long-half-nstep", f" and {NSTEP}-step targets"),
                         ("passive-long-half-nstep-continued",
                          f", {NSTEP}-step targets, trained on to 4000 episodes"))),
    *(c for name, gpt2 in (("active-tmaze", GPT_2), ("active-long", GPT_2_QK)) for c in (
        Claim(name, "the LSTM degrades as the credit-assignment length grows",
              "from T = 20 to 500, failing by T = 250 (Fig. 4)", Kind.DEGRADES, (LSTM,),
              lengths=(20, 500)),
        Claim(name, "GPT degrades as the credit-assignment length grows",
              "from T = 20 to 500, failing by T = 250 (Fig. 4)", Kind.DEGRADES, (gpt2,),
              lengths=(20, 500)),
        Claim(name, "both encoders fall to the greedy line 0.5 at long lengths",
              "both fail at T = 250 and beyond (Fig. 4)", Kind.AT_LINE, (LSTM, gpt2),
              level=0.5, lengths=(250, None)),
        Claim(name, "GPT assigns credit better than the LSTM at medium lengths",
              "GPT ahead around T = 100 (Fig. 4)", Kind.ABOVE, (gpt2, LSTM),
              lengths=(50, 150)),
        Claim(name, "the agents walk the corridor well: the return is above 0",
              "returns above 0 at every T (Fig. 4)", Kind.AT_LEAST, (LSTM, gpt2),
              metric="eval_return", level=0.0))),
    *(c for name, (g1, g2, g4) in (("active-scaling", (GPT_1, GPT_2, GPT_4)),
                                   ("active-long-scaling",
                                    (GPT_1_QK, GPT_2_QK, GPT_4_QK))) for c in (
        Claim(name, "GPT (2, 2) is better than (1, 1) at short and medium lengths",
              "(2, 2) above (1, 1) up to T = 100 (Fig. 5)", Kind.ABOVE, (g2, g1),
              lengths=(None, 100)),
        Claim(name, "GPT (4, 4) is better than (1, 1) at short and medium lengths",
              "(4, 4) above (1, 1) up to T = 100 (Fig. 5)", Kind.ABOVE, (g4, g1),
              lengths=(None, 100)),
        Claim(name, "GPT (4, 4) is no better than (2, 2)",
              "similar or worse at every T (Fig. 5)", Kind.NOT_ABOVE, (g4, g2)),
        Claim(name, "no depth fixes long-term credit assignment: all at the line 0.5",
              "all three equal at T = 250 and beyond (Fig. 5)", Kind.AT_LINE,
              (g1, g2, g4), level=0.5, lengths=(250, None)))),
    Claim("visual-match", "Transformers help memory: GPT's success is above the LSTM's",
          "GPT slightly ahead above memory length 120 (pixel figure)", Kind.ABOVE,
          (GPT_1, LSTM), lengths=(120, None), axis="phase 2"),
    Claim("visual-match", "at long memory lengths both stay near the Markovian 1/3",
          "both close to 1/3 at phase-2 lengths 60 to 1000 (pixel figure)", Kind.AT_LINE,
          (GPT_1, LSTM), level=1 / 3, lengths=(60, 1000), axis="phase 2"),
    Claim("visual-match", "GPT collects a higher return than the LSTM",
          "a much higher return at every length (pixel figure)", Kind.ABOVE, (GPT_1, LSTM),
          metric="eval_return", axis="phase 2", digits=1),
    Claim("key-to-door", "Transformers do not help credit assignment: GPT no better than "
          "the LSTM", "no long-term gain: both low at length 250 (credit-assignment figure)",
          Kind.NOT_ABOVE, (GPT_1, LSTM), lengths=(250, None), axis="phase 2"),
    Claim("key-to-door", "GPT credits the key better than the LSTM at medium lengths",
          "GPT better around credit-assignment length 100 (credit-assignment figure)",
          Kind.ABOVE, (GPT_1, LSTM), lengths=(60, 150), axis="phase 2"),
    Claim("key-to-door", "neither encoder credits the key at long lengths: success near 0",
          "low success at credit-assignment length 250 (credit-assignment figure)",
          Kind.AT_LINE, (GPT_1, LSTM), level=0.0, lengths=(250, None), axis="phase 2"),
    *(Claim("occlusion", f"the LSTM learns sooner than GPT on {task} (mean return over "
            "training)", "LSTM ahead on most PyBullet -P and -V tasks over 1.5M steps "
            "(Sec. 5.3)", Kind.ABOVE, OCCLUSION_ARMS, metric="auc", task=task, digits=0)
      for task in ("Pendulum-P", "Pendulum-V", "HalfCheetah-P")),
)


# -- every claim of the paper at a glance -----------------------------------------------------

CHAPTERS: dict[str, str] = {
    "passive-tmaze": "06_passive_tmaze", "passive-long": "06_passive_tmaze",
    "passive-long-half": "06_passive_tmaze", "passive-long-half-lr": "06_passive_tmaze",
    "passive-long-half-continued": "06_passive_tmaze",
    "passive-long-half-target": "06_passive_tmaze",
    "passive-long-half-updates": "06_passive_tmaze",
    "passive-long-half-fp32": "06_passive_tmaze",
    "passive-long-half-fp32-continued": "06_passive_tmaze",
    "passive-long-half-fp32-lr": "06_passive_tmaze",
    "passive-long-half-nstep": "06_passive_tmaze",
    "passive-long-half-nstep-continued": "06_passive_tmaze",
    "active-tmaze": "07_active_tmaze", "active-long": "07_active_tmaze",
    "active-long-scaling": "07_active_tmaze",
    "active-scaling": "07_active_tmaze", "visual-match": "08_pixel_tasks",
    "key-to-door": "08_pixel_tasks", "occlusion": "09_occlusion", "table1": "04_table1",
}
"""The chapter (its notebook's name) that runs each experiment and shows its claims."""
AREAS: dict[str, str] = {
    "passive-tmaze": "memory", "passive-long": "memory", "passive-long-half": "memory",
    "passive-long-half-lr": "memory", "passive-long-half-continued": "memory",
    "passive-long-half-target": "memory", "passive-long-half-updates": "memory",
    "passive-long-half-fp32": "memory", "passive-long-half-fp32-continued": "memory",
    "passive-long-half-fp32-lr": "memory", "passive-long-half-nstep": "memory",
    "passive-long-half-nstep-continued": "memory",
    "visual-match": "memory",
    "active-tmaze": "credit assignment", "active-long": "credit assignment",
    "active-long-scaling": "credit assignment",
    "key-to-door": "credit assignment", "active-scaling": "credit assignment",
    "occlusion": "short-term memory", "table1": "lengths of the benchmarks",
}
"""What each experiment measures, as the paper groups its findings."""
TABLE1_TS = (7, 9, 13, 17)
"""The horizons at which the Table 1 row is judged: those of the lengths chapter's quick run."""
TABLE1_RULE = ("Table 1 lengths: at each horizon, every row with a finite model and each of its "
               "three lengths (l_mem(π*), m^M, c^M) whose paper entry names a number is one "
               "comparison; it agrees when our computed length lies in the paper's range. "
               "Reproduced: every comparison agrees; partly reproduced: some; not reproduced: "
               "none; untested: no comparison.")


@dataclass(frozen=True)
class Finding:
    """One row of the results page: a claim, the paper's number, ours, the verdict and why,
    the scale we ran it at, and the chapter (a notebook's name) where it is shown."""

    area: str
    statement: str
    paper: str
    ours: str
    word: str
    reason: str
    scale: str
    chapter: str


def _words(values: Sequence[object]) -> str:
    return "{" + ", ".join(str(v) for v in values) + "}"


def committed_results(experiment: str,
                      root: Path | None = None) -> ExperimentResults | None:
    """The committed (``full``) results of ``experiment`` under ``root`` (default:
    ``results/``); ``None`` where there are none yet."""
    try:
        return load_results(experiment, "full", root)
    except FileNotFoundError:
        return None


def claim_results(experiment: str, root: Path | None = None) -> ExperimentResults | None:
    """The results that the claims of ``experiment`` are judged on: its committed results, or,
    for a sweep that continues another, that sweep's with each continued run in its source's
    place (:func:`~.results.with_continuations`); ``None`` where either has none yet."""
    results = committed_results(experiment, root)
    source = get_experiment(experiment).continues
    if results is None or not source:
        return results
    base = committed_results(source, root)
    return None if base is None else with_continuations(base, results)


def scale_of(experiment: str, results: ExperimentResults | None) -> str:
    """The full budget of ``experiment`` in words (its grid, seeds and training length) and how
    many of its runs ``results`` holds."""
    runs = len(results.runs) if results is not None else 0
    spec = get_experiment(experiment)
    b = spec.full
    if spec.sweep == "env":
        grid = ", ".join(f"{TASK_NAMES[env]} {b.train(env)['env_steps']} steps"
                         for env in b.grid)
        planned = f"{grid}; {len(spec.arms)} arms × {len(b.seeds)} seeds"
    else:
        axis = "phase 2" if spec.sweep == "phase2_len" else spec.sweep
        arms = f"{len(spec.arms)} arm{'s' * (len(spec.arms) > 1)}"
        planned = (f"{axis} ∈ {_words(b.grid)} × {arms} × {len(b.seeds)} seeds, "
                   f"{b.num_episodes} episodes per run")
    return f"{planned}; {runs} of {len(spec.runs('full'))} runs in results/"


def estimates_of(results: ExperimentResults, metric: str) -> Estimates:
    """Our numbers for a claim in ``metric``, by the chapter's estimator:
    :func:`occlusion_estimates` for the sweep over tasks, else :func:`sweep_estimates`."""
    if results.spec.sweep == "env":
        return occlusion_estimates(results, metric)
    return sweep_estimates(results, metric)


def judge(claim: Claim, results: ExperimentResults | None) -> Verdict:
    """:func:`verdict` of ``claim`` on ``results``; ``untested`` (instead of an error) while the
    results hold no run of an arm the claim names, as during a sweep."""
    estimates = {} if results is None else estimates_of(results, claim.metric)
    missing = [a.label for a in claim.arms if not estimates.get(a)]
    if missing:
        return Verdict(claim, UNTESTED, (), (), f"no results yet for {', '.join(missing)}")
    return verdict(claim, estimates)


def table1_finding(Ts: Sequence[int] = TABLE1_TS,
                   entries: Sequence[Table1Entry] = TABLE1) -> Finding:
    """The Table 1 row of the results page, by :data:`TABLE1_RULE` on
    :func:`~memrl_core.lengths.table1.compute_table1` of ``entries`` at the horizons ``Ts``."""
    agree, total, differ = 0, 0, []
    for rows in compute_table1(Ts, entries=entries).values():
        for row in rows:
            for ok in row.checks().values():
                if ok is not None:
                    agree, total = agree + ok, total + 1
                    if not ok and row.entry.name not in differ:
                        differ.append(row.entry.name)
    word = (UNTESTED if total == 0 else REPRODUCED if agree == total
            else NOT_REPRODUCED if agree == 0 else PARTLY)
    ours = f"{agree} of {total} comparisons agree"
    reason = ("outside the paper's range on " + ", ".join(differ) if differ
              else "every comparison agrees")
    models = sum(e.has_model for e in entries)
    return Finding(AREAS["table1"], "our computed lengths lie in the paper's hand estimates",
                   "Table 1 (estimated by hand)", ours, word, reason,
                   f"{models} of {len(entries)} rows with a finite model, T ∈ {_words(Ts)}",
                   CHAPTERS["table1"])


def findings(root: Path | None = None, Ts: Sequence[int] = TABLE1_TS) -> list[Finding]:
    """Every claim of :data:`CLAIMS` judged on the results under ``root`` (default: the
    committed ``results/``), grouped by area as in :data:`AREAS`, then the Table 1 row."""
    out = []
    for experiment in dict.fromkeys(c.experiment for c in CLAIMS):
        scale = scale_of(experiment, committed_results(experiment, root))
        results = claim_results(experiment, root)
        for claim in claims_of(experiment):
            v = judge(claim, results)
            out.append(Finding(AREAS[experiment], claim.statement, claim.paper, v.ours, v.word,
                               v.reason, scale, CHAPTERS[experiment]))
    out.sort(key=lambda f: list(AREAS.values()).index(f.area))
    return [*out, table1_finding(Ts)]


class FindingsTable:
    """:func:`findings` as an HTML table (the chapter of each row a link to its page) and as
    the same content in text (``repr``), with the rules that decided the verdicts."""

    HEADER = ("area", "the paper's claim", "the paper's number", "ours", "verdict", "scale",
              "chapter")

    def __init__(self, rows: Sequence[Finding], width: int = 76) -> None:
        self.rows = list(rows)
        self.width = width

    def counts(self) -> dict[str, int]:
        """How many rows have each verdict, in the order reproduced, partly, not, untested."""
        words = (REPRODUCED, PARTLY, NOT_REPRODUCED, UNTESTED)
        return {w: sum(f.word == w for f in self.rows) for w in words}

    def rules(self) -> list[str]:
        """The rule of every kind of claim, which lengths count as tested, the Table 1 rule."""
        return [f"{kind.value}: {RULES[kind]}" for kind in Kind] + [TESTED_RULE, TABLE1_RULE]

    def _cells(self, f: Finding) -> tuple[str, ...]:
        said = f.word if f.word == UNTESTED else f"{f.word} ({f.reason})"
        ours = f.reason if f.word == UNTESTED else f.ours
        return (f.area, f.statement, f.paper, ours, said, f.scale, f.chapter)

    def _repr_html_(self) -> str:
        th = "".join(f"<th>{h}</th>" for h in self.HEADER)
        body = []
        for f in self.rows:
            cells = [html.escape(c) for c in self._cells(f)[:4]]
            cells.append(f"<b>{html.escape(f.word)}</b>"
                         + ("" if f.word == UNTESTED else f" ({html.escape(f.reason)})"))
            cells.append(html.escape(f.scale))
            cells.append(f'<a href="{f.chapter}.html">{html.escape(f.chapter)}</a>')
            body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        return (f'<div style="overflow-x: auto"><table><thead><tr>{th}</tr></thead>'
                f"<tbody>{''.join(body)}</tbody></table></div>" + rules_html(self.rules()))

    def __repr__(self) -> str:
        return as_text(self.HEADER, [self._cells(f) for f in self.rows], self.rules(),
                       self.width)
