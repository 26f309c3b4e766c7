"""Table 1 and Appendix B's table computed: our lengths beside the paper's estimates.

:data:`TABLE1` lists every row of the paper's Table 1 with its hand estimates stored as data,
as printed (``T``, ``l_mem(pi*)``, ``m^M``, ``c^M``: ``"T"``, ``"<= 51"``, ``"long"``, ...), and,
where there is one, a builder of the row's finite model at a horizon ``T`` from
:mod:`memrl_core.lengths.tasks` (rows without a finite model keep the paper's estimate and say
why); :data:`~memrl_core.lengths.tasks.ABSTRACT_PROBLEMS` does the same for Appendix B's
table. This module reads the estimates as ranges
(:func:`paper_bounds`, :func:`agrees`), computes our lengths of every row with a finite model
(:func:`compute_table1`) and of random instances of the abstract problems
(:func:`compute_abstract`), and renders both beside the paper's entries as text
(:func:`table1_text`, :func:`abstract_text`) or HTML (:func:`table1_html`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from memrl_core.checks import check_int
from memrl_core.lengths.exact import analyze, visited_policy_memory_length
from memrl_core.lengths.model import ModelTooLargeError, TabularPOMDP
from memrl_core.lengths.results import LengthReport, MemoryBounds
from memrl_core.lengths.tasks import (
    ABSTRACT_PROBLEMS,
    AbstractProblem,
    active_tmaze,
    autoencode,
    bakker_tmaze,
    delayed_catch,
    heaven_hell,
    key_to_door,
    memory_cards,
    memory_length,
    minigrid_memory,
    passive_tmaze,
    passive_visual_match,
    repeat_first,
    tmaze_long,
    umbrella_length,
)


@dataclass(frozen=True)
class Table1Entry:
    """One row of Table 1: the paper's hand estimate and, where there is one, our model.

    ``paper_T`` is the largest ``T`` used in prior work, ``paper_policy_memory``,
    ``paper_memory`` and ``paper_credit`` the paper's ``l_mem(pi*)``, ``m^M`` and ``c^M`` as
    printed (``"long"``, ``"T"``, ``"<= 51"``, ...). ``entangled`` marks the rows the paper
    greys out (they test memory and credit assignment together). ``build(T)`` gives the
    finite model at horizon ``T >= min_T``; ``model_note`` says how ``T`` sets its parameters,
    or, for a row without a model (``build is None``), why there is none.
    """

    name: str
    citation: str
    block: str
    paper_T: int
    paper_policy_memory: str
    paper_memory: str
    paper_credit: str
    entangled: bool
    build: Callable[[int], TabularPOMDP] | None
    min_T: int | None
    model_note: str

    @property
    def has_model(self) -> bool:
        return self.build is not None

    def model(self, T: int) -> TabularPOMDP:
        """The finite model at horizon ``T``; raises if the row has none or ``T < min_T``."""
        if self.build is None:
            raise ValueError(f"{self.name} has no finite model: {self.model_note}")
        check_int("T", T, self.min_T)
        return self.build(T)


def _visual_match(T: int) -> TabularPOMDP:
    return passive_visual_match(apple_steps=T - 3, distance=2)


def _heaven_hell(T: int) -> TabularPOMDP:
    return heaven_hell(corridor=(T - 1) // 2, T=T)


def _row(
    name: str, citation: str, block: str, paper: tuple[int, str, str, str], entangled: bool,
    build: Callable[[int], TabularPOMDP] | None, min_T: int | None, note: str,
) -> Table1Entry:
    return Table1Entry(name, citation, block, *paper, entangled, build, min_T, note)


_NO_PIXELS = "no finite model: its observations are rendered images of a 3D world"
_NO_CONTINUOUS = "no finite model: its states and actions are continuous"

TABLE1: tuple[Table1Entry, ...] = (
    _row("Reacher-pomdp", "yang2021recurrent", "memory", (50, "long", "long", "short"), False,
         None, None, _NO_CONTINUOUS + " (MuJoCo Reacher with the goal shown only at t = 1)."),
    _row("Memory Cards", "esslinger2022deep", "memory", (50, "long", "long", "1"), False,
         lambda T: memory_cards(2, T), 1, "N = 2 pairs (4 cards), horizon T."),
    _row("TMaze Long (Noise)", "beck2019amrl", "memory", (100, "T", "T", "1"), False,
         tmaze_long, 2, "corridor L = T - 1, no noise symbol."),
    _row("Memory Length", "osband2019behaviour", "memory", (100, "T", "T", "1"), False,
         memory_length, 1, "one context bit, horizon T."),
    _row("Mortar Mayhem", "pleines2023memory", "memory", (135, "long", "long", "<= 25"), False,
         None, None, "no finite model: a pixel-rendered 5x5 arena whose command sequences, "
         "timers and agent poses make a tabular model far too large to be small."),
    _row("Autoencode", "morad2023popgym", "memory", (311, "T", "T", "1"), False,
         lambda T: autoencode(T // 2, T=T), 2, "T // 2 cards of 2 suits, an idle last step "
         "when T is odd."),
    _row("Numpad", "parisotto2020stabilizing", "memory", (500, "long", "long", "short"), False,
         None, None, _NO_CONTINUOUS + " (a pixel-based continuous-control number pad)."),
    _row("PsychLab", "fortunato2019generalization", "memory", (600, "T", "T", "short"), False,
         None, None, _NO_PIXELS + " (DeepMind Lab)."),
    _row("Passive Visual Match", "hung2019optimizing", "memory", (600, "T", "T", "<= 18"), False,
         _visual_match, 3, "2 colours, T - 3 apple steps, target 2 cells away."),
    _row("Repeat First", "morad2023popgym", "memory", (831, "2", "T", "1"), False,
         repeat_first, 1, "a deck of T cards of 2 suits."),
    _row("Ballet", "lampinen2021towards", "memory", (1024, ">= 464", "T", "short"), False,
         None, None, "no finite model: pixel observations of 8 dancers' 16-step routines and "
         "language instructions; a routine alone has more sequences than a small model holds."),
    _row("Passive Visual Match (our experiment)", "ni2023transformers", "memory",
         (1030, "T", "T", "<= 18"), False, _visual_match, 3,
         "2 colours, T - 3 apple steps, target 2 cells away."),
    _row("17x17 MiniGrid-Memory", "gym_minigrid", "memory", (1445, "<= 51", "T", "<= 51"), False,
         lambda T: minigrid_memory(T - 4, T), 6, "corridor L = T - 4 (two steps of slack)."),
    _row("Passive T-Maze (ours)", "ni2023transformers", "memory", (1500, "T", "T", "1"), False,
         passive_tmaze, 2, "Example 1 at horizon T."),
    _row("15x15 Memory Maze", "pasukonis2022memmaze", "memory", (4000, "long", "long", "<= 225"),
         False, None, None, _NO_PIXELS + " (random 15x15 mazes seen in first person)."),
    _row("HeavenHell", "esslinger2022deep", "memory", (20, "T", "T", "T"), True,
         _heaven_hell, 3, "corridor (T - 1) // 2 to the priest (no slack for odd T)."),
    _row("T-Maze (Bakker)", "bakker2001reinforcement", "memory", (70, "T", "T", "T"), True,
         bakker_tmaze, 2, "corridor L = T - 1, a wall bump costs 1/(T - 1)."),
    _row("Goal Navigation", "fortunato2019generalization", "memory", (120, "T", "T", "T"), True,
         None, None, _NO_PIXELS + " (random DeepMind Lab mazes)."),
    _row("T-Maze (Lambrechts)", "lambrechts2021warming", "memory", (200, "T", "T", "T"), True,
         bakker_tmaze, 2, "the structure of Bakker's T-Maze (App. B), modelled as that."),
    _row("Spot the Difference", "fortunato2019generalization", "memory", (240, "T", "T", "T"),
         True, None, None, _NO_PIXELS + " (two DeepMind Lab rooms to compare)."),
    _row("PyBullet-P benchmark", "ni2021recurrent", "memory", (1000, "2", "2", "short"), True,
         None, None, _NO_CONTINUOUS + " (PyBullet locomotion without velocities)."),
    _row("PyBullet-V benchmark", "ni2021recurrent", "memory", (1000, "short", "short", "short"),
         True, None, None, _NO_CONTINUOUS + " (PyBullet locomotion without positions)."),
    _row("Umbrella Length", "osband2019behaviour", "credit", (100, "1", "1", "T"), False,
         umbrella_length, 1, "horizon T, random +-1 intermediate rewards."),
    _row("Push-r-bump", "yang2021recurrent", "credit", (50, "long", "long", "long"), True,
         None, None, _NO_CONTINUOUS + " (a MuJoCo arm that must find the rewarding bump)."),
    _row("Key-to-Door", "raposo2021synthetic", "credit", (90, "short", "T", "T"), True,
         lambda T: key_to_door(T - 3), 3, "a 3-cell key room, T - 3 apple steps, a door."),
    _row("Delayed Catch", "raposo2021synthetic", "credit", (280, "1", "T", "T"), True,
         delayed_catch, 1, "a 3x3 grid, a new ball every 2 steps."),
    _row("Active T-Maze (ours)", "ni2023transformers", "credit", (500, "T", "T", "T"), True,
         active_tmaze, 4, "Example 2 at horizon T."),
    _row("Key-to-Door (our experiment)", "ni2023transformers", "credit", (530, "short", "T", "T"),
         True, lambda T: key_to_door(T - 3), 3, "a 3-cell key room, T - 3 apple steps, a door."),
    _row("Active Visual Match", "hung2019optimizing", "credit", (600, "T", "T", "T"), True,
         None, None, "no model of its own: pixel rooms to explore; its structure (fetch the "
         "cue, then recall it) is the Active T-Maze's, which is modelled."),
    _row("Episodic MuJoCo", "ren2021learning", "credit", (1000, "1", "T", "T"), True,
         None, None, _NO_CONTINUOUS + "; its class, the decomposed episodic reward, is "
         "modelled among the abstract problems."),
)
"""Every row of the paper's Table 1, top (memory) block then bottom (credit-assignment) block."""


