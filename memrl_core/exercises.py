"""Exercises for a course lab, whose answers the notebook checks.

Each exercise asks for one length of a task from the paper (Ni et al. 2023, Defs. 1.A-1.D and
2.A-2.B; its Table 1 and Appendix B) or one fact of the TD(0) remark of its Sec. 2.2, for a
horizon (or delay) the student, or the instructor, picks.
Nothing is stored: :func:`check` computes the right answer with :mod:`memrl_core.lengths` each
time, so every horizon in the allowed range has its answer.

In a notebook::

    from memrl_core.exercises import check
    answer = None  # your answer: an integer
    check("passive-reward-memory", answer, T=7)

``check`` prints the question and a hint while ``answer`` is ``None``, then says whether the
answer is right (without giving it away when it is not); it returns ``None``, ``True`` or
``False``. :func:`solution` returns the answer (for the instructor).

For a class: :func:`assignment` draws each student's own parameters from their id (the same
sheet every time, for the student and the instructor alike; case and surrounding spaces of the
id do not count), and :func:`grade` counts the right answers of a sheet. :func:`sheets` turns a
class list (a CSV of ids) into every student's questions, :func:`grade_class` a CSV of answers
into a CSV of marks per exercise. Answers may be integers or strings holding one (CSV cells):
:func:`parse_answer` reads them for :func:`check` and :func:`grade` alike.
"""

from __future__ import annotations

import csv
import html
import json
import math
import numbers
import platform
import sys
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np

from memrl_core.experiments import EXPERIMENTS
from memrl_core.experiments.specs import get_experiment
from memrl_core.experiments.verdicts import MIN_SEEDS, Estimate, committed_results, estimates_of
from memrl_core.lengths import TabularPOMDP, analyze, delayed_choice_mdp, td0_backup_gaps
from memrl_core.lengths.tasks import (
    active_tmaze,
    delayed_execution,
    heaven_hell,
    memory_length,
    passive_tmaze,
    umbrella_length,
)
from memrl_core.page import wrap


@dataclass(frozen=True)
class Exercise:
    """A question with integer parameters (``ranges``: name -> inclusive ``(low, high)``), the
    function that computes its answer from them, and a hint."""

    question: str  # str.format template over the parameters
    ranges: dict[str, tuple[int, int]]
    solve: Callable[..., int]
    hint: str


def _length(build: Callable[..., TabularPOMDP], field: str) -> Callable[..., int]:
    """The map ``params -> analyze(build(**params)).<field>``: one length of the task built
    with the exercise's parameters."""
    return lambda **params: getattr(analyze(build(**params), method="scalable"), field)


def _is_integer(x: object) -> bool:
    """An integer (Python's or numpy's), and not a bool."""
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _first_right_backup(n: int) -> int:
    """The first ``k`` after which the greedy action at the start of ``delayed_choice_mdp(n)`` is
    the good one (action 1), from exact TD(0) backups."""
    gaps = td0_backup_gaps(delayed_choice_mdp(n), n + 5)[:, 1]
    return int(np.argmax(gaps > 0)) + 1


