"""The lab exercises: their answers against the paper's values and hand derivations, and what
``check`` says and refuses."""

import numpy as np
import pytest

from memrl_core.exercises import EXERCISES, assignment, check, exercises_html, grade, solution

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


@pytest.mark.parametrize("answer", ["5", 5.0, True])
def test_answers_that_are_not_integers_are_refused(answer):
    with pytest.raises(TypeError, match="answer must be an integer or None"):
        check("passive-reward-memory", answer, T=5)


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
    assert sheet == assignment(" ada ") and set(sheet) == set(EXERCISES)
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
