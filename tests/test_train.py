"""The trainer: learning on the T-Mazes, the run folder, resume after kill -9, NaN stop."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from memrl_core.agents import DDQN, NonFiniteError
from memrl_core.train import LOG_COLUMNS, TrainConfig, read_log, train

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[1]


def small(**kw):
    base = dict(env="memrl/PassiveTMaze-v0", T=6, num_episodes=48, eval_every=16,
                eval_episodes=4, device="cpu", threads=1)
    return TrainConfig(**{**base, **kw})


def test_run_folder_contents(tmp_path):
    cfg = small(encoder="gpt")
    result = train(cfg, tmp_path, progress=False)
    meta = json.loads((tmp_path / "config.json").read_text())
    assert meta["config"]["encoder"] == "gpt" and meta["seed"] == 0 and meta["device"] == "cpu"
    assert set(meta["versions"]) >= {"python", "torch", "numpy", "gymnasium"}
    assert meta["agent_config"]["gamma"] == 0.99 and meta["agent_config"]["batch_size"] == 64
    assert (tmp_path / "done").exists() and (tmp_path / "checkpoint.pt").exists()
    log = read_log(tmp_path)
    assert list(log[0])[: len(LOG_COLUMNS)] == list(LOG_COLUMNS)
    assert [r["episodes"] for r in log] == [0, 16, 32, 48]
    assert [r["env_steps"] for r in log] == [0, 96, 192, 288]  # T = 6 steps an episode
    assert [r["updates"] for r in log] == [0, 24, 48, 72]  # 0.25 updates per env step
    # a T-Maze return lies in [-1, 1] and success is a fraction of 4 episodes
    assert all(-1 <= r["eval_return"] <= 1 and r["eval_success"] * 4 % 1 == 0 for r in log)
    assert _strip_wall(result.log) == _strip_wall(log)
    # calling again on a finished run returns at once, leaving the folder untouched
    mtime = (tmp_path / "log.csv").stat().st_mtime_ns
    assert _strip_wall(train(cfg, tmp_path, progress=False).log) == _strip_wall(log)
    assert (tmp_path / "log.csv").stat().st_mtime_ns == mtime
    with pytest.raises(ValueError, match="different config"):
        train(small(encoder="lstm", seed=1), _copy_meta(tmp_path), progress=False)
    with pytest.raises(ValueError, match="different config"):  # finished, but not this run
        train(small(encoder="lstm", seed=1), tmp_path, progress=False)


def _copy_meta(src: Path) -> Path:
    dst = src.parent / "other"
    dst.mkdir()
    (dst / "config.json").write_text((src / "config.json").read_text())
    return dst


def _cli_args(run_dir: Path) -> list[str]:
    return [sys.executable, "-m", "memrl_core", "train", "--run-dir", str(run_dir),
            "--T", "6", "--encoder", "gpt", "--num-episodes", "80", "--eval-every", "16",
            "--eval-episodes", "4", "--device", "cpu", "--threads", "1", "--no-progress"]


def _strip_wall(log):
    """Rows without wall_s, NaN written as a string so that equal logs compare equal."""
    return [{k: repr(v) for k, v in row.items() if k != "wall_s"} for row in log]


def test_kill_9_resume_gives_the_same_log(tmp_path):
    """SIGKILL a CLI run shortly after each of its first checkpoints, resume it each time, and
    compare with an uninterrupted run (wall_s aside)."""
    ref = tmp_path / "ref"
    subprocess.run(_cli_args(ref), check=True, cwd=ROOT, capture_output=True)
    ref_log = _strip_wall(read_log(ref))
    run = tmp_path / "killed"
    ckpt = run / "checkpoint.pt"
    kills = 0
    for delay in (0.0, 0.05, 0.1):
        t0 = ckpt.stat().st_mtime_ns if ckpt.exists() else 0
        proc = subprocess.Popen(_cli_args(run), cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        while proc.poll() is None and (not ckpt.exists() or ckpt.stat().st_mtime_ns == t0):
            time.sleep(0.01)  # wait for this process's first new checkpoint
        time.sleep(delay)
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            kills += 1
        proc.wait()
        # ``done`` is written last: wherever the kill landed, it never marks an unfinished log
        assert not (run / "done").exists() or _strip_wall(read_log(run)) == ref_log
    assert kills >= 2
    subprocess.run(_cli_args(run), check=True, cwd=ROOT, capture_output=True)
    assert (run / "done").exists()
    log = read_log(run)
    assert len(log) == 6 and _strip_wall(log) == ref_log


def test_nan_stops_run_and_keeps_last_good_checkpoint(tmp_path, monkeypatch):
    calls = {"n": 0}
    original = DDQN.loss

    def loss(self, batch):
        calls["n"] += 1
        value, q = original(self, batch)
        return (value * float("nan"), q) if calls["n"] > 30 else (value, q)

    monkeypatch.setattr(DDQN, "loss", loss)
    with pytest.raises(NonFiniteError, match="last good state"):
        train(small(), tmp_path, progress=False)
    assert not (tmp_path / "done").exists()
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    episodes, _, updates = state["counters"][:3]
    assert (episodes, updates) == (16, 24)  # the evaluation before the bad update
    for p in state["agent"]["model"].values():
        assert torch.isfinite(p.float()).all()
    assert [r["episodes"] for r in read_log(tmp_path)] == [0, 16]


@pytest.mark.parametrize("bad, match", [
    (dict(env="memrl/NoSuchMaze-v0"), "env: unknown environment"),
    (dict(encoder="rnn"), "encoder must be one of"),
    (dict(num_episodes=-5), r"num_episodes must be an integer in \[0, 1000000000\]"),
    (dict(T=1), "T must be an integer >= 2"),
    (dict(algo="td3"), "TD3 needs a bounded Box"),
    (dict(agent={"lr": -1.0}), "lr must be > 0"),
    (dict(agent={"epsilon": 0.1}), "unknown ddqn hyperparameter"),
    (dict(updates_per_episode=-1.0), r"updates_per_episode must be a finite number in \[0, "),
])
def test_bad_config_fails_before_any_work(tmp_path, bad, match):
    with pytest.raises(ValueError, match=match):
        train(small(**bad), tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
@pytest.mark.parametrize("encoder", ["lstm", "gpt"])
def test_passive_tmaze_T6_reaches_return_1(tmp_path, encoder):
    """Passive T-Maze at T = 6: the optimal return is 1 (Example 1); the best memoryless
    policy gets 0.5 in expectation."""
    cfg = small(encoder=encoder, num_episodes=320, eval_every=80, eval_episodes=10)
    log = train(cfg, tmp_path, progress=False).log
    assert log[-1]["eval_return"] == pytest.approx(1.0) and log[-1]["eval_success"] == 1.0


@pytest.mark.slow
def test_bf16_autocast_learns_the_same(tmp_path):
    """Mixed precision must not change what is learned: GPT with bf16 autocast also solves
    Passive T-Maze T = 6 within the same budget as the fp32 test above."""
    cfg = small(encoder="gpt", num_episodes=320, eval_every=80, eval_episodes=10,
                agent={"bf16": True})
    log = train(cfg, tmp_path, progress=False).log
    assert log[-1]["eval_return"] == pytest.approx(1.0) and log[-1]["eval_success"] == 1.0


@pytest.mark.slow
def test_active_tmaze_T4_gpt_reaches_return_1(tmp_path):
    """Active T-Maze at T = 4 (Example 2): step left to the oracle first, then right, then
    towards the goal; return 1, against 0.5 for the best memoryless policy. GPT (2, 2), the
    paper's choice for the Active T-Maze."""
    cfg = small(env="memrl/ActiveTMaze-v0", T=4, encoder="gpt", layers=2, heads=2,
                num_episodes=300, eval_every=50, eval_episodes=10)
    log = train(cfg, tmp_path, progress=False).log
    assert log[-1]["eval_return"] == pytest.approx(1.0) and log[-1]["eval_success"] == 1.0


