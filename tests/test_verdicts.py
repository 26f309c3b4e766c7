"""The verdict rules on hand-made numbers, each verdict derived by hand from the rule's words."""

import csv
import dataclasses
import json
import math
from pathlib import Path

import pytest

from memrl_core.experiments.results import load_results, with_continuations
from memrl_core.experiments.specs import GPT_1, GPT_2, LSTM, Arm, get_experiment
from memrl_core.experiments.verdicts import (
    CLAIMS,
    NOT_REPRODUCED,
    PARTLY,
    REPRODUCED,
    RULES,
    UNTESTED,
    Claim,
    ClaimTable,
    Estimate,
    FindingsTable,
    Kind,
    ablation_text,
    claim_results,
    claims_of,
    findings,
    judge,
    table1_finding,
    verdict,
)
from memrl_core.lengths.table1 import TABLE1


def est(mean: float, ci95: float = 0.1, n: int = 5) -> Estimate:
    return Estimate(mean, ci95, n)


def claim(kind: Kind, arms=(GPT_1, LSTM), **kw) -> Claim:
    return Claim("passive-tmaze", "a claim", "the paper's number", kind, arms, **kw)


def test_at_least_every_some_none():
    c = claim(Kind.AT_LEAST, (GPT_1,), level=0.95)
    assert verdict(c, {GPT_1: {10: est(1.0), 20: est(0.95)}}).word == REPRODUCED  # 0.95 >= 0.95
    v = verdict(c, {GPT_1: {10: est(1.0), 20: est(0.9), 50: est(0.3)}})
    assert (v.word, v.holds, v.fails) == (PARTLY, (10,), (20, 50))
    assert verdict(c, {GPT_1: {10: est(0.94, 0.2)}}).word == NOT_REPRODUCED  # the mean decides


def test_at_line_uses_the_lower_end_of_the_interval():
    c = claim(Kind.AT_LINE, (LSTM,), level=0.5)
    # 0.58 - 0.1 = 0.48 <= 0.5: reaches the line; 0.7 - 0.1 = 0.6 > 0.5: clear of it
    assert verdict(c, {LSTM: {10: est(0.58)}}).word == REPRODUCED
    assert verdict(c, {LSTM: {10: est(0.58), 20: est(0.7)}}).word == PARTLY
    assert verdict(c, {LSTM: {10: est(0.7)}}).word == NOT_REPRODUCED


def test_above_needs_intervals_apart():
    c = claim(Kind.ABOVE)
    # [0.8, 1.0] against [0.5, 0.7]: apart; [0.65, 0.85] against [0.5, 0.7]: they overlap
    assert verdict(c, {GPT_1: {10: est(0.9)}, LSTM: {10: est(0.6)}}).word == REPRODUCED
    overlap = {GPT_1: {10: est(0.75)}, LSTM: {10: est(0.6)}}
    assert verdict(c, overlap).word == NOT_REPRODUCED
    # touching intervals ([0.625, 0.875] and [0.375, 0.625], exact in binary) are not apart
    touching = {GPT_1: {10: est(0.75, 0.125)}, LSTM: {10: est(0.5, 0.125)}}
    assert verdict(c, touching).word == NOT_REPRODUCED
    v = verdict(c, {GPT_1: {10: est(0.9), 20: est(0.75)}, LSTM: {10: est(0.6), 20: est(0.6)}})
    assert (v.word, v.holds, v.fails) == (PARTLY, (10,), (20,))


def test_not_above_fails_only_where_a_is_clear_above_b():
    c = claim(Kind.NOT_ABOVE, (GPT_2, GPT_1))
    assert verdict(c, {GPT_2: {10: est(0.75)}, GPT_1: {10: est(0.6)}}).word == REPRODUCED
    assert verdict(c, {GPT_2: {10: est(0.3)}, GPT_1: {10: est(0.6)}}).word == REPRODUCED
    assert verdict(c, {GPT_2: {10: est(0.9)}, GPT_1: {10: est(0.6)}}).word == NOT_REPRODUCED


def test_degrades_compares_the_shortest_and_longest_tested_length():
    c = claim(Kind.DEGRADES, (LSTM, GPT_1))
    apart = {10: est(0.9), 20: est(0.99), 50: est(0.5)}  # [0.4, 0.6] below [0.8, 1.0]
    lower = {10: est(0.7), 50: est(0.6)}                  # lower mean, overlapping intervals
    rises = {10: est(0.5), 50: est(0.6)}
    assert verdict(c, {LSTM: apart, GPT_1: apart}).word == REPRODUCED
    assert verdict(c, {LSTM: apart, GPT_1: lower}).word == PARTLY
    assert verdict(c, {LSTM: apart, GPT_1: rises}).word == PARTLY
    assert verdict(c, {LSTM: rises, GPT_1: rises}).word == NOT_REPRODUCED
    assert verdict(c, {LSTM: {10: est(0.9)}, GPT_1: {10: est(0.9)}}).word == UNTESTED