def paper_bounds(text: str, T: int, n: int | None = None) -> tuple[int, int | None] | None:
    """The range ``[lo, hi]`` that the paper's entry ``text`` states at horizon ``T`` (and
    ``n``): ``"T"`` is ``[T, T]``, ``"2"`` is ``[2, 2]``, ``"<= 51"`` is ``[0, 51]``,
    ``">= 464"`` is ``[464, None]``, ``"[n,T]"`` is ``[n, T]``; ``None`` for the qualitative
    ``"long"`` and ``"short"``, which name no number."""
    def value(word: str) -> int:
        word = word.strip()
        if word == "T":
            return T
        if word == "n":
            if n is None:
                raise ValueError(f"paper entry {text!r} needs n")
            return n
        return int(word)

    text = text.strip()
    if text in ("long", "short"):
        return None
    if text.startswith("<="):
        return 0, value(text[2:])
    if text.startswith(">="):
        return value(text[2:]), None
    if text.startswith("["):
        lo, hi = text.strip("[]").split(",")
        return value(lo), value(hi)
    return value(text), value(text)


def agrees(ours: int, text: str, T: int, n: int | None = None) -> bool | None:
    """Whether our length lies in the paper's range (:func:`paper_bounds`); ``None`` when the
    paper's entry is qualitative."""
    bounds = paper_bounds(text, T, n)
    if bounds is None:
        return None
    lo, hi = bounds
    return lo <= ours and (hi is None or ours <= hi)


