"""The lab exercises: their answers against the paper's values and hand derivations, and what
``check`` says and refuses."""

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from memrl_core import exercises
from memrl_core.exercises import (
    EXERCISES,
    RUN_EXERCISES,
    SETUP_CHECKS,
    SHEET_COLUMNS,
    accepted_success,
    accepted_winner,
    assignment,
    check,
    execution_seconds,
    exercises_html,
    grade,
    grade_class,
    marks,
    parse_answer,
    predict,
    setup_check,
    sheets,
    solution,
)
from memrl_core.experiments import EXPERIMENTS as EXPERIMENTS_BY_NAME
from memrl_core.experiments.verdicts import committed_results

# name -> (the answer derived by hand, as a function of the parameters; two parameter sets)
DERIVED = {
    # Example 1 and Table 1: the last reward pays for the goal only o_1 showed
    "passive-reward-memory": (lambda T: T, [{"T": 5}, {"T": 12}]),
    # the goal is first seen at o_2 and acted on at step T: the suffix o_2 .. o_T, T - 1 long
    "active-policy-memory": (lambda T: T - 1, [{"T": 6}, {"T": 11}]),
    # observations are fixed at the start and revealed on a timetable: no history needed
    "memory-chain-transition-memory": (lambda T: 0, [{"T": 3}, {"T": 9}]),
    # Table 1: the first step to the oracle pays only at the end
    "active-credit-assignment": (lambda T: T, [{"T": 5}, {"T": 9}]),
    # Table 1: the umbrella taken at t = 1 pays at t = T (the noise has mean zero)
    "umbrella-credit-assignment": (lambda T: T, [{"T": 4}, {"T": 10}]),
    # Sec. 2.2: n backups for a choice rewarded n steps later
    "delayed-choice-backups": (lambda n: n, [{"n": 1}, {"n": 7}]),
    # the priest speaks at step D + 1, the choice is made at step 2D + 1: D + 1 observations
    "heaven-hell-policy-memory": (lambda corridor: corridor + 1, [{"corridor": 1},
                                                                  {"corridor": 6}]),
    # an MDP whose optimal action depends on the observed need: exactly 1
    "umbrella-policy-memory": (lambda T: 1, [{"T": 3}, {"T": 12}]),
    # P(o_{t+1} | o_t, a_{t-n}): the shortest suffix holding a_{t-n} is h_{t-n:t}, n + 1 long
    "delayed-execution-transition-memory": (lambda n: n + 1, [{"n": 1}, {"n": 3}]),
}


def test_every_exercise_has_derived_answers():
    assert set(DERIVED) == set(EXERCISES)


@pytest.mark.parametrize("name", sorted(DERIVED))
def test_solutions_match_the_derivations(name):
    derived, parameter_sets = DERIVED[name]
    for params in parameter_sets:
        assert solution(name, **params) == derived(**params)


def test_check_says_unanswered_right_and_wrong(capsys):
    assert check("active-policy-memory", None, T=6) is None
    out = " ".join(capsys.readouterr().out.split())  # the text is wrapped to the page width
    assert "not answered yet" in out and "Active T-Maze with horizon T = 6" in out
    assert check("active-policy-memory", 5, T=6) is True
    assert "5 is right" in capsys.readouterr().out
    assert check("active-policy-memory", np.int64(5), T=6) is True  # numpy integers count
    capsys.readouterr()
    assert check("active-policy-memory", 6, T=6) is False
    out = capsys.readouterr().out
    assert "6 is not right" in out and "Hint:" in out


@pytest.mark.parametrize("answer", [5.0, 5.7, True, "5.7", "five", "5 5", "٥"])
def test_answers_that_are_not_integers_are_refused(answer):
    with pytest.raises(TypeError, match="answer must be an integer, a string holding one"):
        check("passive-reward-memory", answer, T=5)
    with pytest.raises(TypeError, match="answer must be an integer, a string holding one"):
        grade("ada", {"passive-reward-memory": answer})


