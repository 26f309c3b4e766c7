"""The command line: every option in --help, clear errors before any work, a tiny run."""

import dataclasses

import pytest

from memrl_core.__main__ import COMMANDS, main
from memrl_core.agents import ALGOS
from memrl_core.models import ModelConfig
from memrl_core.train import TrainConfig, read_log


def test_help_lists_every_option(capsys):
    with pytest.raises(SystemExit) as e:
        main(["train", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for f in (*dataclasses.fields(TrainConfig), *dataclasses.fields(ModelConfig)):
        if f.name != "model":  # the model's own options stand for it
            assert f"--{f.name.replace('_', '-')}" in out
    assert "--model" not in out
    for _, cfg_cls in ALGOS.values():
        for f in dataclasses.fields(cfg_cls):
            assert f"    {f.name} " in out
    assert "train" in COMMANDS


@pytest.mark.parametrize("argv, message", [
    (["--env", "memrl/NoSuchMaze-v0"], "unknown environment id 'memrl/NoSuchMaze-v0'"),
    (["--encoder", "rnn"], "encoder must be one of ('lstm', 'gpt'), got 'rnn'"),
    (["--num-episodes", "-3"], "num_episodes must be an integer in [0, 1000000000], got "
                               "num_episodes=-3"),
    (["--algo", "ppo"], "--algo must be one of"),
    (["--agent", "gamma=2"], "gamma must be in [0, 1], got 2.0"),
    (["--agent", "nope=1"], "unknown hyperparameter 'nope'"),
])
def test_bad_options_fail_before_any_work(tmp_path, capsys, argv, message):
    run_dir = tmp_path / "run"
    with pytest.raises(SystemExit) as e:
        main(["train", "--run-dir", str(run_dir), "--T", "6", *argv])
    assert e.value.code == 2
    assert message in capsys.readouterr().err
    assert not run_dir.exists()


def test_train_command_writes_a_run(tmp_path, capsys):
    run_dir = tmp_path / "run"
    code = main(["train", "--run-dir", str(run_dir), "--env", "memrl/PassiveTMaze-v0",
                 "--T", "5", "--encoder", "gpt", "--seed", "3", "--num-episodes", "16",
                 "--eval-every", "8", "--eval-episodes", "2", "--agent", "hidden=32,32",
                 "--agent", "lr=1e-3", "--no-progress", "--device", "cpu"])
    assert code == 0
    log = read_log(run_dir)
    assert [r["episodes"] for r in log] == [0, 8, 16]
    assert [r["env_steps"] for r in log] == [0, 40, 80]
    assert "episodes 16" in capsys.readouterr().out
    assert (run_dir / "done").exists()


def test_check_command_reports_every_lab_requirement(capsys):
    """``check`` prints one line per requirement of :data:`SETUP_CHECKS` and exits 0 when all
    of them work (they do in the locked environment that runs these tests), 1 when one fails."""
    from memrl_core.exercises import SETUP_CHECKS

    assert main(["check"]) == 0
    rows = [line for line in capsys.readouterr().out.strip().splitlines()
            if not line.startswith(" ")]  # a long row wraps onto indented lines
    assert len(rows) == len(SETUP_CHECKS) and all(row.startswith("ok ") for row in rows)


def test_native_bf16_is_what_the_cpu_flags_say():
    """``cpu_has_native_bf16`` agrees with the kernel's list of the CPU's features: AMX tiles
    or AVX-512-BF16."""
    from pathlib import Path

    from memrl_core.agents.common import cpu_has_native_bf16

    cpuinfo = Path("/proc/cpuinfo")
    if not cpuinfo.exists():
        pytest.skip("no /proc/cpuinfo on this system")
    flags = next(line for line in cpuinfo.read_text().splitlines()
                 if line.startswith("flags")).split()
    assert cpu_has_native_bf16() == ("amx_tile" in flags or "avx512_bf16" in flags)


@pytest.mark.parametrize("native, bf16, noted", [
    (False, "true", True), (False, "false", False), (True, "true", False)])
def test_train_notes_emulated_bf16(tmp_path, capsys, monkeypatch, native, bf16, noted):
    """``train`` says in one line when the run asks for bf16 on a CPU that emulates it."""
    import torch

    import memrl_core.agents.common as common

    monkeypatch.setattr(common, "cpu_has_native_bf16", lambda: native)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert main(["train", "--run-dir", str(tmp_path / "run"), "--T", "4", "--num-episodes",
                 "2", "--eval-every", "1", "--no-progress", "--agent", f"bf16={bf16}"]) == 0
    assert ("bf16 autocast, which this CPU" in capsys.readouterr().err) == noted


def test_reproduce_notes_emulated_bf16_for_local_runs(tmp_path, capsys, monkeypatch):
    """``reproduce`` says it, in its log, when runs it is about to train on the local
    executor use bf16 (the full budgets; quick runs train in float32), and not with
    ``--fp32``; a dry run trains nothing."""
    import torch

    import memrl_core.agents.common as common
    from memrl_core.experiments import EXPERIMENTS, specs

    tiny = specs.ExperimentSpec(
        name="tiny-bf16", title="tiny", sweep="T", env=specs.PASSIVE, algo="ddqn",
        arms=(specs.LSTM,), quick=specs.Budget(grid=(4,), seeds=(0,), eval_every=5,
                                               num_episodes=10),
        full=specs.Budget(grid=(4,), seeds=(0,), eval_every=5, num_episodes=10),
        reference=0.5, reference_label="Markovian")  # the default agent: bf16
    monkeypatch.setitem(EXPERIMENTS, tiny.name, tiny)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    argv = ["reproduce", tiny.name, "--dry-run", "--work-root", str(tmp_path)]
    for budget, native, fp32, noted in (("full", False, [], True), ("quick", False, [], False),
                                        ("full", True, [], False),
                                        ("full", False, ["--fp32"], False)):
        monkeypatch.setattr(common, "cpu_has_native_bf16", lambda native=native: native)
        assert main([*argv, "--budget", budget, *fp32]) == 0
        out = capsys.readouterr().out
        assert ("bf16 autocast, which this CPU" in out) == noted
        assert ("--fp32 trains them in float32" in out) == noted