def test_range_outside_the_grid_is_untested():
    c = claim(Kind.AT_LINE, (LSTM,), level=0.5, lengths=(250, None))
    v = verdict(c, {LSTM: {10: est(0.9), 50: est(0.9)}})
    assert v.word == UNTESTED and "T = 10, T = 50" in v.ours
    # only the lengths inside the range are judged
    c = claim(Kind.AT_LEAST, (GPT_1,), level=0.95, lengths=(20, 100))
    v = verdict(c, {GPT_1: {10: est(0.1), 50: est(1.0), 200: est(0.1)}})
    assert (v.word, v.holds, v.fails) == (REPRODUCED, (50,), ())


def test_a_length_needs_two_seeds_of_every_arm():
    c = claim(Kind.ABOVE)
    v = verdict(c, {GPT_1: {10: est(0.9, 0.0, n=1)}, LSTM: {10: est(0.1)}})
    assert v.word == UNTESTED and v.ours.endswith("(ours: T = 10 with only 1 seed)")
    # a length outside the claim's range is named without its seeds
    from_100 = claim(Kind.AT_LEAST, (GPT_1,), level=0.95, lengths=(100, None))
    v = verdict(from_100, {GPT_1: {20: est(0.9, 0.0, n=1), 200: est(0.9, 0.0, n=1)}})
    assert v.ours.endswith("(ours: T = 20, T = 200 with only 1 seed)")
    # a length where only one arm was run is not tested either
    v = verdict(c, {GPT_1: {10: est(0.9), 20: est(0.9)}, LSTM: {10: est(0.9)}})
    assert (v.word, v.holds, v.fails) == (NOT_REPRODUCED, (), (10,))


def test_tasks_as_points():
    c = claim(Kind.ABOVE, (LSTM, GPT_1), task="Pendulum-P")
    e = {LSTM: {"Pendulum-P": est(-700.0, 50.0), "Pendulum-V": est(-2000.0, 50.0)},
         GPT_1: {"Pendulum-P": est(-1200.0, 200.0), "Pendulum-V": est(-1000.0, 50.0)}}
    v = verdict(c, e)
    assert (v.word, v.holds) == (REPRODUCED, ("Pendulum-P",))
    assert verdict(claim(Kind.ABOVE, (LSTM, GPT_1), task="Hopper-P"), e).word == UNTESTED


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nan_estimates_are_refused(bad):
    with pytest.raises(ValueError, match="finite"):
        Estimate(bad, 0.1, 5)
    with pytest.raises(ValueError, match="finite"):
        Estimate(0.5, bad, 5)


def test_empty_results_are_refused():
    c = claim(Kind.ABOVE)
    with pytest.raises(ValueError, match="no results to judge"):
        verdict(c, {})
    with pytest.raises(ValueError, match="no results to judge"):
        verdict(c, {GPT_1: {}, LSTM: {}})
    with pytest.raises(ValueError, match="no results for LSTM"):
        verdict(c, {GPT_1: {10: est(0.9)}})


def test_malformed_claims_are_refused():
    with pytest.raises(ValueError, match="two arms"):
        claim(Kind.ABOVE, (GPT_1,))
    with pytest.raises(ValueError, match="level"):
        claim(Kind.AT_LEAST, (GPT_1,))
    with pytest.raises(ValueError, match="level"):
        claim(Kind.ABOVE, level=0.5)


def test_table_text_carries_numbers_verdicts_and_rules():
    c = claim(Kind.AT_LEAST, (GPT_1,), level=0.95)
    table = ClaimTable([verdict(c, {GPT_1: {10: est(1.0, 0.0), 20: est(0.78, 0.27)}})])
    text, page = repr(table), table._repr_html_()
    for part in ("1.00 ± 0.00 at T = 10", "0.78 ± 0.27 at T = 20", PARTLY, "at least:"):
        assert part in text and part in page
    assert " ".join(RULES[Kind.AT_LEAST].split()[:4]) in text


def test_every_claim_is_well_formed():
    for c in CLAIMS:
        assert c.statement and c.paper and c.kind in RULES


# -- the results page -------------------------------------------------------------------------