@pytest.mark.parametrize(("answer", "value"), [("5", 5), (" 5 ", 5), ("+5", 5), ("-2", -2),
                                               (np.int32(5), 5), ("", None), ("  ", None),
                                               (None, None)])
def test_check_and_grade_read_answers_alike(answer, value, capsys):
    assert parse_answer(answer) == value
    T = assignment("ada")["passive-reward-memory"]["T"]  # m_reward = T: right only if value == T
    right = grade("ada", {"passive-reward-memory": answer})[0] == 1
    expected = None if value is None else value == T
    assert check("passive-reward-memory", answer, T=T) is expected
    assert right == (expected is True)
    assert check("passive-reward-memory", str(T), T=T) is True
    capsys.readouterr()


def test_bad_names_and_parameters_are_refused():
    with pytest.raises(ValueError, match="name must be one of"):
        check("no-such-exercise", None, T=5)
    with pytest.raises(ValueError, match=r"T must be an integer in \[4, 40\]"):
        solution("passive-reward-memory", T=3)
    with pytest.raises(ValueError, match=r"T must be an integer in \[4, 40\]"):
        solution("passive-reward-memory", T=6.5)
    with pytest.raises(ValueError, match=r"takes the parameters \['n'\]"):
        solution("delayed-choice-backups", T=5)


def test_an_assignment_is_a_fixed_sheet_within_the_ranges():
    sheet = assignment("ada")
    assert sheet == assignment(" ada ") == assignment("ADA") == assignment("\tAda\n")
    assert set(sheet) == set(EXERCISES)
    for name, params in sheet.items():
        assert all(EXERCISES[name].ranges[k][0] <= v <= EXERCISES[name].ranges[k][1]
                   for k, v in params.items())
    students = ("ada", "alan", "grace", "edsger")
    assert len({str(assignment(s)) for s in students}) == len(students)
    for bad in ("", "  ", 3):
        with pytest.raises(ValueError, match="student must be a non-empty string"):
            assignment(bad)


def test_grade_counts_the_right_answers():
    sheet = assignment("grace")
    answers = {name: DERIVED[name][0](**params) for name, params in sheet.items()}
    assert grade("grace", answers) == (len(EXERCISES), len(EXERCISES))
    answers["passive-reward-memory"] += 1
    del answers["umbrella-policy-memory"]
    assert grade("grace", answers) == (len(EXERCISES) - 2, len(EXERCISES))
    with pytest.raises(ValueError, match="unknown exercises"):
        grade("grace", {"no-such-exercise": 1})


def test_the_html_table_has_a_row_per_exercise_with_its_question_escaped():
    table = exercises_html()
    assert table.count("<tr>") == len(EXERCISES) + 1  # the header row, then one per exercise
    assert "bsuite&#x27;s Umbrella Length" in table and "bsuite's" not in table