EXERCISES: dict[str, Exercise] = {
    "passive-reward-memory": Exercise(
        question="What is the reward memory length m_reward (Def. 1.A) of the Passive T-Maze with "
                 "horizon T = {T}?",
        ranges={"T": (4, 40)},
        solve=_length(passive_tmaze, "reward_memory"),
        hint="Which observation shows where the goal is, and at which step is the reward for "
             "reaching it paid? The suffix must reach back to that observation.",
    ),
    "active-policy-memory": Exercise(
        question="What is the policy memory length l_mem(pi*) (Def. 1.C) of the optimal policy "
                 "with the shortest memory in the Active T-Maze with horizon T = {T}?",
        ranges={"T": (5, 40)},
        solve=_length(active_tmaze, "policy_memory"),
        hint="At which step does an optimal agent first see the goal, and at which step must it "
             "act on what it saw? Count the observations in between, both included.",
    ),
    "memory-chain-transition-memory": Exercise(
        question="bsuite's Memory Length task with T = {T} (memrl_core.lengths.tasks."
                 "memory_length): what is its transition memory length m_transit (Def. 1.B)?",
        ranges={"T": (2, 20)},
        solve=_length(memory_length, "transition_memory"),
        hint="Does the next observation depend on the history, or on the actions, at all? "
             "A length counts the observations the prediction needs.",
    ),
    "active-credit-assignment": Exercise(
        question="What is the credit-assignment length c^M (Def. 2.B) of the Active T-Maze with "
                 "horizon T = {T}?",
        ranges={"T": (4, 30)},
        solve=_length(active_tmaze, "credit_assignment"),
        hint="The first optimal action (stepping left to the oracle) earns nothing at once. "
             "From which n on do the n-step reward sums G_n prefer it?",
    ),
    "umbrella-credit-assignment": Exercise(
        question="bsuite's Umbrella Length task with T = {T} (memrl_core.lengths.tasks."
                 "umbrella_length): what is its credit-assignment length c^M (Def. 2.B)?",
        ranges={"T": (2, 20)},
        solve=_length(umbrella_length, "credit_assignment"),
        hint="The random rewards on the way have mean zero whatever the agent does. When does "
             "the first action's choice show in the expected rewards?",
    ),
    "delayed-choice-backups": Exercise(
        question="In delayed_choice_mdp(n = {n}), starting from Q = 0, after how many exact "
                 "TD(0) backups is the greedy action at the start first the good one?",
        ranges={"n": (1, 19)},
        solve=_first_right_backup,
        hint="Each backup carries reward information one step further back. How many steps "
             "separate the choice from its reward?",
    ),
    "heaven-hell-policy-memory": Exercise(
        question="HeavenHell with a corridor of D = {corridor} cells from the junction to the "
                 "priest, at its shortest horizon T = 2D + 1 (memrl_core.lengths.tasks."
                 "heaven_hell): what is the policy memory length l_mem(pi*) (Def. 1.C)?",
        ranges={"corridor": (1, 12)},
        solve=_length(heaven_hell, "policy_memory"),
        hint="At which step does an optimal agent hear the priest, and at which step does it "
             "choose between heaven and hell?",
    ),
    "umbrella-policy-memory": Exercise(
        question="bsuite's Umbrella Length task with T = {T}: what is the policy memory length "
                 "l_mem(pi*) (Def. 1.C)? (Its credit-assignment length is the exercise of the "
                 "credit-assignment chapter.)",
        ranges={"T": (2, 20)},
        solve=_length(umbrella_length, "policy_memory"),
        hint="What does the agent see at every step? Is the task an MDP, and does the optimal "
             "action depend on what it sees?",
    ),
    "delayed-execution-transition-memory": Exercise(
        question="Delayed execution of n = {n} steps (the paper's Example 7; memrl_core.lengths."
                 "tasks.delayed_execution(n, 2, 2, 5, seed=0), a random instance with 2 "
                 "observations, 2 actions and T = 5): what is its transition memory length "
                 "m_transit (Def. 1.B)?",
        ranges={"n": (1, 3)},
        solve=_length(lambda n: delayed_execution(n, 2, 2, 5, seed=0), "transition_memory"),
        hint="The next observation depends on o_t and on the action a_{t-n}. How many "
             "observations must a suffix hold for a_{t-n} to be inside it?",
    ),
}