@dataclass(frozen=True)
class ComputedRow:
    """A Table 1 row at horizon ``T``: the entry and, where it has a model, our lengths.

    ``report`` is :func:`memrl_core.lengths.analyze` of ``entry.model(T)``;
    ``credit_exact`` says whether ``c^M`` is exact (the bounds met, or every optimal policy
    was searched) rather than the smallest ``c(pi*)`` found.
    """

    entry: Table1Entry
    T: int
    report: LengthReport | None
    credit_exact: bool

    def checks(self) -> dict[str, bool | None]:
        """Agreement with the paper for ``l_mem(pi*)``, ``m^M``, ``c^M`` (:func:`agrees`)."""
        if self.report is None:
            return {"policy_memory": None, "memory": None, "credit": None}
        e, r = self.entry, self.report
        return {
            "policy_memory": agrees(r.policy_memory, e.paper_policy_memory, self.T),
            "memory": agrees(r.memory, e.paper_memory, self.T),
            "credit": agrees(r.credit_assignment, e.paper_credit, self.T),
        }


def compute_table1(
    Ts: Sequence[int], method: str = "scalable", entries: Sequence[Table1Entry] = TABLE1
) -> dict[int, list[ComputedRow]]:
    """Our lengths for every row of ``entries`` at each horizon in ``Ts`` (rows without a model,
    or with ``T < min_T``, get ``report = None``). ``method`` goes to ``analyze``."""
    table: dict[int, list[ComputedRow]] = {}
    for T in Ts:
        check_int("T", T, 1)
        rows = []
        for entry in entries:
            if not entry.has_model or T < entry.min_T:
                rows.append(ComputedRow(entry, T, None, False))
                continue
            report = analyze(entry.model(T), method=method)
            credit = report.details["credit_assignment"]
            exact = bool(credit.exact or credit.complete_search)
            rows.append(ComputedRow(entry, T, report, exact))
        table[T] = rows
    return table


