"""Experiment specs, the resumable ``reproduce``, results I/O, the paper's statistics, plots and
widgets (memrl_core.experiments, memrl_core.plotting, memrl_core.widgets)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import torch

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from ipywidgets.widgets.widget import _instances  # noqa: E402
from ipywidgets.widgets.widget_link import Link  # noqa: E402

from memrl_core.experiments import (  # noqa: E402
    EXPERIMENTS,
    Arm,
    Budget,
    ExperimentResults,
    ExperimentSpec,
    RunResult,
    final_performance,
    final_table,
    get_experiment,
    load_results,
    reproduce,
    score,
)
from memrl_core.experiments import specs as specs_module  # noqa: E402
from memrl_core.plotting import (  # noqa: E402
    continuation_figure,
    decoupling_figure,
    plot_final_vs_T,
)
from memrl_core.train import RunDirError  # noqa: E402
from memrl_core.widgets import precomputed_switch, train_live  # noqa: E402

torch.set_num_threads(1)
TMAZE_EXPERIMENTS = ("passive-tmaze", "active-tmaze", "active-scaling",
                     *(spec.name for spec in specs_module.PROTOCOL_STUDY))
T_TINY = 4
TINY = ExperimentSpec(
    name="tiny", title="tiny", sweep="T", env=specs_module.PASSIVE, algo="ddqn",
    arms=(Arm("lstm"),),
    quick=Budget(grid=(T_TINY,), seeds=(0, 1), num_episodes=20, eval_every=5),
    full=Budget(grid=(T_TINY,), seeds=(0,), num_episodes=200, eval_every=5),
    agent=(), reference=0.5, reference_label="Markovian")  # its full budget in float32 too


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, "tiny", TINY)
    return TINY


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# -- the paper's statistics -----------------------------------------------------------------

def test_final_performance_is_mean_over_last_five_percent_of_steps():
    steps = np.arange(0, 1001, 10.0)  # 101 evaluations, 0 .. 1000 steps
    values = np.arange(101.0)
    # last 5% of 1000 steps: steps >= 950, i.e. evaluations 95 .. 100, mean 97.5
    assert final_performance({"env_steps": steps, "m": values}, "m") == pytest.approx(97.5)
    # one evaluation only (the last) when the schedule is coarser than 5%
    coarse = {"env_steps": np.array([0.0, 500.0, 1000.0]), "m": np.array([0.0, 0.2, 0.7])}
    assert final_performance(coarse, "m") == pytest.approx(0.7)


def test_final_performance_rejects_bad_fraction():
    with pytest.raises(ValueError, match="fraction"):
        final_performance({"env_steps": np.ones(3), "m": np.ones(3)}, "m", fraction=0.0)


def _fake_results(success: dict[tuple[Arm, int], list[float]],
                  experiment: str = "passive-tmaze") -> ExperimentResults:
    spec = get_experiment(experiment)
    runs = []
    for (arm, T), per_seed in success.items():
        for seed, s in enumerate(per_seed):
            log = {"env_steps": np.array([0.0, 50.0 * T, 100.0 * T]),
                   "eval_success": np.array([0.0, 0.5, s]),
                   "eval_return": np.array([-1.0, 0.0, 2 * s - 1])}
            runs.append(RunResult(f"{arm.key}-{T}-{seed}", arm, T, T, seed, log, {}))
    return ExperimentResults(spec, "full", runs, {})


def test_final_table_mean_and_normal_ci():
    lstm = specs_module.LSTM
    table = final_table(_fake_results({(lstm, 10): [1.0, 0.5, 0.0]}))
    (row,) = table
    assert row["n"] == 3 and row["mean"] == pytest.approx(0.5)
    # sample std of (1, .5, 0) is 0.5: half-width 1.96 * 0.5 / sqrt(3)
    assert row["ci95"] == pytest.approx(1.96 * 0.5 / math.sqrt(3))
    with pytest.raises(ValueError, match="metric"):
        final_table(_fake_results({(lstm, 10): [1.0]}), "loss")


def test_score_is_fraction_of_T_solved():
    lstm, gpt = specs_module.LSTM, specs_module.GPT_1
    res = _fake_results({(lstm, 10): [1.0, 1.0], (lstm, 20): [1.0, 0.0],
                         (gpt, 10): [1.0, 0.9], (gpt, 20): [1.0, 0.95]})
    # LSTM solves T=10 (mean 1) but not T=20 (mean .5); GPT means .95 and .975 both >= .9
    assert score(res) == {lstm.label: 0.5, gpt.label: 1.0}
    with pytest.raises(ValueError, match="threshold"):
        score(res, threshold=1.5)


def test_plot_final_vs_T_draws_means_and_reference():
    lstm, gpt = specs_module.LSTM, specs_module.GPT_1
    res = _fake_results({(lstm, 10): [1.0, 0.0], (lstm, 20): [0.0, 0.0],
                         (gpt, 10): [1.0, 1.0], (gpt, 20): [1.0, 0.5]})
    fig, ax = plt.subplots()
    plot_final_vs_T(ax, res, "eval_success")
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_allclose(lines[lstm.label].get_ydata(), [0.5, 0.0])
    np.testing.assert_allclose(lines[gpt.label].get_ydata(), [1.0, 0.75])
    np.testing.assert_allclose(lines[gpt.label].get_xdata(), [10, 20])
    np.testing.assert_allclose(lines[res.spec.reference_label].get_ydata(), [0.5, 0.5])
    plt.close(fig)


def test_ablation_curves_draw_each_sweep_mean_and_the_bound():
    from memrl_core.plotting import ablation_curves

    config = dataclasses.asdict(get_experiment("passive-long").run(
        "full", specs_module.GPT_1_QK, 100, 0).config())

    def sweep(name: str, success: list[list[float]]) -> ExperimentResults:
        runs = []
        for seed, s in enumerate(success):
            run = _curve(seed, s)
            run.log["q_mean"] = np.array(s) - 0.5
            run.meta["config"] = config
            runs.append(run)
        return ExperimentResults(get_experiment(name), "full", runs, {})

    base = sweep("passive-long", [[0, 1, 1], [0, 0, 1]])
    variant = sweep("passive-long-continued", [[0, 0.5, 0.5], [0, 0.5, 0.5]])
    fig = ablation_curves([base, variant], specs_module.GPT_1_QK, 100)
    success, q = ({ln.get_label(): list(ln.get_ydata()) for ln in ax.get_lines()}
                  for ax in fig.axes)
    assert success == {"passive-long (2 seeds)": [0, 0.5, 1],
                       "passive-long-continued (2 seeds)": [0, 0.5, 0.5]}
    assert q["passive-long (2 seeds)"] == [-0.5, 0.0, 0.5]
    bound = (1 - 0.99**100) / (100 * (1 - 0.99))  # the spec's discount, the agent's default
    assert q["most any policy averages"] == pytest.approx([bound, bound])
    styles = {ln.get_label(): ln.get_linestyle() for ln in fig.axes[0].get_lines()}
    assert styles == {"passive-long (2 seeds)": "-", "passive-long-continued (2 seeds)": "--"}
    with pytest.raises(ValueError, match="passive-long has no runs of LSTM at T = 100"):
        ablation_curves([base, variant], specs_module.LSTM, 100)
    with pytest.raises(ValueError, match="sweeps must hold 2 to 3 results, got 1"):
        ablation_curves([base], specs_module.GPT_1_QK, 100)
    plt.close(fig)


def test_continuation_figure_draws_a_panel_per_continued_T_and_the_continuations_dashed():
    """Seeds 0 and 1 of GPT at T = 100; seed 1 trained on from episode 200 to 400. One panel:
    both seeds solid to 200, seed 1 dashed from 200 on; no continuation, no figure."""
    base = ExperimentResults(get_experiment("passive-long-half"), "full",
                             [_curve(0, [0, 1, 1]), _curve(1, [0, 0.5, 0.5])], {})
    more = ExperimentResults(get_experiment("passive-long-half-continued"), "full",
                             [_curve(1, [0, 0.5, 0.5, 1, 1])], {})
    fig = continuation_figure(base, more)
    (ax,) = [a for a in fig.axes if a.get_visible()]
    lines = {(ln.get_label(), ln.get_linestyle()): list(ln.get_xdata()) for ln in ax.get_lines()}
    assert lines == {("seed 0", "-"): [0, 100, 200], ("seed 1", "-"): [0, 100, 200],
                     ("seed 1, continued", "--"): [200, 300, 400]}
    assert ax.get_title() == "GPT (1 layer, 1 head, QK-norm 3), T = 100"
    assert continuation_figure(base, dataclasses.replace(more, runs=[])) is None
    plt.close(fig)


def test_decoupling_figure_draws_each_maze_at_its_own_T():
    gpt_1, gpt_2 = specs_module.GPT_1, specs_module.GPT_2
    passive = _fake_results({(gpt_1, 25): [1.0, 1.0], (gpt_1, 100): [1.0, 0.5]})
    active = _fake_results({(gpt_2, 10): [1.0, 0.0], (gpt_2, 25): [0.5, 0.5]}, "active-tmaze")
    fig = decoupling_figure(passive, active, gpt_1, gpt_2)
    lines = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) > 0]
    by_x = {tuple(ln.get_xdata()): list(ln.get_ydata()) for ln in lines}
    assert by_x[(25, 100)] == [1.0, 0.75] and by_x[(10, 25)] == [0.5, 0.5]
    with pytest.raises(ValueError, match="no results of LSTM"):
        decoupling_figure(passive, active, specs_module.LSTM, gpt_2)
    plt.close(fig)


# -- specs ----------------------------------------------------------------------------------

def test_seeds_set_for_one_grid_value_replace_the_budgets_seeds_there_only():
    """A budget whose ``per_value`` sets ``seeds`` at T = 30 trains those seeds there and its
    own seeds elsewhere; the setting is not a training field."""
    spec = get_experiment("passive-tmaze")
    b = dataclasses.replace(spec.quick, grid=(10, 30), seeds=(0, 1),
                            per_value=((30, (("seeds", (4,)),)),))
    runs = dataclasses.replace(spec, quick=b).runs("quick")
    assert sorted({(r.T, r.seed) for r in runs}) == [(10, 0), (10, 1), (30, 4)]
    assert len(runs) == 3 * len(spec.arms)
    assert "seeds" not in b.train(30) and b.train(30) == b.train(10)


@pytest.mark.parametrize("budget", ["quick", "full"])
def test_spec_grids(budget):
    for spec in map(get_experiment, TMAZE_EXPERIMENTS):
        b = spec.budget(budget)
        runs = spec.runs(budget)
        assert len(runs) == len(spec.arms) * sum(len(b.seeds_at(v)) for v in b.grid)
        assert len({r.run_id for r in runs}) == len(runs)
        for r in runs:
            c = r.config()
            assert (c.env, c.T, c.model.encoder, c.model.layers, c.seed) == (
                spec.env, r.T, r.arm.encoder, r.arm.layers, r.seed)
            assert c.algo == "ddqn" and "epsilon_end" not in c.agent  # 1/T, paper App. D.1
            if budget == "full" and spec in specs_module.PROTOCOL_STUDY:
                assert c.updates_per_episode > 0 and c.T == 50  # a schedule linear in T
            else:  # the paper's ratio of 0.25 updates per environment step (Sec. 5)
                assert c.updates_per_step == 0.25 and c.updates_per_episode == 0.0


def test_protocol_study_settings_differ_in_the_schedule_batch_and_lr_alone():
    configs = {spec.name: [dataclasses.asdict(r.config()) for r in spec.runs("full")]
               for spec in specs_module.PROTOCOL_STUDY}
    first, *others = configs.values()
    assert len(first) == 3  # GPT (1, 1) at T = 50, seeds 0, 1, 2
    for other in others:
        for a, b in zip(first, other, strict=True):
            schedule = {"updates_per_episode", "agent", "num_episodes", "eval_every"}
            assert {k for k in a if a[k] != b[k]} <= schedule
            assert a["agent"] != b["agent"] or a["updates_per_episode"] != b["updates_per_episode"]
    ids = [r.run_id for spec in specs_module.PROTOCOL_STUDY for r in spec.runs("full")]
    assert len(set(ids)) == 3 * len(specs_module.PROTOCOL_STUDY)
    assert "passive-k2-b32-lr0.0005-T50-gpt-1l1h-s2" in ids


def test_runs_shared_between_experiments_have_one_config():
    seen: dict[str, object] = {}
    for spec in map(get_experiment, TMAZE_EXPERIMENTS):
        for budget in ("quick", "full"):
            for r in spec.runs(budget):
                key = f"{budget}/{r.run_id}"
                assert seen.setdefault(key, r.config()) == r.config()
    # the Active T-Maze's GPT (2, 2) runs are the scaling experiment's too
    active = {r.run_id for r in get_experiment("active-tmaze").runs("full")}
    scaling = {r.run_id for r in get_experiment("active-scaling").runs("full")}
    assert {"active-T10-gpt-2l2h-s0", "active-T20-gpt-2l2h-s2"} <= active & scaling


def test_bad_names_raise():
    with pytest.raises(ValueError, match="experiment must be one of"):
        get_experiment("no-such-maze")
    with pytest.raises(ValueError, match="budget must be one of"):
        get_experiment("passive-tmaze").runs("huge")
    with pytest.raises(ValueError, match="num_episodes"):
        Budget(grid=(10,), seeds=(0,), num_episodes=0, eval_every=5).validate()
    with pytest.raises(ValueError, match="workers"):
        reproduce(["passive-tmaze"], workers=0)
    spec = get_experiment("passive-tmaze")
    with pytest.raises(ValueError, match="arm must be one of"):
        train_live(spec, Arm("gpt", 4, 4), 10)


# -- reproduce ------------------------------------------------------------------------------

def test_reproduce_writes_results_and_skips_finished_runs(tiny, tmp_path):
    logs: list[str] = []
    assert reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
                     work_root=tmp_path / "work", log=logs.append) == []
    folder = tmp_path / "res" / "tiny"
    meta = json.loads((folder / "runs.json").read_text())
    assert meta["budget"] == "quick" and sorted(meta["runs"]) == [
        "passive-T4-lstm-1l-s0", "passive-T4-lstm-1l-s1"]
    for run_id, m in meta["runs"].items():
        rows = _read_csv(folder / f"{run_id}.csv")
        # an evaluation before training and every 5 of the 20 episodes
        assert [float(r["episodes"]) for r in rows] == [0, 5, 10, 15, 20]
        # a Passive T-Maze episode is exactly T steps; 0.25 updates per step = 1 per episode
        assert all(float(r["env_steps"]) == T_TINY * float(r["episodes"]) for r in rows)
        assert all(float(r["updates"]) == float(r["episodes"]) for r in rows)
        assert {r["T"] for r in rows} == {str(T_TINY)} and rows[0]["encoder"] == "lstm"
        assert m["seed"] == int(rows[0]["seed"]) and m["config"]["num_episodes"] == 20
        assert {"torch", "numpy", "gymnasium"} <= set(m["versions"])
        assert m["wall_s"] == pytest.approx(float(rows[-1]["wall_s"]))
        assert m["cpu_s"] > 0
    assert meta["total_cpu_s"] == pytest.approx(sum(m["cpu_s"] for m in meta["runs"].values()))
    mtime = (folder / "passive-T4-lstm-1l-s0.csv").stat().st_mtime_ns
    logs.clear()
    reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
              work_root=tmp_path / "work", log=logs.append)
    assert "2 finished, 0 to train" in logs[0]
    assert (folder / "passive-T4-lstm-1l-s0.csv").stat().st_mtime_ns == mtime
    res = load_results("tiny", "quick", root=tmp_path / "res")
    assert [r.seed for r in res.select(Arm("lstm"), T_TINY)] == [0, 1]
    # shrink the grid to seed 0: the seed-1 run leaves runs.json and the folder
    EXPERIMENTS["tiny"] = dataclasses.replace(
        TINY, quick=dataclasses.replace(TINY.quick, seeds=(0,)))
    reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
              work_root=tmp_path / "work", log=logs.append)
    assert sorted(json.loads((folder / "runs.json").read_text())["runs"]) == [
        "passive-T4-lstm-1l-s0"]
    assert sorted(p.name for p in folder.glob("*.csv")) == ["passive-T4-lstm-1l-s0.csv"]
    # a changed spec meets the finished folder of the old one: an error, nothing reused
    EXPERIMENTS["tiny"] = dataclasses.replace(
        TINY, quick=dataclasses.replace(TINY.quick, seeds=(0,), num_episodes=25))
    with pytest.raises(ValueError, match="passive-T4-lstm-1l-s0 holds a run of a different"):
        reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res2",
                  work_root=tmp_path / "work", log=logs.append)
    assert not (tmp_path / "res2" / "tiny" / "passive-T4-lstm-1l-s0.csv").exists()


def test_reproduce_resumes_a_killed_run(tiny, tmp_path):
    """Kill -9 a run mid-way; ``reproduce`` then finishes it with the log of an unbroken run."""
    (run,) = tiny.runs("full")
    run_dir = tmp_path / "work" / "full" / run.run_id
    code = ("import sys, json; from memrl_core.experiments.runner import train_run; "
            "train_run(json.loads(sys.argv[1]), sys.argv[2])")
    proc = subprocess.Popen([sys.executable, "-c", code,
                             json.dumps(dataclasses.asdict(run.config())), str(run_dir)],
                            env={**os.environ, "OMP_NUM_THREADS": "1"})
    deadline = time.time() + 120
    while time.time() < deadline:  # wait for a few evaluations (each one checkpoints)
        log = run_dir / "log.csv"
        if log.exists() and len(_read_csv(log)) >= 4:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (run_dir / "done").exists(), "the run finished before it could be killed"
    for root in ("res", "res-unbroken"):
        work = tmp_path / ("work" if root == "res" else "work-unbroken")
        assert reproduce(["tiny"], "full", workers=1, results_root=tmp_path / root,
                         work_root=work, log=lambda _: None) == []
    broken = _read_csv(tmp_path / "res" / "tiny" / f"{run.run_id}.csv")
    unbroken = _read_csv(tmp_path / "res-unbroken" / "tiny" / f"{run.run_id}.csv")
    assert len(broken) == 200 // 5 + 1
    for a, b in zip(broken, unbroken, strict=True):
        a.pop("wall_s"), b.pop("wall_s")
        assert a == b


# -- widgets --------------------------------------------------------------------------------

def test_precomputed_switch_links_slider_to_stack():
    images = {str(T): bytes([T]) for T in (10, 20, 50)}
    box = precomputed_switch(images)
    slider, stack = box.children
    assert list(slider.options) == ["10", "20", "50"]
    assert [img.value for img in stack.children] == [bytes([10]), bytes([20]), bytes([50])]
    links = [w for w in _instances.values() if isinstance(w, Link)
             and w.source == (slider, "index") and w.target == (stack, "selected_index")]
    assert len(links) == 1
    with pytest.raises(ValueError, match="at least one"):
        precomputed_switch({})


def test_a_second_driver_on_the_same_results_is_refused(tiny, tmp_path):
    """One ``reproduce`` writes a results folder at a time: while another process holds its
    lock, a second call stops before it reads or trains anything; after, it runs."""
    import subprocess
    import sys

    folder = tmp_path / "res" / "tiny"
    folder.mkdir(parents=True)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, sys, time; f = open(sys.argv[1], 'a'); "
         "fcntl.flock(f, fcntl.LOCK_EX); print('held', flush=True); time.sleep(60)",
         str(folder / ".lock")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunDirError, match="another reproduce is writing"):
            reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
                      work_root=tmp_path / "work", log=lambda s: None)
        assert not (tmp_path / "work").exists() and not (folder / "runs.json").exists()
    finally:
        holder.kill()
        holder.wait()
    assert reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
                     work_root=tmp_path / "work", log=lambda s: None) == []


def test_runs_trained_before_are_saved_before_training_starts(tiny, tmp_path):
    """A run whose folder finished in an earlier call but never reached ``results/`` is
    exported and saved before anything trains: a call killed right after its first line
    keeps it."""
    import dataclasses as dc

    from memrl_core.experiments.runner import train_run

    first = TINY.runs("quick")[0]
    train_run(dc.asdict(first.config()), str(tmp_path / "work" / "quick" / first.run_id))

    def killed(line: str) -> None:
        raise KeyboardInterrupt(line)

    with pytest.raises(KeyboardInterrupt, match="1 finished, 1 to train"):
        reproduce(["tiny"], "quick", workers=1, results_root=tmp_path / "res",
                  work_root=tmp_path / "work", log=killed)
    meta = json.loads((tmp_path / "res" / "tiny" / "runs.json").read_text())
    assert list(meta["runs"]) == [first.run_id]
    assert (tmp_path / "res" / "tiny" / f"{first.run_id}.csv").exists()


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_quick_runs_train_in_float32_and_full_runs_as_the_spec_says(name):
    """The quick budget (CI, the chapters' live runs) leaves ``bf16`` out, whatever the spec;
    the full budget keeps every agent setting of the spec, ``bf16`` included."""
    spec = EXPERIMENTS[name]
    for run in spec.runs("quick"):
        assert run.config().agent == {k: v for k, v in spec.agent if k != "bf16"}
        assert run.config().agent_config().bf16 is False
    for run in spec.runs("full"):
        assert run.config().agent == dict(spec.agent)


def test_a_run_in_float32_differs_from_its_spec_in_bf16_alone():
    """``in_float32`` turns bf16 autocast off in a run and in the run it continues, and
    changes nothing else of either config."""
    from memrl_core.experiments.specs import PASSIVE_LONG_CONTINUED

    run = PASSIVE_LONG_CONTINUED.runs("full")[0]
    fp32 = run.in_float32()
    for a, b in ((run, fp32), (run.source, fp32.source)):
        assert a.config().agent == {"batch_size": 32, "bf16": True, "lr": 1e-3}
        assert b.config().agent == {"batch_size": 32, "lr": 1e-3}
        assert dataclasses.replace(b.config(), agent=a.config().agent) == a.config()
        assert b.run_id == a.run_id


def test_only_trains_the_matching_runs_and_a_dry_run_writes_nothing(tiny, tmp_path):
    """``only`` trains the unfinished runs whose id matches a pattern and leaves the others
    for a later call; a pattern that matches no run is refused before anything is written;
    a dry run lists the runs left, in training order, and writes nothing."""
    kw = {"results_root": tmp_path / "res", "work_root": tmp_path / "work"}
    with pytest.raises(ValueError, match="only: 'passive-T4-gpt-\\*' matches no run"):
        reproduce(["tiny"], "quick", workers=1, only=["passive-T4-gpt-*"], **kw)
    logs: list[str] = []
    assert reproduce(["tiny"], "quick", workers=1, dry_run=True, log=logs.append, **kw) == []
    assert logs[1].split("\n")[1:] == ["  passive-T4-lstm-1l-s0", "  passive-T4-lstm-1l-s1"]
    assert not (tmp_path / "res").exists() and not (tmp_path / "work").exists()
    logs.clear()
    reproduce(["tiny"], "quick", workers=1, only=["*-s1"], log=logs.append, **kw)
    assert "0 finished, 1 to train" in logs[0] and "1 more not matched" in logs[0]
    meta = json.loads((tmp_path / "res" / "tiny" / "runs.json").read_text())
    assert list(meta["runs"]) == ["passive-T4-lstm-1l-s1"]
    assert sorted(p.name for p in (tmp_path / "work" / "quick").iterdir()) == [
        "passive-T4-lstm-1l-s1"]
    logs.clear()
    reproduce(["tiny"], "quick", workers=1, log=logs.append, **kw)
    assert "1 finished, 1 to train" in logs[0]
    meta = json.loads((tmp_path / "res" / "tiny" / "runs.json").read_text())
    assert sorted(meta["runs"]) == ["passive-T4-lstm-1l-s0", "passive-T4-lstm-1l-s1"]


def test_fp32_trains_a_bf16_spec_in_float32_and_either_arithmetic_counts_as_finished(
        tiny, tmp_path, monkeypatch):
    """``float32`` trains the runs of a spec that asks for bf16 with autocast off (their
    records say so); the spec then counts them as finished, with or without ``float32``, and
    reads them as its results; a half-done folder is not resumed in the other arithmetic."""
    short = dataclasses.replace(TINY.full, num_episodes=10)
    monkeypatch.setitem(EXPERIMENTS, "tiny", dataclasses.replace(
        TINY, full=short, agent=(("bf16", True), ("lr", 1e-3))))
    kw = {"results_root": tmp_path / "res", "work_root": tmp_path / "work", "workers": 1}
    logs: list[str] = []
    reproduce(["tiny"], "full", float32=True, log=logs.append, **kw)
    assert "0 finished, 1 to train" in logs[0]
    (run_id, m), = json.loads((tmp_path / "res" / "tiny" / "runs.json").read_text())[
        "runs"].items()
    assert m["config"]["agent"] == {"lr": 1e-3}  # bf16 left out: float32, the default
    assert m["hardware"]["cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    saved = json.loads((tmp_path / "work" / "full" / run_id / "config.json").read_text())
    assert saved["config"]["agent"] == {"lr": 1e-3}
    for float32 in (False, True):
        logs.clear()
        reproduce(["tiny"], "full", float32=float32, dry_run=True, log=logs.append, **kw)
        assert "1 finished, 0 to train" in logs[0]
    assert [r.run_id for r in load_results("tiny", "full", root=tmp_path / "res").runs] == [
        run_id]
    (tmp_path / "work" / "full" / run_id / "done").unlink()  # as if killed mid-way
    with pytest.raises(RunDirError, match="holds this run in the other arithmetic"):
        reproduce(["tiny"], "full", results_root=tmp_path / "res2",
                  work_root=tmp_path / "work", workers=1, log=lambda s: None)


def test_a_shared_run_is_taken_from_the_results_that_hold_it(tiny, tmp_path, monkeypatch):
    """A run that two experiments share, in the results of one and with no run folder left
    (a fresh checkout), is copied into the other's results, not trained again."""
    monkeypatch.setitem(EXPERIMENTS, "tiny-twin", dataclasses.replace(TINY, name="tiny-twin"))
    kw = {"results_root": tmp_path / "res", "log": lambda s: None}
    reproduce(["tiny"], "quick", workers=1, work_root=tmp_path / "work", **kw)
    logs: list[str] = []
    reproduce(["tiny-twin"], "quick", workers=1, work_root=tmp_path / "fresh",
              **{**kw, "log": logs.append})
    assert "2 finished, 0 to train" in logs[0] and not (tmp_path / "fresh").exists()
    one, twin = (json.loads((tmp_path / "res" / n / "runs.json").read_text())["runs"]
                 for n in ("tiny", "tiny-twin"))
    assert twin == one
    for run_id in one:
        assert ((tmp_path / "res" / "tiny-twin" / f"{run_id}.csv").read_bytes()
                == (tmp_path / "res" / "tiny" / f"{run_id}.csv").read_bytes())


def test_reproduce_continues_a_run_after_training_its_source(tiny, tmp_path, monkeypatch):
    """A spec that continues another trains the source run first (it is in no results
    folder yet), then goes on from its last episode: the continued log starts with the
    source's rows, and runs.json names the source."""
    from memrl_core.train import read_log

    more = ExperimentSpec(
        name="tiny-more", title="tiny, continued", sweep="T", env=specs_module.PASSIVE,
        algo="ddqn", arms=TINY.arms, quick=dataclasses.replace(TINY.quick, seeds=(1,),
                                                                 num_episodes=40),
        full=TINY.full, reference=0.5, reference_label="Markovian", label="more",
        continues="tiny")
    monkeypatch.setitem(EXPERIMENTS, "tiny-more", more)
    assert reproduce(["tiny-more"], "quick", workers=1, results_root=tmp_path / "res",
                     work_root=tmp_path / "work", log=lambda s: None) == []
    run_id, source = "passive-more-T4-lstm-1l-s1", "passive-T4-lstm-1l-s1"
    meta = json.loads((tmp_path / "res" / "tiny-more" / "runs.json").read_text())
    assert list(meta["runs"]) == [run_id] and meta["runs"][run_id]["continues"] == source
    rows = _read_csv(tmp_path / "res" / "tiny-more" / f"{run_id}.csv")
    assert [float(r["episodes"]) for r in rows] == [0, 5, 10, 15, 20, 25, 30, 35, 40]
    first = read_log(tmp_path / "work" / "quick" / source)  # 20 episodes, as in tiny
    assert [float(r["eval_return"]) for r in rows[:5]] == [r["eval_return"] for r in first]
    # a run the source's grid lacks is named before anything trains
    EXPERIMENTS["tiny-more"] = dataclasses.replace(
        more, quick=dataclasses.replace(more.quick, seeds=(7,)))
    with pytest.raises(ValueError, match="no run of lstm-1l at 4 with seed 7"):
        reproduce(["tiny-more"], "quick", workers=1, results_root=tmp_path / "res",
                  work_root=tmp_path / "work", log=lambda s: None)


def _curve(seed: int, success: list[float], every: int = 100,
           returns: list[float] | None = None) -> RunResult:
    """A Passive T-Maze run of GPT at T = 100 evaluated every ``every`` episodes; unless
    given, its returns are those of walking to a goal where the success is above 0 (a
    success is a return of 1, the corridor costs nothing) and of never stepping right
    where it is 0."""
    episodes = np.arange(len(success), dtype=float) * every
    log = {"episodes": episodes, "env_steps": 100.0 * episodes,
           "eval_success": np.array(success, dtype=float),
           "eval_return": np.array([v if v > 0 else -1.0 for v in success]
                                   if returns is None else returns, dtype=float)}
    return RunResult(f"gpt-100-{seed}", specs_module.GPT_1_QK, 100, 100, seed, log, {})


def test_milestones_are_the_first_walk_and_the_first_solve():
    from memrl_core.experiments.results import milestones

    m = milestones(_curve(0, [0, 0, 0.3, 0.5, 1.0, 0.9, 1.0],
                          returns=[-1, 0, 0.3, 0.5, 1.0, 0.9, 1.0]))
    assert (m["reaches"], m["walks"], m["solves"], m["episodes"]) == (100, 200, 400, 600)
    # one of 20 episodes a step behind (-1/99 / 20 on the mean): not every one reached J
    late = milestones(_curve(0, [0, 0, 0.5], returns=[-1, -1 / 99 / 20, 0.5]))
    assert late["reaches"] == 200
    m = milestones(_curve(1, [0, 0.45, 0.6, 0.5]))
    assert (m["walks"], m["solves"]) == (100, None)  # 0.6 < 0.95: a lucky guess
    assert milestones(_curve(2, [0, 0, 0]))["walks"] is None
    with pytest.raises(ValueError, match=r"solved must be in \(0.5, 1\]"):
        milestones(_curve(0, [0]), solved=0.5)


def test_solved_spells_are_the_stretches_of_evaluations_at_the_threshold():
    from memrl_core.experiments.results import solved_spells

    # evaluations every 100 episodes: at 0.95 or more at 100-200, 400 and 600-700
    run = _curve(0, [0, 1, 1, 0.5, 1, 0.9, 1, 1])
    assert solved_spells(run) == [(100, 200), (400, 400), (600, 700)]
    assert solved_spells(run, solved=0.9) == [(100, 200), (400, 700)]
    assert solved_spells(_curve(1, [0, 0.5, 0.9])) == []
    with pytest.raises(ValueError, match=r"solved must be in \(0.5, 1\]"):
        solved_spells(run, solved=0.4)


def test_kept_text_counts_the_evaluations_held_after_the_first_solve():
    from memrl_core.experiments.verdicts import kept_text

    lost = _curve(0, [0, 1, 1, 0.5, 1, 0.9, 1, 1])  # from 100 on: 5 of 7 at 0.95+
    kept = _curve(1, [0, 0.5, 1, 1])  # from 200 on: 2 of 2
    never = _curve(2, [0, 0.5])
    text = " ".join(kept_text([never, kept, lost], width=1000).split())
    assert ("seed 0: first at 0.95 or more at episode 100; there at 5 of the 7 "
            "evaluations from then on, in 3 spells, the longest 100-200") in text
    assert "seed 1: first at 0.95 or more at episode 200; there at 2 of the 2" in text
    assert "in 1 spell, the longest 200-300" in text
    assert "seed 2: never at 0.95 or more in its 100 episodes" in text
    assert text.endswith("1 of the 2 runs that reached 0.95 fell below it again.")
    assert "fell below" not in kept_text([never])


def test_describe_gives_the_training_time_of_one_run_and_the_range_of_several():
    from memrl_core.experiments.results import describe

    def run(seed: int, wall_s: float, cpu_s: float) -> RunResult:
        r = _curve(seed, [0, 1])
        r.meta.update(wall_s=wall_s, cpu_s=cpu_s, config={"agent": {"bf16": True}},
                      hardware={"cpu_count": 2, "machine": "x86_64", "torch_threads": 1})
        return r

    spec = get_experiment("passive-long-half")
    one = ExperimentResults(spec, "full", [run(0, 600, 300)], {})
    assert "\n1 run; training wall time 600 s (10.0 min); CPU time 5.0 min\n" in describe(one)
    two = ExperimentResults(spec, "full", [run(0, 600, 300), run(1, 1200, 900)], {})
    assert ("\n2 runs; training wall time per run 600 to 1200 s, total 30.0 min; CPU time "
            "20.0 min\n") in describe(two)


def test_levers_text_counts_per_sweep_the_runs_that_end_solved_and_that_ever_were():
    from memrl_core.experiments.verdicts import levers_text

    def run(seed: int, success: list[float], updates_per_episode: int = 8) -> RunResult:
        r = _curve(seed, success)
        r.log["updates"] = updates_per_episode * r.log["episodes"]
        return r

    # final success: the mean of the last 5% of the evaluations, here the last one
    kept, lost, never = run(0, [0, 1, 1]), run(1, [0, 1, 0.5]), run(2, [0, 0.5, 0.5])
    short = ExperimentResults(get_experiment("passive-long-half"), "full",
                              [kept, lost, never], {})
    longer = ExperimentResults(get_experiment("passive-long-half-continued"), "full",
                               [run(1, [0, 1, 0.5, 1, 1], 32), run(2, [0, 0.5, 0.5, 1, 1])], {})
    gpt = specs_module.GPT_1_QK
    lines = levers_text([short, longer], gpt, 100).splitlines()
    assert all(len(line) <= 76 for line in lines)
    # finals 1, 0.5, 0.5: mean 2/3, sample sd sqrt(1/12), half-width 1.96 sd / sqrt(3) = 1.96/6
    assert lines[1].split() == ["passive-long-half", "200", "1k", "3",
                                "0.67", "±", f"{1.96 / 6:.2f}", "1", "2"]
    # 8 and 32 updates an episode for 400 episodes: 3.2k and 12.8k, in whole thousands
    assert lines[2].split() == ["passive-long-half-continued", "400", "3k-12k", "2",
                                "1.00", "±", "0.00", "2", "2"]
    text = " ".join(lines[3:])
    assert "Of the 4 runs of the table that reached 0.95 at some evaluation, 1 ended" in text
    assert text.endswith("Every run ends at 0.95 or more in passive-long-half-continued.")
    assert "No sweep ends with every run" in levers_text([short], gpt, 100)
    assert levers_text([short], gpt, 200) == (
        "No sweep here trained GPT (1 layer, 1 head, QK-norm 3) at T = 200 yet.")


def test_budget_text_sets_the_episodes_left_beside_the_seeds_that_solved():
    from memrl_core.experiments.verdicts import budget_text

    fast = _curve(0, [0, 0.5, 1, 1, 1, 1, 1])  # walks at 100, solves at 200
    slow = _curve(1, [0, 0, 0.5, 0.5, 1, 1, 1])  # walks at 200, solves at 400
    late = _curve(2, [0, 0, 0, 0, 0, 0.5, 0.5])  # walks at 500 of 600: 100 left
    text = " ".join(budget_text([fast, slow, late]).split())
    assert "first solved the task 100 to 200 episodes after" in text
    assert "Seed 2 first walked it at episode 500 and had 100 episodes left, fewer" in text
    more = _curve(2, [0, 0, 0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1, 1])  # solves at 800
    text = " ".join(budget_text([fast, slow, late], [more]).split())
    assert "Trained on to 1100 episodes, it first solves it at episode 800, 300" in text
    assert "ends at 0.95 or more: what they lacked was episodes" in text
    stuck = _curve(2, [0, 0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5])
    text = " ".join(budget_text([fast, slow, late], [stuck]).split())
    assert "it still does not solve it, and ends at 0.50" in text
    assert "More episodes do not bring every run that fell short to 0.95" in text
    assert "Every run ends" in budget_text([fast, slow])
    text = " ".join(budget_text([slow, late]).split())  # one run solved: 200 after its walk
    assert "The run that ends at 0.95 or more first solved the task 200 episodes after" in text


@pytest.mark.parametrize("env_cls, T", [("PassiveTMaze", 5), ("ActiveTMaze", 5)])
def test_q_bound_is_the_best_mean_return_to_go_of_any_action_sequence(env_cls, T):
    """Played out on the env: over every open-loop action sequence and both goals, the mean
    over the T steps of the discounted return from each step is at most ``q_bound``, and
    the best sequence reaches it (an optimal policy's values are its returns to go)."""
    import itertools

    from memrl_core import envs
    from memrl_core.experiments.results import q_bound

    gamma, env = 0.9, getattr(envs, env_cls)(T=T)
    seeds = {}
    for seed in range(20):
        seeds.setdefault(env.reset(seed=seed)[1]["goal"], seed)
    assert len(seeds) == 2
    best = -np.inf
    for seed in seeds.values():
        for actions in itertools.product(range(4), repeat=T):
            env.reset(seed=seed)
            rewards = [env.step(a)[1] for a in actions]
            to_go = [sum(gamma**i * r for i, r in enumerate(rewards[t:])) for t in range(T)]
            best = max(best, float(np.mean(to_go)))
    assert best == pytest.approx(q_bound(T, gamma), abs=1e-12)


def test_travel_episodes_is_the_mean_lag_of_the_first_steps_value():
    """A tabular chain of T steps whose online values fit their n-step targets at once (the
    last step's reward 1; before it, ``Q(t) = gamma^n Q'(t + n)``, or ``gamma^(T-1-t)`` where
    the reward lies within n steps) and whose target follows them by Polyak averaging: the
    first step's value reaches half its final ``gamma^(T - 1)`` one update after the median
    of a sum of k geometric lags, k the hops of n steps from the first step to within n of
    the end, counted by walking them; the median computed by hand from the binomial tail
    ``P(sum <= m) = P(Binomial(m, tau) >= k)``; their mean, ``travel_episodes`` times the
    updates per episode, lies within 2% of it."""
    import math

    from memrl_core.experiments.results import travel_episodes

    for T, tau, gamma, n in ((20, 0.01, 0.99, 1), (50, 0.02, 0.9, 1), (150, 0.02, 0.99, 3)):
        t = np.arange(T)
        direct = t + n > T - 1  # these read the last reward without bootstrapping
        target, updates = np.zeros(T), 0
        while True:
            updates += 1
            boot = np.append(target, np.zeros(n))[t + n]
            online = np.where(direct, gamma ** (T - 1 - t), gamma ** n * boot)
            if online[0] >= gamma ** (T - 1) / 2:
                break
            target = (1 - tau) * target + tau * online
        k, step = 0, 0
        while step + n <= T - 1:
            step, k = step + n, k + 1
        median = k
        while sum(math.comb(median, i) * tau**i * (1 - tau)**(median - i)
                  for i in range(k)) > 0.5:
            median += 1
        assert updates == median + 1
        assert travel_episodes(T, tau, 8, n) * 8 == pytest.approx(median, rel=0.02)
    assert travel_episodes(10, 0.01, 8, 10) == 0.0  # every step reads the reward itself
    with pytest.raises(ValueError, match="tau in \\(0, 1\\]"):
        travel_episodes(20, 0.0, 8)
    with pytest.raises(ValueError, match="n_step >= 1"):
        travel_episodes(20, 0.01, 8, 0)


def test_overestimate_finds_the_first_mean_q_above_the_bound():
    from memrl_core.experiments.results import overestimate, q_bound
    from memrl_core.experiments.verdicts import overestimate_text

    run = _curve(0, [0, 0.5, 0.5, 0.5])
    run.meta["config"] = dataclasses.asdict(get_experiment("passive-long").run(
        "full", specs_module.GPT_1_QK, 100, 0).config())
    bound = q_bound(100, 0.99)  # the spec's gamma, the agent's default
    run.log.update(q_mean=np.array([np.nan, bound - 0.1, bound + 0.05, bound + 0.2]),
                   eval_return=np.array([-1.0, 0.0, 0.0, -0.5]))
    o = overestimate(run)
    assert (o["episode"], o["return_final"]) == (200, -0.5)
    assert o["q_max"] == pytest.approx(bound + 0.2) and o["bound"] == pytest.approx(0.634, 1e-3)
    assert "1 of 2 runs did" in " ".join(overestimate_text([run, _flat(run)]).split())
    assert overestimate(_flat(run)) is None


def test_peak_is_the_best_stretch_as_long_as_the_final_window():
    """21 evaluations, 100 episodes apart: the last 5% of the steps holds the last two, so
    the stretches are pairs; the best pair is (1.0, 1.0) at episodes 500 and 600, not the
    single 1.0 at 1000 beside a 0.2."""
    from memrl_core.experiments.results import peak
    from memrl_core.experiments.verdicts import collapse_text

    success = [0, 0.5, 0.6, 0.9, 0.9, 1.0, 1.0, 0.6, 0.4, 0.2, 1.0,
               0.2, 0.2, 0.1, 0, 0, 0, 0, 0, 0.1, 0.3]
    run = _curve(0, success)
    run.meta["config"] = dataclasses.asdict(get_experiment("passive-long").run(
        "full", specs_module.GPT_1_QK, 100, 0).config())
    q = np.linspace(-1.0, 1.0, len(success))
    run.log["q_mean"] = q
    p = peak(run)
    assert (p["success"], p["episode"]) == (1.0, 600)
    assert p["final"] == pytest.approx(0.2)
    assert p["q"] == pytest.approx((q[5] + q[6]) / 2) and p["q_final"] == pytest.approx(0.95)
    assert p["bound"] == pytest.approx(0.634, 1e-3)
    text = " ".join(collapse_text([run, _flat(run)], drop=0.5).split())
    assert "2 of 2 runs end at least 0.5 below" in text
    steady = dataclasses.replace(run, log={**run.log, "eval_success": np.full(21, 0.7)})
    assert "0 of 1 runs" in collapse_text([steady])
    # a row per run, the id padded to 36 characters; an id too long for that stands above
    # its cells, and no line is wider than the book's 76 characters
    short = collapse_text([run], drop=0.5).splitlines()
    cells = " 1.00   600  0.20  -0.45   0.95  0.63"  # the mean Q of episodes 500 and 600
    assert short[1] == f"{'gpt-100-0':36s} {cells}"
    long = collapse_text([run, dataclasses.replace(run, run_id="a" * 42)], drop=0.5)
    lines = long.splitlines()
    assert max(map(len, lines)) <= 76
    assert lines[:6] == ["run", "   best    at final Q best  Q end bound",
                         "gpt-100-0", f"  {cells}", "a" * 42, f"  {cells}"]


def test_mean_q_text_finds_where_the_seed_mean_crosses_the_bound():
    from memrl_core.experiments.results import q_bound
    from memrl_core.experiments.verdicts import mean_q_text

    config = dataclasses.asdict(get_experiment("passive-long").run(
        "full", specs_module.GPT_1_QK, 100, 0).config())
    bound = q_bound(100, 0.99)
    runs = [_curve(seed, [0, 0, 0, 0]) for seed in (0, 1)]
    for run, q in zip(runs, ([np.nan, 0, bound + 0.1, bound + 0.3],
                             [np.nan, 0, bound - 0.3, bound + 0.1]), strict=True):
        run.log["q_mean"], run.meta["config"] = np.array(q), config
    # seed means: nan, 0, bound - 0.1 (below: seed 0 alone is above), bound + 0.2
    crossing = ExperimentResults(get_experiment("passive-long"), "full", runs, {})
    flat = ExperimentResults(get_experiment("passive-long-continued"), "full",
                             [_flat(runs[0])], {})
    lines = mean_q_text([crossing, flat], specs_module.GPT_1_QK, 100).splitlines()
    assert lines[1].endswith(f"against the bound {bound:.2f}:")
    assert lines[2] == f"    passive-long (2 seeds): above it from episode 300, at most " \
                       f"{bound + 0.2:.2f}"
    assert lines[3] == "    passive-long-continued (1 seed): never above it, at most -0.20"
    narrow = mean_q_text([crossing, flat], specs_module.GPT_1_QK, 100, width=50).splitlines()
    assert narrow[:2] == lines[:2] and max(map(len, narrow[2:])) <= 50
    assert narrow[2:] == ["    passive-long (2 seeds): above it from episode",
                          f"      300, at most {bound + 0.2:.2f}",
                          "    passive-long-continued (1 seed): never above",
                          "      it, at most -0.20"]
    assert mean_q_text([flat], specs_module.LSTM, 100) == "no runs of LSTM at T = 100"


def test_ablation_report_sets_outcome_collapse_and_drift_of_a_deviation_side_by_side():
    """Three seeds hold success 1.0 from the fourth of 21 evaluations in the base sweep; in
    the variant they lose it after the 13th, while its Q climbs as k / 20 at evaluation k and
    first passes the bound 0.634 of T = 100 at k = 13 (0.65), episode 1300."""
    from memrl_core.experiments.verdicts import ablation_report

    config = dataclasses.asdict(get_experiment("passive-long").run(
        "full", specs_module.GPT_1_QK, 100, 0).config())

    def sweep(name: str, success: list[float], q: np.ndarray) -> ExperimentResults:
        runs = [_curve(seed, success) for seed in (0, 1, 2)]
        for run in runs:
            run.log["eval_return"] = 2 * run.log["eval_success"] - 1
            run.log["q_mean"], run.meta["config"] = q, config
        return ExperimentResults(get_experiment(name), "full", runs, {})

    base = sweep("passive-long", [0] * 3 + [1] * 18, np.full(21, 0.5))
    variant = sweep("passive-long-continued", [0] * 3 + [1] * 10 + [0] * 8,
                    np.arange(21) / 20)
    text = ablation_report(base, variant, specs_module.GPT_1_QK, 100)
    flat = " ".join(text.split())
    assert "T = 100: 1.00 ± 0.00 | 0.00 ± 0.00 (differ)" in flat  # success
    assert "T = 100: 1.00 ± 0.00 | -1.00 ± 0.00 (differ)" in flat  # return
    assert "3 of 3 runs end at least 0.25 below" in flat
    assert "passive-long (3 seeds): never above it, at most 0.50" in flat
    assert "passive-long-continued (3 seeds): above it from episode 1300, at most 1.00" in flat
    assert "mean logged Q" not in ablation_report(base, variant, specs_module.LSTM, 100)


def _flat(run: RunResult) -> RunResult:
    """``run`` with its logged mean Q at -0.2 throughout."""
    log = {**run.log, "q_mean": np.full_like(run.log["q_mean"], -0.2)}
    return dataclasses.replace(run, run_id="flat", log=log)


def test_milestone_table_spans_the_seeds_that_got_there():
    from memrl_core.experiments.verdicts import milestone_table

    runs = [_curve(0, [0, 0.5, 1, 1]), _curve(1, [0, 0, 0.5, 0.5]), _curve(2, [0, 0, 0, 1])]
    res = ExperimentResults(get_experiment("passive-long"), "full", runs, {})
    lines = milestone_table(res).splitlines()
    # reaches J and walks at 100, 200, 300; solves at 200 and 300, seed 1 never
    assert "  T = 100         100-300 (3/3)      100-300 (3/3)      200-300 (2/3)" in lines
    assert "LSTM" not in lines  # no runs of it
    one = ExperimentResults(get_experiment("passive-long"), "full", runs[:1], {})
    assert "  T = 100             100 (1/1)          100 (1/1)          200 (1/1)" in \
        milestone_table(one).splitlines()


def test_the_cost_order_trains_the_deepest_model_at_the_longest_maze_first():
    """``active-long``: GPT (2, 2) at T = 100 is its most expensive run (two attention layers
    over the longest sequences), the one-layer LSTM at T = 20 its cheapest; the grid order
    starts at the smallest T instead."""
    from memrl_core.experiments.runner import training_order

    runs = get_experiment("active-long").runs("full")
    by_cost = training_order(runs, "cost")
    assert {(r.arm, r.T) for r in by_cost[:5]} == {(specs_module.GPT_2_QK, 100)}
    assert {(r.arm, r.T) for r in by_cost[-5:]} == {(specs_module.LSTM, 20)}
    assert training_order(runs)[0].T == 20
    with pytest.raises(ValueError, match=r"order must be one of \('grid', 'cost'\)"):
        training_order(runs, "longest")


def test_seeds_text_names_the_seeds_of_each_grid_value_where_they_differ():
    from memrl_core.experiments.results import seeds_text

    lstm, gpt = specs_module.LSTM, specs_module.GPT_1_QK
    even = _fake_results({(lstm, 20): [1, 1, 1], (gpt, 100): [1, 1, 1]}, "passive-long")
    assert seeds_text(even) == "seeds [0, 1, 2]"
    # seeds 0-2 at T = 20 and 200 (one arm each), 0-1 at T = 100: grouped in grid order
    uneven = _fake_results({(lstm, 20): [1, 1, 1], (gpt, 100): [1, 1], (gpt, 200): [1, 1, 1]},
                           "passive-long")
    assert seeds_text(uneven) == "seeds [0, 1, 2] at T = 20, 200; [0, 1] at T = 100"


def test_arithmetic_names_the_runs_trained_in_float32():
    """Three runs in bf16 and two seeds of one arm and ``T`` in float32 on an AVX2 CPU: the
    text counts both and names the float32 ones, and says that such a CPU emulates bfloat16
    (not so of one with native bfloat16); all in one arithmetic is said in a word."""
    from memrl_core.experiments.results import arithmetic

    def run(seed: int, bf16: bool, cpu: str = "AVX2") -> RunResult:
        meta = {"config": {"agent": {"lr": 1e-3, **({"bf16": True} if bf16 else {})}},
                "hardware": {"cpu_capability": cpu, "native_bf16": cpu != "AVX2"}}
        return dataclasses.replace(_curve(seed, [0, 1]), meta=meta)

    spec = get_experiment("passive-long")
    mixed = ExperimentResults(spec, "full", [run(s, s < 3) for s in range(5)], {})
    assert arithmetic(mixed) == (
        "bfloat16 autocast in the updates of 3 runs, float32 in 2 (GPT (1 layer, 1 head, "
        "QK-norm 3) at T = 100, seeds 3, 4), trained on a CPU with AVX2 kernels, which "
        "emulates bfloat16")
    native = ExperimentResults(spec, "full", [run(0, True), run(1, False, "AVX512")], {})
    assert arithmetic(native).endswith("seed 1), trained on a CPU with AVX512 kernels")
    assert arithmetic(ExperimentResults(spec, "full", [run(0, True)], {})) == \
        "bfloat16 autocast in the updates of every run"
    assert arithmetic(ExperimentResults(spec, "full", [run(0, False)], {})) == \
        "float32 throughout"


@pytest.mark.parametrize("budget", ["quick", "full"])
def test_every_continued_run_is_its_source_with_more_episodes(budget):
    """What ``continue_run`` asks, checked on the committed specs before any run: the config
    of the source but for a larger ``num_episodes``, with epsilon's decay over by the
    source's end."""
    specs = [s for s in EXPERIMENTS.values() if s.continues]
    assert specs
    for spec in specs:
        for run in spec.runs(budget):
            mine, theirs = run.config(), run.source.config()
            assert run.source.experiment == spec.continues and run.source.seed == run.seed
            assert mine.num_episodes > theirs.num_episodes
            assert dataclasses.replace(mine, num_episodes=theirs.num_episodes) == theirs
            assert 0.1 * mine.num_episodes <= theirs.num_episodes  # epsilon_fraction 0.1


@pytest.mark.parametrize(("name", "setting", "value", "T"),
                         [("active-long-lr", "lr", 3e-4, 50), ("active-long-tau", "tau", 1e-3, 50),
                          ("active-long-fast-target", "tau", 1e-2, 100)])
def test_each_ablation_of_active_long_changes_one_agent_setting(name, setting, value, T):
    """Every run of the ablation is the run of ``active-long`` with its arm, T and seed (same
    episodes, updates, evaluations) with one agent setting changed to ``value``."""
    base = {(r.arm, r.T, r.seed): r.config() for r in get_experiment("active-long").runs("full")}
    runs = get_experiment(name).runs("full")
    assert runs and {r.T for r in runs} == {T}
    for run in runs:
        config, theirs = run.config(), base[(run.arm, run.T, run.seed)]
        assert getattr(config.agent_config(), setting) == value
        assert getattr(theirs.agent_config(), setting) != value
        keys = {*config.agent, *theirs.agent}
        assert {k for k in keys if config.agent.get(k) != theirs.agent.get(k)} == {setting}
        assert dataclasses.replace(config, agent=theirs.agent) == theirs


def _gpt_ddqn_parameters(width: int, obs_embed: int, act_embed: int, head: int) -> int:
    """Trained parameters of a DDQN with a 1-layer GPT on Passive T-Maze (2 observation
    features, 4 actions), counted layer by layer from the paper's Fig. 9 and Table 3:
    the two embeddings, the input projection, one block (2 LayerNorms, QKV, output
    projection, the 4x MLP), the final LayerNorm and the Q head of two hidden layers."""
    def linear(n_in: int, n_out: int) -> int:
        return n_in * n_out + n_out

    block = 2 * 2 * width + linear(width, 3 * width) + linear(width, width) \
        + linear(width, 4 * width) + linear(4 * width, width)
    return linear(2, obs_embed) + linear(4, act_embed) \
        + linear(obs_embed + act_embed, width) + block + 2 * width \
        + linear(width, head) + linear(head, head) + linear(head, 4)


def test_the_half_width_ablation_is_passive_long_with_every_width_halved():
    """Every run of ``passive-long-half`` is the GPT run of ``passive-long`` with its T and
    seed, its sequence model, embeddings and Q head half as wide and nothing else changed;
    the networks it builds have the parameters that the widths give (about a quarter)."""
    base = {(r.arm, r.T, r.seed): r for r in get_experiment("passive-long").runs("full")}
    runs = get_experiment("passive-long-half").runs("full")
    assert {r.T for r in runs} == {20, 30, 50, 100, 200} and len(runs) == 25
    assert len({r.run_id for r in runs} & {r.run_id for r in base.values()}) == 0
    for run in runs:
        config, theirs = run.config(), base[(run.arm, run.T, run.seed)].config()
        assert (config.model.hidden_size, config.model.obs_embed, config.model.act_embed) \
            == (64, 32, 32)
        assert config.agent_config().hidden == (128, 128)
        assert theirs.agent_config().hidden == (256, 256)
        assert dataclasses.replace(config, model=theirs.model, agent=theirs.agent) == theirs
    half, full = (sum(p.numel() for p in r.build_agent().params)
                  for r in (runs[0], base[(runs[0].arm, runs[0].T, runs[0].seed)]))
    assert half == _gpt_ddqn_parameters(64, 32, 32, 128)
    assert full == _gpt_ddqn_parameters(128, 64, 64, 256)
    assert 0.24 < half / full < 0.26


def test_the_half_width_learning_rate_ablation_changes_only_the_learning_rate():
    """Every run of ``passive-long-half-lr`` is the run of ``passive-long-half`` with its T and
    seed at the paper's learning rate 3e-4 (Table 4) instead of 1e-3, at T = 100 and 200 only,
    under its own ids."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half").runs("full")}
    runs = get_experiment("passive-long-half-lr").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == [(T, s) for T in (100, 200) for s in range(5)]
    assert len({r.run_id for r in runs} & {r.run_id for r in base.values()}) == 0
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert config.agent_config().lr == 3e-4 and theirs.agent_config().lr == 1e-3
        assert dataclasses.replace(config, agent=theirs.agent) == theirs


def test_the_half_width_continuation_trains_on_every_committed_run_below_095():
    """``passive-long-half-continued`` continues exactly the runs of ``passive-long-half``
    whose committed final success (the mean of the evaluations in the last 5% of the steps,
    read here from the CSVs) is below 0.95, each with its own T and seed."""
    folder = Path(__file__).resolve().parents[1] / "results" / "passive-long-half"
    below = set()
    for run in get_experiment("passive-long-half").runs("full"):
        rows = [(float(r["env_steps"]), float(r["eval_success"]))
                for r in _read_csv(folder / f"{run.run_id}.csv")]
        last = max(steps for steps, _ in rows)
        final = [v for steps, v in rows if steps >= 0.95 * last]
        if sum(final) / len(final) < 0.95:
            below.add(run.run_id)
    runs = get_experiment("passive-long-half-continued").runs("full")
    assert {r.source.run_id for r in runs} == below
    assert all((r.T, r.seed) == (r.source.T, r.source.seed) for r in runs)
    assert {r.config().num_episodes for r in runs} == {4000}


def test_the_half_width_target_ablation_lags_the_papers_episodes_behind():
    """Every run of ``passive-long-half-target`` is the run of ``passive-long-half`` with its
    T (200 only) and seed with the target update rate changed, to the rate whose lag per
    episode, tau times the updates of an episode, is the paper's (Table 4: tau 0.005, 0.25
    updates per step, so 0.005 * 200 / 4 an episode at T = 200)."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half").runs("full")}
    runs = get_experiment("passive-long-half-target").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == [(200, s) for s in range(5)]
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        tau, upe = config.agent_config().tau, config.updates_for_episode(run.T)
        assert tau * upe == pytest.approx(0.005 * 200 / 4, rel=1e-12)
        assert theirs.agent_config().tau == 0.005
        assert dataclasses.replace(config, agent=theirs.agent) == theirs