def _exercise(name: str, params: dict[str, int]) -> Exercise:
    if not isinstance(name, str):
        raise TypeError(f"name must be one of {sorted(EXERCISES)} (a string), got {name!r}")
    if name not in EXERCISES:
        raise ValueError(f"name must be one of {sorted(EXERCISES)}, got {name!r}")
    ex = EXERCISES[name]
    if set(params) != set(ex.ranges):
        raise ValueError(f"exercise {name!r} takes the parameters {sorted(ex.ranges)}, got "
                         f"{sorted(params)}")
    for key, (low, high) in ex.ranges.items():
        value = params[key]
        if not (_is_integer(value) and low <= value <= high):
            raise ValueError(f"{key} must be an integer in [{low}, {high}] for exercise "
                             f"{name!r}, got {value!r}")
    return ex


def solution(name: str, **params: int) -> int:
    """The answer to exercise ``name`` for these parameters, computed now."""
    return int(_exercise(name, params).solve(**params))


Answer = int | str | None
"""An answer as a student gives it: an integer, a string holding one (a CSV cell), or none."""


def parse_answer(answer: object) -> int | None:
    """The integer in ``answer``, or ``None`` for no answer (``None`` or a blank string).
    An integer (Python's or numpy's, not a bool) is itself; a string is read as an integer
    after stripping surrounding spaces (``" 38 "`` is 38). Anything else (``"38.7"``, 38.7,
    ``"abc"``, ``True``) raises ``TypeError``. :func:`check` and :func:`grade` both read answers
    with it, so they accept and refuse the same ones."""
    if answer is None:
        return None
    if _is_integer(answer):
        return int(answer)  # type: ignore[call-overload]
    if isinstance(answer, str):
        text = answer.strip()
        if not text:
            return None
        if text.lstrip("+-").isdigit() and text.lstrip("+-").isascii():
            return int(text)
    raise TypeError(f"answer must be an integer, a string holding one, or None, got {answer!r}")


def check(name: str, answer: Answer, **params: int) -> bool | None:
    """Print whether ``answer`` (read by :func:`parse_answer`) is right; no answer prints the
    question and a hint. Returns ``None``, ``True`` or ``False``."""
    ex = _exercise(name, params)
    answer = parse_answer(answer)
    tag = f"[{name}, " + ", ".join(f"{k} = {v}" for k, v in params.items()) + "]"
    question = ex.question.format(**params)
    if answer is None:
        _say(f"{tag} not answered yet: set `answer` to an integer and run the cell again.",
             f"Question: {question}", f"Hint: {ex.hint}")
        return None
    if int(answer) == solution(name, **params):
        _say(f"{tag} {answer} is right.")
        return True
    _say(f"{tag} {answer} is not right; try again.", f"Hint: {ex.hint}")
    return False


def _say(*paragraphs: str) -> None:
    """Print each paragraph wrapped to the width of a book page's output cell."""
    print(wrap("\n".join(paragraphs)))


def student_key(student: str) -> str:
    """``student`` as the sheets and the grades know it: without surrounding spaces and in
    lower case (``" Ada "`` is ``"ada"``)."""
    if not isinstance(student, str) or not student.strip():
        raise ValueError(f"student must be a non-empty string (an id or a name), got {student!r}")
    return student.strip().casefold()


def assignment(student: str) -> dict[str, dict[str, int]]:
    """Every exercise's parameters for one student: drawn uniformly from each range by a
    generator seeded with the CRC-32 of :func:`student_key` of ``student`` (an id or a name;
    case and surrounding spaces do not count), so the sheet is the same on every machine and
    in every session."""
    rng = np.random.default_rng(zlib.crc32(student_key(student).encode()))
    return {name: {key: int(rng.integers(low, high + 1)) for key, (low, high) in ex.ranges.items()}
            for name, ex in EXERCISES.items()}


def marks(student: str, answers: Mapping[str, Answer]) -> dict[str, bool]:
    """Per exercise of the student's :func:`assignment`: whether ``answers`` (exercise name ->
    answer, read by :func:`parse_answer`) has it right; a missing or blank answer is not right
    and costs no computation."""
    unknown = set(answers) - set(EXERCISES)
    if unknown:
        raise ValueError(f"answers has unknown exercises {sorted(unknown)}; the exercises are "
                         f"{sorted(EXERCISES)}")
    given = {name: parse_answer(answer) for name, answer in answers.items()}
    return {name: given.get(name) is not None and given[name] == solution(name, **params)
            for name, params in assignment(student).items()}