def _ours(row: ComputedRow) -> tuple[str, str, str]:
    r = row.report
    if r is None:
        return ("-", "-", "-")
    c = str(r.credit_assignment) + ("" if row.credit_exact else " (bound)")
    m = (f"{r.memory} ({M_REWARD}={r.reward_memory}, {M_TRANSIT}="
         f"{r.transition_memory})")
    return (str(r.policy_memory), m, c)


M_REWARD, M_TRANSIT = "m_reward", "m_transit"
"""The paper's reward and transition memory lengths as text (its m^M_reward, m^M_transit)."""
NAME_WIDTH = 25  # the task column of the text tables; longer names get a line of their own


def _named_line(name: str, cells: str) -> list[str]:
    """A text-table row: ``name`` padded to :data:`NAME_WIDTH`, or on a line of its own."""
    if len(name) <= NAME_WIDTH:
        return [f"{name:{NAME_WIDTH}s}{cells}"]
    return [name, f"{'':{NAME_WIDTH}s}{cells}"]


def table1_text(rows: Sequence[ComputedRow]) -> str:
    """``rows`` as a text table at most 75 characters wide: the paper's entry, then ours;
    ``!`` marks a number outside the paper's range, ``-`` a row without a finite model. The
    parts of ``m^M`` are in :func:`table1_html`."""
    T = rows[0].T
    head = f"{'task':{NAME_WIDTH}s}{'T':>5s} {'l_mem(pi*)':>14s} {'m^M':>14s} {'c^M':>14s}"
    lines = [f"T = {T}; each cell: paper -> ours (! outside the paper's range)",
             head, "-" * len(head)]
    for row in rows:
        e, r = row.entry, row.report
        ours = ("-", "-", "-") if r is None else (
            str(r.policy_memory), str(r.memory),
            str(r.credit_assignment) + ("" if row.credit_exact else " (b)"))
        cells = []
        for paper, mine, ok, width in zip(
            (e.paper_policy_memory, e.paper_memory, e.paper_credit), ours,
            row.checks().values(), (14, 14, 14), strict=True,
        ):
            cells.append(f"{paper + ' -> ' + mine + (' !' if ok is False else ''):>{width}s}")
        lines += _named_line(e.name, f"{e.paper_T:5d} " + " ".join(cells))
    lines.append("(b): the smallest c(pi*) found, not a proven minimum")
    return "\n".join(lines)


# --------------------------------------------------------------------------- two readings
VISITED_HISTORIES = 70_000  # the largest history tree the visited reading is computed on