def test_the_half_width_update_ablation_makes_four_times_the_updates():
    """Every run of ``passive-long-half-updates`` is the run of ``passive-long-half`` with its
    T (200 only) and seed with 32 updates per episode in place of 8, so 64 000 updates in
    its 2000 episodes; the target rate stays the paper's (Table 4: 0.005)."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half").runs("full")}
    runs = get_experiment("passive-long-half-updates").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == [(200, s) for s in range(5)]
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert config.num_episodes * config.updates_for_episode(run.T) == 64_000
        assert config.agent_config().tau == theirs.agent_config().tau == 0.005
        assert dataclasses.replace(config, updates_per_episode=8) == theirs


def test_the_half_width_arithmetic_ablation_is_its_source_in_float32():
    """Every run of ``passive-long-half-fp32`` is the run of ``passive-long-half`` with its
    T (200 only) and seed (0 to 2), bfloat16 autocast off and nothing else changed."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half").runs("full")}
    runs = get_experiment("passive-long-half-fp32").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == [(200, s) for s in range(3)]
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert theirs.agent["bf16"] is True and "bf16" not in config.agent
        assert dataclasses.replace(config, agent={**config.agent, "bf16": True}) == theirs


def test_the_float32_continuation_trains_each_float32_run_on_to_the_papers_episodes():
    """``passive-long-half-fp32-continued`` continues every run of ``passive-long-half-fp32``
    (each ended below 0.95) with its own T and seed, to the paper's 8000 episodes of Passive
    T-Maze (Table 5), and nothing else changes; epsilon, which decays over a tenth of the
    episodes (Table 4), has reached its final 1/T within the source's 2000."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half-fp32").runs("full")}
    runs = get_experiment("passive-long-half-fp32-continued").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == sorted(base)
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert run.source.run_id == base[(run.T, run.seed)].run_id
        assert (config.num_episodes, theirs.num_episodes) == (8000, 2000)
        assert config.agent_config().epsilon_fraction == 0.1
        assert 0.1 * config.num_episodes <= theirs.num_episodes
        assert dataclasses.replace(config, num_episodes=2000) == theirs


def test_the_learning_rate_sweep_is_the_float32_run_at_the_papers_rate_and_episodes():
    """Every run of ``passive-long-half-fp32-lr`` is the run of ``passive-long-half-fp32``
    with its T and seed at the paper's learning rate 3e-4 (Table 4) and 8000 episodes
    (Table 5), epsilon decaying over a tenth of them (Table 4: 800), under its own ids."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half-fp32").runs("full")}
    runs = get_experiment("passive-long-half-fp32-lr").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == sorted(base)
    assert not {r.run_id for r in runs} & {r.run_id for r in base.values()}
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert run.source is None and "bf16" not in config.agent
        agent = config.agent_config()
        assert (agent.lr, theirs.agent_config().lr) == (3e-4, 1e-3)
        assert agent.epsilon_fraction * config.num_episodes == pytest.approx(800)
        assert dataclasses.replace(config, num_episodes=2000, agent=theirs.agent) == theirs