def grade(student: str, answers: Mapping[str, Answer]) -> tuple[int, int]:
    """``(right, total)`` for a student's ``answers`` to their :func:`assignment` (see
    :func:`marks`)."""
    sheet = marks(student, answers)
    return sum(sheet.values()), len(sheet)


# -- a class: sheets and marks as CSV files ---------------------------------------------------

def _read_csv(path: str | Path, what: str) -> list[dict[str, str]]:
    """The rows of a CSV file with a header row holding ``id`` (a spreadsheet's byte-order mark
    is skipped); raises ``ValueError`` naming ``what`` the file is if it has no ``id`` column or
    repeats an id (after :func:`student_key`)."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        header = reader.fieldnames or []
    if "id" not in header:
        raise ValueError(f"the {what} {path} needs a header row with an 'id' column, got "
                         f"{header}")
    keys = [student_key(r["id"] or "") for r in rows]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise ValueError(f"the {what} {path} repeats the ids {repeated} (case and surrounding "
                         "spaces do not count)")
    return rows


def _write_csv(path: str | Path, header: Sequence[str],
               rows: Sequence[Mapping[str, object]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(header))
        writer.writeheader()
        writer.writerows(rows)


SHEET_COLUMNS = ("id", "exercise", "parameters", "question")
"""The columns of :func:`sheets`' output: one row per student and exercise."""


def sheets(class_csv: str | Path, out_csv: str | Path | None = None) -> list[dict[str, str]]:
    """Every student's sheet: for each ``id`` of ``class_csv`` (a CSV with a header row and an
    ``id`` column; other columns are ignored) and each exercise, a row of
    :data:`SHEET_COLUMNS` with the student's parameters (``"T=7"``) and the question filled
    in. Written to ``out_csv`` when given."""
    rows = []
    for student in _read_csv(class_csv, "class list"):
        for name, params in assignment(student["id"]).items():
            rows.append({"id": student["id"].strip(), "exercise": name,
                         "parameters": ", ".join(f"{k}={v}" for k, v in params.items()),
                         "question": EXERCISES[name].question.format(**params)})
    if out_csv is not None:
        _write_csv(out_csv, SHEET_COLUMNS, rows)
    return rows


def grade_class(class_csv: str | Path, answers_csv: str | Path,
                out_csv: str | Path | None = None) -> list[dict[str, object]]:
    """The marks of a class. ``answers_csv``: a header row ``id`` then exercise names (any of
    :data:`EXERCISES`), one row per student, a blank cell for no answer. Out: for each ``id``
    of ``class_csv``, in its order, ``1`` or ``0`` per exercise, ``right``, ``total`` and
    ``invalid`` (the exercises whose answer :func:`parse_answer` cannot read, space-separated;
    they count 0). Ids match ignoring case and surrounding spaces; a student without a row of
    answers gets 0 everywhere. Raises ``ValueError`` for an answer row whose id is not in the
    class list, or an unknown exercise column. Written to ``out_csv`` when given."""
    students = _read_csv(class_csv, "class list")
    answer_rows = _read_csv(answers_csv, "answers file")
    unknown = sorted(set(answer_rows[0] if answer_rows else ()) - {"id"} - set(EXERCISES))
    if unknown:
        raise ValueError(f"the answers file {answers_csv} has unknown exercise columns {unknown};"
                         f" the exercises are {sorted(EXERCISES)}")
    by_key = {student_key(r["id"]): r for r in answer_rows}
    strangers = sorted(set(by_key) - {student_key(s["id"]) for s in students})
    if strangers:
        raise ValueError(f"the answers file {answers_csv} has ids not in the class list: "
                         f"{strangers}")
    out = []
    for student in students:
        given = {k: v for k, v in by_key.get(student_key(student["id"]), {}).items()
                 if k != "id"}
        invalid = []
        for name, answer in given.items():
            try:
                parse_answer(answer)
            except TypeError:
                invalid.append(name)
        right = marks(student["id"], {k: v for k, v in given.items() if k not in invalid})
        out.append({"id": student["id"].strip(), **{k: int(v) for k, v in right.items()},
                    "right": sum(right.values()), "total": len(right),
                    "invalid": " ".join(invalid)})
    if out_csv is not None:
        _write_csv(out_csv, ("id", *EXERCISES, "right", "total", "invalid"), out)
    return out


