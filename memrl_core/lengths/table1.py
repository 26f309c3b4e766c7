"""Table 1 and Appendix B's table computed: our lengths beside the paper's estimates.

The catalogue of :mod:`memrl_core.lengths.tasks` stores the paper's hand estimates as printed
(``"T"``, ``"<= 51"``, ``"[n,T]"``, ``"long"``, ...). This module reads them as ranges
(:func:`paper_bounds`, :func:`agrees`), computes our lengths of every row with a finite model
(:func:`compute_table1`) and of random instances of the abstract problems
(:func:`compute_abstract`), and renders both beside the paper's entries as text
(:func:`table1_text`, :func:`abstract_text`) or HTML (:func:`table1_html`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from memrl_core.checks import check_int
from memrl_core.lengths.exact import analyze
from memrl_core.lengths.results import LengthReport
from memrl_core.lengths.tasks import ABSTRACT_PROBLEMS, TABLE1, AbstractProblem, Table1Entry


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
    return (str(r.policy_memory), f"{r.memory} (r={r.reward_memory}, tr={r.transition_memory})", c)


def table1_text(rows: Sequence[ComputedRow]) -> str:
    """``rows`` as a fixed-width text table: the paper's entry, then ours; ``!`` marks a
    number outside the paper's range, ``-`` a row without a finite model."""
    T = rows[0].T
    head = (f"{'task':38s} {'paper T':>7s} | {'l_mem(pi*)':>16s} | {'m^M (r^M, tr^M)':>24s} | "
            f"{'c^M':>16s}")
    lines = [f"T = {T}; each cell: paper -> ours", head, "-" * len(head)]
    for row in rows:
        e, checks = row.entry, row.checks()
        ours = _ours(row)
        cells = []
        for paper, mine, ok, width in zip(
            (e.paper_policy_memory, e.paper_memory, e.paper_credit), ours,
            checks.values(), (16, 24, 16), strict=True,
        ):
            cells.append(f"{paper + ' -> ' + mine + (' !' if ok is False else ''):>{width}s}")
        lines.append(f"{e.name:38s} {e.paper_T:7d} | " + " | ".join(cells))
    return "\n".join(lines)


def table1_html(rows: Sequence[ComputedRow]) -> str:
    """``rows`` as an HTML table: the paper's estimate beside ours, ours in red where it lies
    outside the paper's range; rows without a model show the reason instead."""
    T = rows[0].T
    th = "".join(f"<th>{h}</th>" for h in (
        "task", "paper T", "l<sub>mem</sub>(π*) paper", "ours", "m<sup>M</sup> paper",
        "ours (r<sup>M</sup>, tr<sup>M</sup>)", "c<sup>M</sup> paper", "ours"))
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
            f"<table><thead><tr>{th}</tr></thead><tbody>{''.join(body)}</tbody></table>")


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
    """``rows`` as text: for each length, the paper's range -> the values our instances took;
    ``!`` marks a value outside the paper's range."""
    head = (f"{'abstract problem':34s} {'n':>2s} | {'l_mem(pi*)':>16s} | {'r^M':>16s} | "
            f"{'tr^M':>16s} | {'c^M':>16s}")
    lines = [f"T = {rows[0].T}; each cell: paper's range -> values over the seeds", head,
             "-" * len(head)]
    for row in rows:
        cells = []
        for field_name, paper_field in _ABSTRACT_FIELDS:
            paper = getattr(row.problem, paper_field)
            vals = row.values[field_name]
            bad = any(agrees(v, paper, row.T, row.n) is False for v in vals)
            text = f"{paper} -> {','.join(map(str, vals))}" + (" !" if bad else "")
            cells.append(f"{text:>16s}")
        n = "-" if row.n is None else str(row.n)
        lines.append(f"{row.problem.name:34s} {n:>2s} | " + " | ".join(cells))
    return "\n".join(lines)