def test_the_n_step_sweep_is_the_half_width_run_with_16_step_targets():
    """Every run of ``passive-long-half-nstep`` is the run of ``passive-long-half`` with its T
    and seed, under its own id, with DDQN's target summing 16 rewards before it bootstraps
    and nothing else changed."""
    base = {(r.T, r.seed): r for r in get_experiment("passive-long-half").runs("full")}
    runs = get_experiment("passive-long-half-nstep").runs("full")
    assert sorted((r.T, r.seed) for r in runs) == sorted(base)
    assert not {r.run_id for r in runs} & {r.run_id for r in base.values()}
    for run in runs:
        config, theirs = run.config(), base[(run.T, run.seed)].config()
        assert (config.agent_config().n_step, theirs.agent_config().n_step) == (16, 1)
        assert dataclasses.replace(config, agent=theirs.agent) == theirs


def test_the_n_step_continuation_is_the_one_step_continuation_with_16_step_targets():
    """``passive-long-half-nstep-continued`` trains every run of ``passive-long-half-nstep``
    at T = 200 on from 2000 to 4000 episodes, and differs from ``passive-long-half-continued``
    at T = 200 (the one-step runs trained on the same way) in its target alone."""
    base = {r.seed: r for r in get_experiment("passive-long-half-nstep").runs("full")
            if r.T == 200}
    one_step = {r.seed: r for r in get_experiment("passive-long-half-continued").runs("full")
                if r.T == 200}
    runs = get_experiment("passive-long-half-nstep-continued").runs("full")
    assert sorted(r.seed for r in runs) == sorted(base) == sorted(one_step) == list(range(5))
    for run in runs:
        config = run.config()
        assert run.T == 200 and run.source.run_id == base[run.seed].run_id
        assert (config.num_episodes, base[run.seed].config().num_episodes) == (4000, 2000)
        theirs = one_step[run.seed].config()
        assert config.agent_config().n_step == 16
        assert dataclasses.replace(config, agent=theirs.agent) == theirs


def test_widths_are_named_only_where_they_differ_from_the_papers_tables():
    """Tables 2 to 4: LSTM embeddings 32 and 16, GPT embeddings 64 and 64, width 128, Q head
    (256, 256). The runs at those sizes say nothing; the half-width runs say theirs."""
    from memrl_core.experiments.results import widths

    for name in ("passive-long", "active-long"):
        assert {widths(r.config()) for r in get_experiment(name).runs("full")} == {""}
    assert {widths(r.config()) for r in get_experiment("passive-long-half").runs("full")} == {
        "widths: sequence model 64, observation and action embeddings 32 and 32, Q head "
        "(128, 128) (the paper's: 128, 64 and 64, (256, 256))"}