# -- predict, then train: exercises checked against the committed results ---------------------

WINNERS = ("gpt", "lstm", "tie")
READING_MARGIN = 0.05
"""How far outside the committed 95% interval a value read off a learning curve may lie."""


@dataclass(frozen=True)
class Accepted:
    """The answers the committed results support: ``words`` (of :data:`WINNERS`) or a
    ``range`` of values, and ``why``, the committed numbers that justify them."""

    why: str
    words: frozenset[str] = frozenset()
    range: tuple[float, float] | None = None

    def __contains__(self, answer: str | float) -> bool:
        if isinstance(answer, str):
            return answer in self.words
        return self.range is not None and self.range[0] <= answer <= self.range[1]


@dataclass(frozen=True)
class RunExercise:
    """A "predict, then train" exercise: a question over named parameters (``params``: name ->
    the values allowed), what to run to see the answer (``run``), and ``accept``, which reads
    the committed results and returns the :class:`Accepted` answers, or a sentence saying why
    it cannot yet (a sweep that has not reached those runs)."""

    question: str
    params: dict[str, tuple[int | str, ...]]
    run: str
    accept: Callable[..., Accepted | str]
    answer: str  # what kind of answer, for the prompt


def _estimates(experiment: str, length: int, encoders: tuple[str, ...],
               root: Path | None) -> tuple[dict[str, Estimate], str] | str:
    """The committed final success (under ``root``, default ``results/``) of ``encoders``
    (``"gpt"``, ``"lstm"``) of ``experiment`` at ``length`` (``T`` or a phase-2 length), and
    the numbers in words; a sentence instead while the results lack one of them (at least
    :data:`~memrl_core.experiments.verdicts.MIN_SEEDS` seeds each)."""
    results = committed_results(experiment, root)
    by_arm = {} if results is None else estimates_of(results, "eval_success")
    spec = get_experiment(experiment)
    where = f"phase 2 = {length}" if spec.sweep == "phase2_len" else f"T = {length}"
    out, words = {}, []
    for arm in (a for a in spec.arms if ("lstm" if a.encoder == "lstm" else "gpt") in encoders):
        e = by_arm.get(arm, {}).get(length)
        if e is None or e.n < MIN_SEEDS:
            return (f"the committed results of {experiment} have no {arm.label} runs at {where}"
                    f" from {MIN_SEEDS} seeds yet (its sweep may still be running)")
        out["lstm" if arm.encoder == "lstm" else "gpt"] = e
        words.append(f"{arm.label} {e.mean:.2f} ± {e.ci95:.2f} ({e.n} seeds)")
    return out, f"committed final success at {where}: " + ", ".join(words)


def accepted_winner(experiment: str, length: int, root: Path | None = None) -> Accepted | str:
    """The winner by the committed results: ``gpt`` (or ``lstm``) where its 95% interval of
    the final success lies wholly above the other's, ``tie`` where they overlap (the rule of
    the "above" claims, :data:`memrl_core.experiments.verdicts.RULES`)."""
    found = _estimates(experiment, length, ("gpt", "lstm"), root)
    if isinstance(found, str):
        return found
    e, why = found
    word = ("gpt" if e["gpt"].low > e["lstm"].high else "lstm" if e["lstm"].low > e["gpt"].high
            else "tie")
    return Accepted(why, words=frozenset({word}))


