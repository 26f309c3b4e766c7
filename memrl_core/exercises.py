"""Exercises for a course lab, whose answers the notebook checks.

Each exercise asks for one length of a task from the paper (Ni et al. 2023, Defs. 1-4; its
Table 1 and Appendix B) or one fact of the TD(0) remark of its Sec. 2.2, for a horizon (or
delay) the student, or the instructor, picks.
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
sheet every time, for the student and the instructor alike), and :func:`grade` counts the
right answers of a sheet.
"""

from __future__ import annotations

import html
import numbers
import textwrap
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from memrl_core.lengths import TabularPOMDP, analyze, delayed_choice_mdp, td0_backup_gaps
from memrl_core.lengths.tasks import (
    active_tmaze,
    delayed_execution,
    heaven_hell,
    memory_length,
    passive_tmaze,
    umbrella_length,
)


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
        question="What is the reward memory length r^M (Def. 1) of the Passive T-Maze with "
                 "horizon T = {T}?",
        ranges={"T": (4, 40)},
        solve=_length(passive_tmaze, "reward_memory"),
        hint="Which observation shows where the goal is, and at which step is the reward for "
             "reaching it paid? The suffix must reach back to that observation.",
    ),
    "active-policy-memory": Exercise(
        question="What is the policy memory length l_mem(pi*) (Def. 4) of the optimal policy "
                 "with the shortest memory in the Active T-Maze with horizon T = {T}?",
        ranges={"T": (5, 40)},
        solve=_length(active_tmaze, "policy_memory"),
        hint="At which step does an optimal agent first see the goal, and at which step must it "
             "act on what it saw? Count the observations in between, both included.",
    ),
    "memory-chain-transition-memory": Exercise(
        question="bsuite's Memory Length task with T = {T} (memrl_core.lengths.tasks."
                 "memory_length): what is its transition memory length tr^M (Def. 2)?",
        ranges={"T": (2, 20)},
        solve=_length(memory_length, "transition_memory"),
        hint="Does the next observation depend on the history, or on the actions, at all? "
             "A length counts the observations the prediction needs.",
    ),
    "active-credit-assignment": Exercise(
        question="What is the credit-assignment length c^M (Def. 3) of the Active T-Maze with "
                 "horizon T = {T}?",
        ranges={"T": (4, 30)},
        solve=_length(active_tmaze, "credit_assignment"),
        hint="The first optimal action (stepping left to the oracle) earns nothing at once. "
             "From which n on do the n-step reward sums G_n prefer it?",
    ),
    "umbrella-credit-assignment": Exercise(
        question="bsuite's Umbrella Length task with T = {T} (memrl_core.lengths.tasks."
                 "umbrella_length): what is its credit-assignment length c^M (Def. 3)?",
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
                 "heaven_hell): what is the policy memory length l_mem(pi*) (Def. 4)?",
        ranges={"corridor": (1, 12)},
        solve=_length(heaven_hell, "policy_memory"),
        hint="At which step does an optimal agent hear the priest, and at which step does it "
             "choose between heaven and hell?",
    ),
    "umbrella-policy-memory": Exercise(
        question="bsuite's Umbrella Length task with T = {T}: what is the policy memory length "
                 "l_mem(pi*) (Def. 4)? (Its credit-assignment length is the exercise of the "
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
                 "tr^M (Def. 2)?",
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


def check(name: str, answer: int | None, **params: int) -> bool | None:
    """Print whether ``answer`` is right; ``None`` means not answered yet (prints the question
    and a hint). Returns ``None``, ``True`` or ``False``."""
    ex = _exercise(name, params)
    if answer is not None and not _is_integer(answer):
        raise TypeError(f"answer must be an integer or None, got {answer!r}")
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
    print("\n".join(textwrap.fill(p, width=88, subsequent_indent="  ") for p in paragraphs))


def assignment(student: str) -> dict[str, dict[str, int]]:
    """Every exercise's parameters for one student: drawn uniformly from each range by a
    generator seeded with the CRC-32 of ``student`` (an id or a name), so the sheet is the same
    on every machine and in every session."""
    if not isinstance(student, str) or not student.strip():
        raise ValueError(f"student must be a non-empty string (an id or a name), got {student!r}")
    rng = np.random.default_rng(zlib.crc32(student.strip().encode()))
    return {name: {key: int(rng.integers(low, high + 1)) for key, (low, high) in ex.ranges.items()}
            for name, ex in EXERCISES.items()}


def grade(student: str, answers: Mapping[str, int | None]) -> tuple[int, int]:
    """``(right, total)`` for a student's ``answers`` (exercise name -> answer) to their
    :func:`assignment`; a missing or ``None`` answer counts as not right."""
    unknown = set(answers) - set(EXERCISES)
    if unknown:
        raise ValueError(f"answers has unknown exercises {sorted(unknown)}; the exercises are "
                         f"{sorted(EXERCISES)}")
    sheet = assignment(student)
    right = sum(answers.get(name) is not None and int(answers[name]) == solution(name, **params)
                for name, params in sheet.items())
    return right, len(sheet)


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