def _write_passive(root: Path, success: dict[tuple[Arm, int], float],
                   name: str = "passive-tmaze", seeds: tuple[int, ...] = (0, 1)) -> None:
    """A results folder of ``name`` under ``root`` with ``seeds`` of each (arm, T) in
    ``success``, every evaluation at that success rate (so the final value is that rate); a
    continuation's runs name the runs they continue and begin with their rows, which must be
    under ``root`` already."""
    spec = get_experiment(name)
    folder = root / spec.name
    folder.mkdir(parents=True)
    runs = {}
    for run in spec.runs("full"):
        rate = success.get((run.arm, run.T))
        if rate is None or run.seed not in seeds:
            continue
        runs[run.run_id] = {"config": dataclasses.asdict(run.config()),
                            **({"continues": run.source.run_id} if run.source else {})}
        head = []
        if run.source:
            with open(root / spec.continues / f"{run.source.run_id}.csv", newline="") as f:
                head = list(csv.reader(f))[1:]
        with open(folder / f"{run.run_id}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["env_steps", "eval_success", "eval_return"])
            w.writerows(head + [[100 * (len(head) + i), rate, rate] for i in (1, 2)])
    (folder / "runs.json").write_text(json.dumps({"budget": "full", "runs": runs}))


def test_judge_is_untested_while_an_arm_has_no_results():
    c = claims_of("passive-tmaze")[2]  # GPT ahead of the LSTM
    v = judge(c, None)
    assert (v.word, v.reason) == (UNTESTED, "no results yet for GPT (1 layer, 1 head), LSTM")


def test_findings_from_a_results_folder(tmp_path: Path):
    # GPT 1.0 and LSTM 0.5 on both seeds at T = 25: intervals of half-width 0
    _write_passive(tmp_path, {(GPT_1, 20): 1.0, (LSTM, 20): 0.5})
    rows = findings(tmp_path, Ts=(7,))
    chapter6 = [f for f in rows if f.chapter == "06_passive_tmaze"]
    # passive-tmaze's claims, then those of passive-long (3), passive-long-half, -half-lr,
    # -half-continued, -half-target, -half-updates, -half-fp32, -half-fp32-continued,
    # -half-fp32-lr, -half-nstep and -half-nstep-continued (1 each)
    passive, longer = chapter6[:3], chapter6[3:]
    # the LSTM's fall (T >= 250) and GPT's lead (T >= 500) speak of lengths beyond T = 20
    assert [f.word for f in passive] == [REPRODUCED, UNTESTED, UNTESTED]
    assert len(longer) == 13 and all(f.word == UNTESTED for f in longer)
    assert passive[0].ours == "GPT (1 layer, 1 head): 1.00 ± 0.00 at T = 20"
    assert passive[1].reason == passive[2].reason == ("no tested length in the claim's "
                                                      "range (ours: T = 20)")
    # 2 arms x 4 lengths x 5 seeds planned, 2 x 2 written
    assert passive[0].scale == ("T ∈ {10, 20, 30, 50} × 2 arms × 5 seeds, 300 episodes per "
                                "run; 4 of 40 runs in results/")
    others = [f for f in rows[:-1] if f.chapter != "06_passive_tmaze"]
    assert others and all(f.word == UNTESTED for f in others)  # no other folder under tmp_path
    assert rows[-1].chapter == "04_table1"
    areas = [f.area for f in rows]
    assert areas == sorted(areas, key=["memory", "credit assignment", "short-term memory",
                                       "lengths of the benchmarks"].index)
    table = FindingsTable(rows)
    assert table.counts()[REPRODUCED] == 1 + (rows[-1].word == REPRODUCED)
    assert '<a href="06_passive_tmaze.html">' in table._repr_html_()
    assert "verdict: reproduced (holds at T = 20)" in repr(table)


def test_a_continued_sweeps_claim_is_judged_with_its_runs_in_their_sources_place(
        tmp_path: Path):
    """passive-long-half ends at 0 at T = 200 (seeds 0 to 2); its continuation trains seeds 0
    and 1 on to 1.0. The continued claim is judged on the three seeds {1, 1, 0} (mean 2/3,
    normal 95% interval 2/3 +- 1.96 * sqrt(1/3) / sqrt(3)), the half-width claim on {0, 0, 0};
    the scale counts the continuation's own runs."""
    qk = get_experiment("passive-long-half").arms[0]
    _write_passive(tmp_path, {(qk, 200): 0.0}, "passive-long-half", (0, 1, 2))
    _write_passive(tmp_path, {(qk, 200): 1.0}, "passive-long-half-continued", (0, 1))
    rows = {f.statement: f for f in findings(tmp_path, Ts=(7,))}
    half, cont = (rows[claims_of(n)[0].statement]
                  for n in ("passive-long-half", "passive-long-half-continued"))
    assert half.ours == "GPT (1 layer, 1 head, QK-norm 3): 0.00 ± 0.00 at T = 200"
    ci = 1.96 * math.sqrt(1 / 3) / math.sqrt(3)
    assert cont.ours == (f"GPT (1 layer, 1 head, QK-norm 3): {2 / 3:.2f} ± {ci:.2f} at "
                         "T = 200")
    assert (half.word, cont.word) == (NOT_REPRODUCED, NOT_REPRODUCED)
    assert cont.scale.endswith("; 2 of 7 runs in results/")
    merged = claim_results("passive-long-half-continued", tmp_path)
    assert sorted(r.run_id for r in merged.runs) == [
        "passive-k8-half-T200-gpt-1l1h-qk3-s2", "passive-k8-half-cont-T200-gpt-1l1h-qk3-s0",
        "passive-k8-half-cont-T200-gpt-1l1h-qk3-s1"]
    assert [r.run_id for r in claim_results("passive-long-half", tmp_path).runs] == [
        f"passive-k8-half-T200-gpt-1l1h-qk3-s{seed}" for seed in (0, 1, 2)]
    with pytest.raises(ValueError, match="passive-long does not continue passive-long-half"):
        with_continuations(merged, dataclasses.replace(merged, spec=get_experiment(
            "passive-long")))
    # the same seeds trained again (another CPU rounds differently): not the runs continued
    again = tmp_path / "trained-again"
    _write_passive(again, {(qk, 200): 0.5}, "passive-long-half", (0, 1, 2))
    with pytest.raises(ValueError, match="passive-k8-half-cont-T200-gpt-1l1h-qk3-s0 in "
                       "passive-long-half-continued does not begin with the log of "
                       "passive-k8-half-T200-gpt-1l1h-qk3-s0 in passive-long-half"):
        with_continuations(load_results("passive-long-half", root=again),
                           load_results("passive-long-half-continued", root=tmp_path))


def test_table1_finding_counts_comparisons():
    by_name = {e.name: e for e in TABLE1}
    # bsuite Memory Length at T = 7: (T, T, 1) in the paper, (7, 7, 1) ours
    f = table1_finding((7,), [by_name["Memory Length"]])
    assert (f.word, f.ours) == (REPRODUCED, "3 of 3 comparisons agree")
    # Autoencode at odd T plays back 3 cards: (6, 6, 1) against the paper's (T, T, 1)
    f = table1_finding((7,), [by_name["Memory Length"], by_name["Autoencode"]])
    assert (f.word, f.ours) == (PARTLY, "4 of 6 comparisons agree")
    assert f.reason == "outside the paper's range on Autoencode"
    assert table1_finding((7,), [by_name["Reacher-pomdp"]]).word == UNTESTED  # no model


def test_an_ablation_differs_exactly_where_the_intervals_part(tmp_path: Path):
    # both seeds equal within a folder: every interval has half-width 0, so the intervals
    # overlap exactly where the two rates are equal
    _write_passive(tmp_path / "a", {(GPT_1, 20): 1.0, (LSTM, 20): 0.5, (LSTM, 30): 0.5})
    _write_passive(tmp_path / "b", {(GPT_1, 20): 1.0, (LSTM, 20): 1.0})
    a, b = (load_results("passive-tmaze", "full", root=tmp_path / k) for k in "ab")
    lines = ablation_text(a, b).split("\n")
    assert lines[0] == "final eval_success: passive-tmaze | passive-tmaze"
    assert "    T =  20: 0.50 ± 0.00 | 1.00 ± 0.00  (differ)" in lines
    assert "    T =  20: 1.00 ± 0.00 | 1.00 ± 0.00" in lines
    assert not any("T =  30" in line for line in lines)  # not in b: not shared
    assert lines[-1] == ("The 95% intervals do not overlap at 1 of 2 shared points: LSTM at "
                         "T = 20.")
    same = " ".join(ablation_text(a, a).split("\n")[-2:])
    assert same == ("The 95% intervals overlap at all 3 shared points: no evidence that the "
                    "deviation changes the outcome.")
    # a header longer than the width puts the two names on a line of their own
    narrow = ablation_text(a, b, width=40).split("\n")
    assert narrow[:2] == ["final eval_success:", "  passive-tmaze | passive-tmaze"]
    assert narrow[2:4] == lines[1:3]