def accepted_success(experiment: str, length: int, encoder: str,
                     root: Path | None = None) -> Accepted | str:
    """The final success of ``encoder`` that the committed results support: their 95% interval
    over seeds, widened by :data:`READING_MARGIN` on each side and kept within [0, 1]."""
    found = _estimates(experiment, length, (encoder,), root)
    if isinstance(found, str):
        return found
    e, why = found[0][encoder], found[1]
    low, high = max(0.0, e.low - READING_MARGIN), min(1.0, e.high + READING_MARGIN)
    return Accepted(why, range=(round(low, 2), round(high, 2)))


_COMMON_TS = tuple(T for T in EXPERIMENTS["passive-tmaze"].full.grid
                   if T in EXPERIMENTS["active-tmaze"].full.grid)
_PIXEL_LENGTHS = EXPERIMENTS["visual-match"].full.grid
_WINNER = "'gpt', 'lstm' or 'tie' (their 95% intervals overlap)"
_LIVE = ("With a kernel, train both encoders at this T with the live-training widget of the "
         "{chapter} chapter (the quick budget) and compare your runs with the committed curves "
         "drawn behind them.")


def _tmaze_winner(experiment: str, chapter: str, task: str, then: str = "") -> RunExercise:
    """Which encoder wins on a T-Maze (described by ``task``, ``then`` closing the question) at
    a ``T`` both mazes' sweeps ran."""
    return RunExercise(
        question=f"Predict, then train. {task} Which encoder ends with the higher final "
                 f"success rate: {_WINNER}?{then}", params={"T": _COMMON_TS},
        run=_LIVE.format(chapter=chapter), accept=lambda T: accepted_winner(experiment, T),
        answer=_WINNER)


RUN_EXERCISES: dict[str, RunExercise] = {
    "passive-winner": _tmaze_winner(
        "passive-tmaze", "Passive T-Maze", "Passive T-Maze, T = {T}: its memory length is T, "
        "its credit-assignment length 1."),
    "active-winner": _tmaze_winner(
        "active-tmaze", "Active T-Maze", "Active T-Maze, the same T = {T}: now both its memory "
        "and its credit-assignment length are T.",
        " Compare with your prediction for the Passive T-Maze."),
    "pixel-winner": RunExercise(
        question="Predict, then look. {task} with a phase 2 of {length} steps (Visual Match "
                 "tests memory, Key-to-Door credit assignment). Which encoder ends with the "
                 f"higher final success rate: {_WINNER}?",
        params={"task": ("visual-match", "key-to-door"), "length": _PIXEL_LENGTHS},
        run="Move the learning-curve slider of the pixel-task chapter to this length and read "
            "both curves at the end of training.",
        accept=lambda task, length: accepted_winner(task, length), answer=_WINNER),
    "passive-gpt-success": RunExercise(
        question="Predict, then train. What final success rate (a number in [0, 1]) does GPT "
                 "reach on the Passive T-Maze at T = {T} with the full budget?",
        params={"T": EXPERIMENTS["passive-tmaze"].full.grid},
        run="Train GPT at this T with the live-training widget of the Passive T-Maze chapter: "
            "the committed full-budget curve is drawn behind your quick run; read its end.",
        accept=lambda T: accepted_success("passive-tmaze", T, "gpt"),
        answer="a number in [0, 1]"),
}


def _run_exercise(name: str, params: Mapping[str, int | str]) -> RunExercise:
    if not isinstance(name, str) or name not in RUN_EXERCISES:
        raise ValueError(f"name must be one of {sorted(RUN_EXERCISES)}, got {name!r}")
    ex = RUN_EXERCISES[name]
    if set(params) != set(ex.params):
        raise ValueError(f"exercise {name!r} takes the parameters {sorted(ex.params)}, got "
                         f"{sorted(params)}")
    for key, allowed in ex.params.items():
        if params[key] not in allowed or isinstance(params[key], bool):
            raise ValueError(f"{key} must be one of {allowed} for exercise {name!r}, got "
                             f"{params[key]!r}")
    return ex