@dataclass(frozen=True)
class ReadingRow:
    """A Table 1 row's ``l_mem(pi*)`` under both readings of Def. 1.C at horizon ``T``: over
    all feasible histories (``feasible``, exact) and over the histories each optimal policy
    visits (``visited``, bounds); ``note`` says why one is missing."""

    entry: Table1Entry
    T: int
    feasible: int | None
    visited: MemoryBounds | None
    note: str

    def agreement(self) -> tuple[bool | None, bool | None]:
        """Whether the paper's entry holds under each reading (``None``: qualitative, not
        computed, or the visited bounds straddle the paper's range)."""
        text = self.entry.paper_policy_memory
        feasible = None if self.feasible is None else agrees(self.feasible, text, self.T)
        visited = None
        if self.visited is not None:
            seen = {agrees(v, text, self.T)
                    for v in range(self.visited.lower, self.visited.upper + 1)}
            visited = seen.pop() if len(seen) == 1 else None
        return feasible, visited

    def verdict(self) -> str:
        """Which reading the paper's value matches, in words."""
        if paper_bounds(self.entry.paper_policy_memory, self.T) is None:
            return "qualitative"
        if self.feasible is None and self.visited is None:
            return "not computed"
        words = {(True, True): "both", (True, False): "feasible only",
                 (False, True): "visited only", (False, False): "neither"}
        f, v = self.agreement()
        if f is not None and v is not None:
            return words[f, v]
        known = [f"{name} {'yes' if ok else 'no'}" for name, ok in
                 (("feasible", f), ("visited", v)) if ok is not None]
        return ", ".join(known + ["rest open"])


def compute_readings(T: int, entries: Sequence[Table1Entry] = TABLE1,
                     max_policies: int = 8) -> list[ReadingRow]:
    """Both readings of ``l_mem(pi*)`` for every row of ``entries`` with a model at ``T``:
    the feasible one by belief merging, the visited one by brute force
    (:func:`memrl_core.lengths.exact.visited_policy_memory_length`, ``max_policies``
    tie-breaks) on models of at most :data:`VISITED_HISTORIES` histories."""
    check_int("T", T, 1)
    rows = []
    for entry in entries:
        if not entry.has_model or T < entry.min_T:
            why = entry.model_note if not entry.has_model else f"needs T >= {entry.min_T}"
            rows.append(ReadingRow(entry, T, None, None, why))
            continue
        model = entry.model(T)
        feasible = analyze(model, method="scalable").policy_memory
        try:
            visited = visited_policy_memory_length(model, max_policies=max_policies,
                                                   max_histories=VISITED_HISTORIES)
            note = ""
        except ModelTooLargeError:
            visited, note = None, f"visited: more than {VISITED_HISTORIES} histories"
        rows.append(ReadingRow(entry, T, feasible, visited, note))
    return rows


def readings_text(rows: Sequence[ReadingRow]) -> str:
    """``rows`` as a text table at most 76 characters wide: the paper's ``l_mem(pi*)``, ours
    under each reading (``a..b``: bounds) and which reading the paper's value matches."""
    head = (f"{'task':{NAME_WIDTH}s}{'paper':>7s}{'feasible':>10s}{'visited':>9s}  "
            f"{'paper matches'}")
    lines = [f"l_mem(pi*) at T = {rows[0].T} under both readings of Def. 1.C", head,
             "-" * 76]
    for row in rows:
        if row.feasible is None and row.visited is None:
            continue
        feasible = "-" if row.feasible is None else str(row.feasible)
        visited = "-" if row.visited is None else row.visited.text()
        lines += _named_line(row.entry.name, f"{row.entry.paper_policy_memory:>7s}"
                                             f"{feasible:>10s}{visited:>9s}  {row.verdict()}")
    lines.append("visited a..b: bounds (an optimal policy not searched may need less)")
    return "\n".join(lines)