def test_target_return_stops_early(tmp_path):
    """Every T-Maze return is >= -1 (Example 1), so target_return = -1 stops at the first
    evaluation, before any episode is collected."""
    log = train(small(target_return=-1.0), tmp_path, progress=False).log
    assert len(log) == 1 and log[0]["episodes"] == 0 and (tmp_path / "done").exists()


def test_updates_per_episode_ignores_the_episode_length(tmp_path):
    """``updates_per_episode = 3``: 16 episodes buy 48 updates at T = 6 and at T = 12 alike
    (``updates_per_step = 0.25`` would buy 24 and 48)."""
    for T in (6, 12):
        log = train(small(T=T, num_episodes=32, updates_per_episode=3), tmp_path / f"T{T}",
                    progress=False).log
        assert [r["updates"] for r in log] == [0, 48, 96]
        assert [r["env_steps"] for r in log] == [0, 16 * T, 32 * T]


def test_a_config_saved_before_a_field_existed_still_matches(tmp_path):
    """A run folder written before ``updates_per_episode`` existed (its config.json lacks
    the key) is the same run as a config that leaves the field at its default, and another run
    than one that sets it."""
    from memrl_core.train import same_config

    saved = json.loads(json.dumps(dataclasses.asdict(small())))
    del saved["updates_per_episode"]
    assert same_config(saved, small())
    assert not same_config(saved, small(updates_per_episode=2))
    assert not same_config({**saved, "no_such_field": 1}, small())
    assert not same_config({**saved, "T": 7}, small())