def parse_prediction(answer: object, words: bool) -> str | float | None:
    """A prediction as :func:`predict` reads it: ``None`` or a blank string for none; one of
    :data:`WINNERS` (case and spaces do not count) where ``words``, else a number in [0, 1]
    (a string holding one is read too). Anything else raises ``TypeError``."""
    if answer is None or (isinstance(answer, str) and not answer.strip()):
        return None
    if words:
        if isinstance(answer, str) and answer.strip().casefold() in WINNERS:
            return answer.strip().casefold()
        raise TypeError(f"answer must be one of {WINNERS} or None, got {answer!r}")
    try:
        value = float(answer) if isinstance(answer, (str, numbers.Real)) else math.nan
    except ValueError:
        value = math.nan
    if isinstance(answer, bool) or not 0.0 <= value <= 1.0:
        raise TypeError(f"answer must be a number in [0, 1] or None, got {answer!r}")
    return value


def predict(name: str, answer: str | float | None, **params: int | str) -> bool | None:
    """Check a prediction of :data:`RUN_EXERCISES` against the committed results. No answer:
    prints the question and what to run. An answer: prints whether the committed results
    support it and the numbers that decide it (the prediction is made; now compare). Returns
    ``None`` (no answer, or no committed results yet: it says why), ``True`` or ``False``."""
    ex = _run_exercise(name, params)
    answer = parse_prediction(answer, words=ex.answer == _WINNER)
    tag = f"[{name}, " + ", ".join(f"{k} = {v}" for k, v in params.items()) + "]"
    if answer is None:
        _say(f"{tag} not answered yet: set `answer` to {ex.answer} and run the cell again.",
             f"Question: {ex.question.format(**params)}", f"Then: {ex.run}")
        return None
    accepted = ex.accept(**params)
    if isinstance(accepted, str):
        _say(f"{tag} cannot be checked yet: {accepted}.")
        return None
    ok = answer in accepted
    target = (" or ".join(sorted(accepted.words)) if accepted.range is None
              else f"a value in [{accepted.range[0]:.2f}, {accepted.range[1]:.2f}]")
    _say(f"{tag} {answer} {'agrees' if ok else 'does not agree'} with the committed results "
         f"({target}): {accepted.why}.", f"Now: {ex.run}")
    return ok


# -- the setup check of a lab ------------------------------------------------------------------

def _check_python() -> str:
    where = "a virtual environment" if sys.prefix != sys.base_prefix else "no virtual environment"
    return f"Python {platform.python_version()} ({where})"


def _check_torch() -> str:
    import torch

    x = torch.ones(8, 8)
    if float((x @ x).sum()) != 512.0:
        raise RuntimeError("a matrix product gave a wrong sum")
    cuda = f"CUDA: {torch.cuda.get_device_name(0)}" if torch.cuda.is_available() else "no CUDA"
    return f"torch {torch.__version__}, {torch.get_num_threads()} threads, {cuda}"


def _check_bf16() -> str:
    import torch

    from memrl_core.agents.common import cpu_has_native_bf16

    isa = torch.backends.cpu.get_cpu_capability()
    if cpu_has_native_bf16():
        return f"native on this CPU ({isa}): the full-budget sweeps (bf16) train at speed"
    return (f"emulated on this CPU ({isa}, no AMX or AVX-512-BF16): the full-budget sweeps "
            "(bf16) would train an order of magnitude slower; the live runs (float32) do not")