def table1_html(rows: Sequence[ComputedRow]) -> str:
    """``rows`` as an HTML table: the paper's estimate beside ours, ours in red where it lies
    outside the paper's range; rows without a model show the reason instead."""
    T = rows[0].T
    th = "".join(f"<th>{h}</th>" for h in (
        "task", "paper T", "l<sub>mem</sub>(π*) paper", "ours", "m<sup>M</sup> paper",
        "ours (m<sup>M</sup><sub>reward</sub>, m<sup>M</sup><sub>transit</sub>)",
        "c<sup>M</sup> paper", "ours"))
    body = []
    for row in rows:
        e = row.entry
        cells = [f"<td>{e.name}</td>", f"<td>{e.paper_T}</td>"]
        if row.report is None:
            papers = (e.paper_policy_memory, e.paper_memory, e.paper_credit)
            reason = e.model_note if not e.has_model else f"needs T >= {e.min_T}"
            cells += [f"<td>{p}</td><td><i>hand estimate</i></td>" for p in papers[:2]]
            cells.append(f"<td>{papers[2]}</td><td title='{reason}'><i>{reason}</i></td>")
        else:
            for paper, mine, ok in zip((e.paper_policy_memory, e.paper_memory, e.paper_credit),
                                       _ours(row), row.checks().values(), strict=True):
                style = " style='color:#c0392b;font-weight:bold'" if ok is False else ""
                cells.append(f"<td>{paper}</td><td{style}>{mine}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (f"<p><b>Table 1 computed at T = {T}</b> (red: outside the paper's range)</p>"
            f"<div style='overflow-x:auto'><table><thead><tr>{th}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table></div>")


@dataclass(frozen=True)
class AbstractRow:
    """An abstract problem of Appendix B at ``(T, n)``: the lengths of instances drawn with
    ``seeds``, as sorted sets of the values seen, beside the paper's ranges."""

    problem: AbstractProblem
    T: int
    n: int | None
    values: dict[str, tuple[int, ...]]


_ABSTRACT_FIELDS = (
    ("policy_memory", "paper_policy_memory"), ("reward_memory", "paper_reward_memory"),
    ("transition_memory", "paper_transition_memory"), ("credit_assignment", "paper_credit"),
)


def compute_abstract(
    T: int, ns: Sequence[int], seeds: Sequence[int], method: str = "scalable"
) -> list[AbstractRow]:
    """Lengths of random instances of every abstract problem (each ``n`` in ``ns`` for the
    rows that have one), one instance per seed."""
    rows = []
    for problem in ABSTRACT_PROBLEMS:
        for n in (ns if problem.uses_n else [None]):
            seen: dict[str, set[int]] = {f: set() for f, _ in _ABSTRACT_FIELDS}
            for seed in seeds:
                report = analyze(problem.build(T, n or 0, seed), method=method)
                for field_name, _ in _ABSTRACT_FIELDS:
                    seen[field_name].add(int(getattr(report, field_name)))
            rows.append(AbstractRow(problem, T, n, {k: tuple(sorted(v)) for k, v in seen.items()}))
    return rows


def abstract_text(rows: Sequence[AbstractRow]) -> str:
    """``rows`` as text at most 76 characters wide: each problem's name (and ``n``), then for
    each length the paper's range -> the values our instances took; ``!`` marks a value
    outside the paper's range."""
    head = "    " + "".join(f"{h:>18s}" for h in ("l_mem(pi*)", M_REWARD, M_TRANSIT, "c^M"))
    lines = [f"T = {rows[0].T}; each cell: paper's range -> values over the seeds",
             head, "-" * len(head)]
    for row in rows:
        cells = []
        for field_name, paper_field in _ABSTRACT_FIELDS:
            paper = getattr(row.problem, paper_field)
            vals = row.values[field_name]
            bad = any(agrees(v, paper, row.T, row.n) is False for v in vals)
            text = f"{paper} -> {','.join(map(str, vals))}" + (" !" if bad else "")
            cells.append(f"{text:>18s}")
        lines.append(row.problem.name + ("" if row.n is None else f", n = {row.n}"))
        lines.append("    " + "".join(cells))
    return "\n".join(lines)