def _csv(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def right_answer(student: str, name: str) -> int:
    return DERIVED[name][0](**assignment(student)[name])


def test_marks_per_exercise():
    out = marks("grace", {"passive-reward-memory": right_answer("grace", "passive-reward-memory"),
                          "active-policy-memory": ""})
    assert out["passive-reward-memory"] is True and out["active-policy-memory"] is False
    assert sum(out.values()) == 1 and set(out) == set(EXERCISES)


def test_sheets_from_a_class_list(tmp_path: Path):
    # a spreadsheet's byte-order mark, an extra column, spaces and capitals around the ids
    class_csv = tmp_path / "class.csv"
    class_csv.write_text("\ufeffid,name\n Ada ,Ada L.\nGRACE,Grace H.\n", encoding="utf-8")
    rows = sheets(class_csv, tmp_path / "sheets.csv")
    assert len(rows) == 2 * len(EXERCISES)
    written = _rows(tmp_path / "sheets.csv")
    assert tuple(written[0]) == SHEET_COLUMNS and written == rows
    ada = {r["exercise"]: r for r in rows if r["id"] == "Ada"}
    T = assignment("ada")["passive-reward-memory"]["T"]
    assert ada["passive-reward-memory"]["parameters"] == f"T={T}"
    assert f"horizon T = {T}?" in ada["passive-reward-memory"]["question"]


def test_grade_class_writes_marks_per_exercise(tmp_path: Path):
    class_csv = _csv(tmp_path / "class.csv", "id\n Ada \nGRACE\nalan\n")
    p, a = "passive-reward-memory", "active-policy-memory"
    answers_csv = _csv(tmp_path / "answers.csv",
                       f"id,{p},{a}\n"
                       f"ada,{right_answer('ada', p)},{right_answer('ada', a) + 1}\n"
                       f"grace , {right_answer('grace', p)} ,38.7\n")
    out = grade_class(class_csv, answers_csv, tmp_path / "marks.csv")
    n = len(EXERCISES)
    # Ada: p right, a wrong; Grace: p right (spaces stripped), a unreadable; Alan: no row
    assert [(r["id"], r[p], r[a], r["right"], r["total"], r["invalid"]) for r in out] == [
        ("Ada", 1, 0, 1, n, ""), ("GRACE", 1, 0, 1, n, a), ("alan", 0, 0, 0, n, "")]
    written = _rows(tmp_path / "marks.csv")
    assert list(written[0]) == ["id", *EXERCISES, "right", "total", "invalid"]
    assert [r["right"] for r in written] == ["1", "1", "0"]


def test_grade_class_refuses_files_it_cannot_match(tmp_path: Path):
    class_csv = _csv(tmp_path / "class.csv", "id\nada\n")
    with pytest.raises(ValueError, match=r"ids not in the class list: \['bob'\]"):
        grade_class(class_csv, _csv(tmp_path / "a1.csv", "id\nbob\n"))
    with pytest.raises(ValueError, match="unknown exercise columns"):
        grade_class(class_csv, _csv(tmp_path / "a2.csv", "id,no-such-exercise\nada,1\n"))
    with pytest.raises(ValueError, match="repeats the ids"):
        grade_class(_csv(tmp_path / "c2.csv", "id\nada\n ADA\n"), class_csv)
    with pytest.raises(ValueError, match="needs a header row with an 'id' column"):
        sheets(_csv(tmp_path / "c3.csv", "student\nada\n"))


def test_setup_check_reports_every_check(capsys):
    found = setup_check()
    assert set(found) == set(SETUP_CHECKS)
    assert all(ok for ok, _ in found.values()), found  # the locked environment has everything
    rows = [line for line in capsys.readouterr().out.splitlines()
            if not line.startswith(" ")]  # a long row wraps onto indented lines
    assert len(rows) == len(SETUP_CHECKS) and rows[0].startswith("ok     Python: Python 3.")


def test_setup_check_goes_on_after_a_failure(capsys):
    def broken() -> str:
        raise ImportError("No module named 'mujoco'")

    found = setup_check({"MuJoCo": broken, "Python": SETUP_CHECKS["Python"]})
    assert found["MuJoCo"] == (False, "ImportError: No module named 'mujoco'")
    assert found["Python"][0] is True
    assert capsys.readouterr().out.startswith("FAILED MuJoCo: ImportError: No module named")


# -- predict, then train ----------------------------------------------------------------------

def _write_passive(root: Path, success: dict[tuple[str, int], float]) -> None:
    """passive-tmaze results under ``root``: seeds 0 and 1 of each (encoder, T) in
    ``success``, every evaluation at that success rate (the final value, with a 0 interval)."""
    spec = EXPERIMENTS_BY_NAME["passive-tmaze"]
    folder = root / spec.name
    folder.mkdir(parents=True)
    runs = {}
    for run in spec.runs("full"):
        rate = success.get((run.arm.encoder, run.T))
        if rate is None or run.seed > 1:
            continue
        runs[run.run_id] = {"config": dataclasses.asdict(run.config())}
        (folder / f"{run.run_id}.csv").write_text(
            f"env_steps,eval_success,eval_return\n100,{rate},{rate}\n200,{rate},{rate}\n")
    (folder / "runs.json").write_text(json.dumps({"budget": "full", "runs": runs}))


# the lengths of the exercises' grids (the specs' full budgets): T1, T2 on both mazes, T3 passive
T1, T2 = RUN_EXERCISES["passive-winner"].params["T"][:2]
T3 = next(T for T in RUN_EXERCISES["passive-gpt-success"].params["T"] if T not in (T1, T2))


@pytest.fixture
def committed(tmp_path: Path, monkeypatch) -> Path:
    # GPT 1.0 and the LSTM 0.5 at T1; both 0.5 at T2; nothing at T3
    _write_passive(tmp_path, {("gpt", T1): 1.0, ("lstm", T1): 0.5, ("gpt", T2): 0.5,
                              ("lstm", T2): 0.5})
    monkeypatch.setattr(exercises, "committed_results",
                        lambda experiment, root=None: committed_results(experiment, tmp_path))
    return tmp_path


def test_accepted_answers_come_from_the_committed_results(committed: Path):
    assert accepted_winner("passive-tmaze", T1).words == {"gpt"}  # [1, 1] above [0.5, 0.5]
    assert accepted_winner("passive-tmaze", T2).words == {"tie"}  # the same interval
    assert f"no LSTM runs at T = {T3}" in accepted_winner("passive-tmaze", T3)
    success = accepted_success("passive-tmaze", T1, "gpt")
    assert success.range == (0.95, 1.0)  # [1 - 0 - 0.05, min(1, 1 + 0 + 0.05)]
    assert 0.96 in success and 0.9 not in success and "gpt" not in success


def test_predict_says_whether_the_committed_results_agree(committed: Path, capsys):
    assert predict("passive-winner", None, T=T1) is None
    out = " ".join(capsys.readouterr().out.split())
    assert "not answered yet" in out and f"Passive T-Maze, T = {T1}" in out
    assert predict("passive-winner", " GPT ", T=T1) is True
    assert "gpt agrees with the committed results (gpt)" in capsys.readouterr().out
    assert predict("passive-winner", "lstm", T=T1) is False
    assert predict("passive-winner", "tie", T=T2) is True
    assert predict("passive-gpt-success", "0.97", T=T1) is True
    assert predict("passive-gpt-success", 0.9, T=T1) is False
    capsys.readouterr()
    assert predict("passive-gpt-success", 0.5, T=T3) is None
    assert "cannot be checked yet" in capsys.readouterr().out


@pytest.mark.parametrize(("name", "answer"), [("passive-winner", "maybe"),
                                              ("passive-winner", 1),
                                              ("passive-gpt-success", 1.5),
                                              ("passive-gpt-success", "high"),
                                              ("passive-gpt-success", True)])
def test_predictions_of_the_wrong_kind_are_refused(name, answer):
    with pytest.raises(TypeError, match="answer must be"):
        predict(name, answer, T=T1)


def test_run_exercises_refuse_bad_names_and_parameters():
    with pytest.raises(ValueError, match="name must be one of"):
        predict("no-such-exercise", None, T=T1)
    with pytest.raises(ValueError, match=r"T must be one of \("):
        predict("passive-winner", None, T=7)
    with pytest.raises(ValueError, match="takes the parameters"):
        predict("pixel-winner", None, T=T1)


def test_execution_seconds_sums_the_recorded_cell_times(tmp_path: Path):
    def cell(start: str, end: str) -> dict:
        return {"cell_type": "code", "metadata": {"execution": {
            "iopub.execute_input": start, "shell.execute_reply": end}}}

    nb = {"cells": [cell("2026-12-16T10:00:00.000Z", "2026-12-16T10:00:00.500Z"),
                    {"cell_type": "markdown", "metadata": {}},
                    {"cell_type": "code", "metadata": {}},  # no record: not counted
                    cell("2026-12-16T10:00:01.000Z", "2026-12-16T10:00:03.250Z")]}
    path = tmp_path / "nb.ipynb"
    path.write_text(json.dumps(nb))
    assert execution_seconds(path) == 0.5 + 2.25
    path.write_text(json.dumps({"cells": nb["cells"][1:3]}))
    with pytest.raises(ValueError, match="no execution times"):
        execution_seconds(path)