def _check_envs() -> str:
    import gymnasium as gym

    import memrl_core.envs  # noqa: F401  (registers the memrl/ environments)

    names = ("memrl/PassiveTMaze-v0", "memrl/ActiveTMaze-v0", "memrl/PassiveVisualMatch-v0",
             "memrl/KeyToDoor-v0", "memrl/Pendulum-P-v0")
    for name in names:
        env = gym.make(name)
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()
    return f"gymnasium {gym.__version__}: {len(names)} environments reset and stepped"


def _check_mujoco() -> str:
    import gymnasium as gym
    import mujoco

    import memrl_core.envs  # noqa: F401  (registers the memrl/ environments)

    env = gym.make("memrl/HalfCheetah-P-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
    return f"mujoco {mujoco.__version__}: HalfCheetah-P reset and stepped"


def _check_lengths() -> str:
    got = solution("passive-reward-memory", T=4)
    if got != 4:
        raise RuntimeError(f"the Passive T-Maze's m_reward at T = 4 came out {got}, not 4")
    return "the length calculators answer an exercise"


def _check_widgets() -> str:
    import ipywidgets

    ipywidgets.IntSlider(value=1)
    return f"ipywidgets {ipywidgets.__version__} (sliders move in JupyterLab: `make lab`)"


def execution_seconds(notebook: str | Path) -> float:
    """The seconds the code cells of ``notebook`` (an ``.ipynb``) took when it was last
    executed: the sum over cells of the time from ``iopub.execute_input`` to
    ``shell.execute_reply``, as nbclient records them in each cell's ``execution`` metadata.
    Raises ``ValueError`` if no cell has that record (a notebook never executed by nbclient)."""
    cells = json.loads(Path(notebook).read_text())["cells"]
    spans = [c.get("metadata", {}).get("execution", {}) for c in cells
             if c["cell_type"] == "code"]

    def when(stamp: str) -> datetime:
        return datetime.fromisoformat(stamp.replace("Z", "+00:00"))  # Python 3.10 wants +00:00

    seconds = [(when(e["shell.execute_reply"]) - when(e["iopub.execute_input"])).total_seconds()
               for e in spans if "iopub.execute_input" in e and "shell.execute_reply" in e]
    if not seconds:
        raise ValueError(f"{notebook} has no execution times: execute it with `make sync`")
    return sum(seconds)


SETUP_CHECKS: dict[str, Callable[[], str]] = {
    "Python": _check_python, "torch": _check_torch, "bfloat16": _check_bf16,
    "environments": _check_envs,
    "MuJoCo": _check_mujoco, "length calculators": _check_lengths, "widgets": _check_widgets,
}
"""What a lab needs, each a function that returns what it found or raises what is wrong."""


def setup_check(checks: Mapping[str, Callable[[], str]] = SETUP_CHECKS,
                verbose: bool = True) -> dict[str, tuple[bool, str]]:
    """Run each of ``checks`` and print a line per check, ``ok`` or ``FAILED`` with what it
    found (a failure does not stop the others). Returns name -> ``(ok, what was found)``."""
    found = {}
    for name, run in checks.items():
        try:
            found[name] = (True, run())
        except Exception as e:  # a check reports any failure instead of stopping the rest
            found[name] = (False, f"{type(e).__name__}: {e}")
        if verbose:
            ok, text = found[name]
            print(wrap(f"{'ok' if ok else 'FAILED':6s} {name}: {text}", indent=" " * 7))
    return found


def exercises_html() -> str:
    """Every exercise as a row of an HTML table: its name, the ranges of its parameters and its
    question (with the parameters as placeholders)."""
    rows = []
    for name, ex in EXERCISES.items():
        ranges = ", ".join(f"{k} in [{lo}, {hi}]" for k, (lo, hi) in ex.ranges.items())
        rows.append(f"<tr><td><code>{name}</code></td><td>{ranges}</td>"
                    f"<td>{html.escape(ex.question)}</td></tr>")
    return ("<table><tr><th>exercise</th><th>parameters</th><th>question</th></tr>"
            + "".join(rows) + "</table>")
