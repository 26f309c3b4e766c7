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
from memrl_core.train import (
    CPU_FILE,
    LOG_COLUMNS,
    RunDirError,
    TrainConfig,
    _Run,
    atomic_write,
    read_cpu_s,
    read_log,
    train,
)

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[1]


def small(**kw):
    base = dict(env="memrl/PassiveTMaze-v0", T=6, num_episodes=48, eval_every=16,
                eval_episodes=4, device="cpu", threads=1)
    return TrainConfig.from_json({**base, **kw})  # model options at the top level, too


def test_run_folder_contents(tmp_path):
    cfg = small(encoder="gpt")
    result = train(cfg, tmp_path, progress=False)
    meta = json.loads((tmp_path / "config.json").read_text())
    assert meta["config"]["model"]["encoder"] == "gpt"
    assert meta["seed"] == 0 and meta["device"] == "cpu"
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


NARROW = {"hidden_size": 64}, {"hidden": [64, 64]}  # GPT width and Q head below the paper's


@pytest.mark.slow
@pytest.mark.parametrize(("encoder", "model", "agent"),
                         [("lstm", {}, {}), ("gpt", {}, {}),
                          ("gpt", NARROW[0], NARROW[1]),
                          ("gpt", NARROW[0], {**NARROW[1], "bf16": True})],
                         ids=["lstm", "gpt", "gpt-narrow", "gpt-narrow-bf16"])
def test_passive_tmaze_T6_reaches_return_1(tmp_path, encoder, model, agent):
    """Passive T-Maze at T = 6: the optimal return is 1 (Example 1); the best memoryless
    policy gets 0.5 in expectation. Within 320 episodes; the run stops at its first
    evaluation of return 1 on all 10 greedy episodes. Mixed precision must not change what
    is learned: GPT with bf16 autocast solves within the same budget as in float32. That
    pair trains a narrower GPT (width 64, Q head (64, 64)): on a CPU that emulates bfloat16,
    the paper's sizes take minutes."""
    cfg = small(encoder=encoder, num_episodes=320, eval_every=40, eval_episodes=10,
                agent=agent, target_return=1.0, **model)
    log = train(cfg, tmp_path, progress=False).log
    assert log[-1]["eval_return"] == pytest.approx(1.0) and log[-1]["eval_success"] == 1.0


@pytest.mark.slow
def test_active_tmaze_T4_gpt_reaches_return_1(tmp_path):
    """Active T-Maze at T = 4 (Example 2): step left to the oracle first, then right, then
    towards the goal; return 1, against 0.5 for the best memoryless policy. GPT (2, 2), the
    paper's choice for the Active T-Maze. Within 300 episodes, stopping at the first
    evaluation of return 1."""
    cfg = small(env="memrl/ActiveTMaze-v0", T=4, encoder="gpt", layers=2, heads=2,
                num_episodes=300, eval_every=50, eval_episodes=10, target_return=1.0)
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


def test_the_same_run_in_float32_is_the_same_run_but_not_the_same_config():
    """A run saved with ``bf16`` autocast on is the same run as its config in float32 (the
    key left out, or set false) but not the same config; any other change of the agent's
    settings is another run."""
    from memrl_core.train import same_config, same_run

    saved = json.loads(json.dumps(dataclasses.asdict(small(agent={"bf16": True, "lr": 1e-3}))))
    for fp32 in ({"lr": 1e-3}, {"bf16": False, "lr": 1e-3}):
        assert same_run(saved, small(agent=fp32)) and not same_config(saved, small(agent=fp32))
    assert same_run(saved, small(agent={"bf16": True, "lr": 1e-3}))
    assert not same_run(saved, small(agent={"lr": 3e-4}))
    assert not same_run(saved, small(agent={"bf16": True, "lr": 1e-3}, seed=1))
    assert not same_run({**saved, "no_such_field": 1}, small(agent={"lr": 1e-3}))


def test_a_config_saved_with_the_model_options_at_the_top_level_still_matches():
    """Configs stored before the model's options moved under ``model`` (the committed results
    hold such) read as the same config; a model option changed there is another config, and
    an unknown model option is refused by name."""
    from memrl_core.models import ModelConfig
    from memrl_core.train import same_config

    nested = json.loads(json.dumps(dataclasses.asdict(small(encoder="gpt", layers=2))))
    flat = {**{k: v for k, v in nested.items() if k != "model"}, **nested["model"]}
    assert "model" not in flat and flat["layers"] == 2
    assert same_config(flat, small(encoder="gpt", layers=2))
    assert TrainConfig.from_json(flat).model == ModelConfig(encoder="gpt", layers=2)
    assert not same_config({**flat, "heads": 2}, small(encoder="gpt", layers=2))
    with pytest.raises(ValueError, match="model.depth"):
        TrainConfig.from_json({**nested, "model": {**nested["model"], "depth": 3}})


# -- the run folder: never resumed as another run, never torn -------------------------------

def _unfinished(run_dir: Path, **kw) -> TrainConfig:
    """A run trained to its end, then marked unfinished again (``done`` removed): the next
    ``train`` resumes it from its checkpoint."""
    cfg = small(num_episodes=16, **kw)
    train(cfg, run_dir, progress=False)
    (run_dir / "done").unlink()
    return cfg


def test_a_checkpoint_is_not_resumed_as_another_seed_without_config_json(tmp_path):
    """With config.json gone, the checkpoint's own config still tells which run it is."""
    _unfinished(tmp_path)
    (tmp_path / "config.json").unlink()
    with pytest.raises(RunDirError, match="checkpoint.pt holds a run of a different config"):
        train(small(num_episodes=16, seed=7), tmp_path, progress=False)
    assert not (tmp_path / "config.json").exists() and not (tmp_path / "done").exists()


def test_a_second_process_on_the_run_folder_gets_a_clear_error(tmp_path):
    """Another process holds the folder's OS lock: train refuses at once, naming the folder."""
    tmp_path.joinpath("run").mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, sys, time; f = open(sys.argv[1], 'a'); "
         "fcntl.flock(f, fcntl.LOCK_EX); print('locked', flush=True); time.sleep(60)",
         str(tmp_path / "run" / ".lock")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        t0 = time.perf_counter()
        with pytest.raises(RunDirError, match="is in use by another process"):
            train(small(num_episodes=16), tmp_path / "run", progress=False)
        assert time.perf_counter() - t0 < 10  # refused, not waited for
    finally:
        holder.kill()
        holder.wait()
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [".lock"]


def test_atomic_write_uses_unique_temporary_names_and_fsync(tmp_path, monkeypatch):
    synced: list[int] = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    temps: list[Path] = []

    def write(p: Path) -> None:
        temps.append(p)
        p.write_text("x")

    atomic_write(tmp_path / "f.txt", write)
    atomic_write(tmp_path / "f.txt", write)
    assert len(set(temps)) == 2 and all(str(os.getpid()) in p.name for p in temps)
    assert len(synced) == 4  # the file and then its folder, each time
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_checkpoints_and_logs_are_flushed_to_disk(tmp_path, monkeypatch):
    """Each checkpoint, log and config.json is fsync'ed before its rename (a power loss)."""
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    train(small(num_episodes=16), tmp_path, progress=False)
    # config.json, then the first checkpoint and log, then the second ones: file + folder each
    assert len(synced) >= 2 * 5


def test_the_cpu_seconds_of_a_killed_call_are_kept_with_its_checkpoint(tmp_path, monkeypatch):
    """A call killed after its second checkpoint leaves the CPU count of that checkpoint in
    cpu_s.json: more than 0, at most the CPU this process spent in the call; the resumed call
    adds to it, and the count ends at the checkpoint's."""
    cfg = small(num_episodes=48)  # checkpoints at episodes 0, 16, 32, 48
    real_checkpoint, made = _Run.checkpoint, []

    def killed_after_two(self):
        if len(made) == 2:
            raise KeyboardInterrupt
        real_checkpoint(self)
        made.append(self.episodes)

    monkeypatch.setattr(_Run, "checkpoint", killed_after_two)
    c0 = time.process_time()
    with pytest.raises(KeyboardInterrupt):
        train(cfg, tmp_path, progress=False)
    spent = time.process_time() - c0
    monkeypatch.undo()
    assert made == [0, 16] and not (tmp_path / "done").exists()
    killed = read_cpu_s(tmp_path)
    assert 0 < killed <= spent
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=False)["cpu_s"] == killed
    train(cfg, tmp_path, progress=False)
    total = read_cpu_s(tmp_path)
    assert total > killed
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=False)["cpu_s"] == total


def test_a_torn_write_of_cpu_s_json_leaves_the_old_file(tmp_path, monkeypatch):
    cfg = small(num_episodes=48)
    real_write_text, writes = Path.write_text, []

    def torn(self: Path, text: str, *args, **kwargs):  # a kill half-way through the 2nd
        writes.append(text)
        if len(writes) == 3:  # config.json, then cpu_s.json at episodes 0 and 16
            real_write_text(self, text[: len(text) // 2], *args, **kwargs)
            raise KeyboardInterrupt
        return real_write_text(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", torn)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, tmp_path, progress=False)
    monkeypatch.undo()
    assert json.loads((tmp_path / CPU_FILE).read_text()) == json.loads(writes[1])
    assert not list(tmp_path.glob("*.tmp"))


def test_a_damaged_cpu_s_json_is_named(tmp_path):
    train(small(num_episodes=16), tmp_path, progress=False)
    (tmp_path / CPU_FILE).write_text('{"cpu_s": 1.0')
    with pytest.raises(RunDirError, match=f"{tmp_path / CPU_FILE} is damaged"):
        read_cpu_s(tmp_path)


def test_a_checkpoint_saved_on_cuda_resumes_on_a_cpu_only_machine(tmp_path, monkeypatch):
    """Constructed, not run on a GPU: the checkpoint is re-saved with every tensor tagged
    ``cuda:0`` (what ``torch.save`` writes for CUDA tensors; this machine has no CUDA, so
    loading it without ``map_location`` fails) and the run then resumes to the log of an
    unbroken one. It checks the loading, not a CUDA run's numbers."""
    if torch.cuda.is_available():
        pytest.skip("the machine has CUDA: the tagged checkpoint would load anyway")
    ref = train(small(num_episodes=32), tmp_path / "ref", progress=False).log
    run = tmp_path / "run"
    cfg = small(num_episodes=32)
    with monkeypatch.context() as m:  # stop after the checkpoint of episode 16
        calls = {"n": 0}
        real_checkpoint = _Run.checkpoint

        def checkpoint_then_stop(self):
            real_checkpoint(self)
            calls["n"] += 1
            if calls["n"] == 2:
                raise KeyboardInterrupt

        m.setattr(_Run, "checkpoint", checkpoint_then_stop)
        with pytest.raises(KeyboardInterrupt):
            train(cfg, run, progress=False)
    state = torch.load(run / "checkpoint.pt", weights_only=False)
    with monkeypatch.context() as m:
        m.setattr(torch.serialization, "location_tag", lambda storage: "cuda:0")
        torch.save(state, run / "checkpoint.pt")
    with pytest.raises(RuntimeError, match="CUDA"):
        torch.load(run / "checkpoint.pt", weights_only=False)
    assert _strip_wall(train(cfg, run, progress=False).log) == _strip_wall(ref)


_REPRODUCE_FOR_EVER = """
import sys
from pathlib import Path
from memrl_core.experiments import EXPERIMENTS, reproduce, specs
tiny = specs.ExperimentSpec(
    name="tiny", title="tiny", sweep="T", env=specs.PASSIVE, algo="ddqn",
    arms=(specs.Arm("lstm"),),
    quick=specs.Budget(grid=(4,), seeds=(0, 1), num_episodes=10**8, eval_every=5),
    full=specs.Budget(grid=(4,), seeds=(0,), num_episodes=10, eval_every=5),
    reference=0.5, reference_label="Markovian")
EXPERIMENTS["tiny"] = tiny
root = Path(sys.argv[1])
reproduce(["tiny"], "quick", workers=2, results_root=root / "res", work_root=root / "work")
"""


def _children(pid: int) -> list[int]:
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, does not count)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killing_reproduce_ends_its_pool_workers(tmp_path):
    """``kill -9`` a real ``reproduce`` with 2 workers training two endless runs: both workers
    end within seconds instead of training on as orphans."""
    proc = subprocess.Popen([sys.executable, "-c", _REPRODUCE_FOR_EVER, str(tmp_path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "OMP_NUM_THREADS": "1"})
    workers: list[int] = []
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(list(tmp_path.glob("work/quick/*/log.csv"))) < 2:
            assert proc.poll() is None, "reproduce ended on its own"
            time.sleep(0.1)
        workers = [c for c in _children(proc.pid)
                   if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()]
        assert len(workers) == 2, "both runs should be training"
    finally:
        proc.kill()
        proc.wait()
    deadline = time.time() + 15
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    left = [w for w in workers if _alive(w)]
    for w in left:  # do not leave them running if the test fails
        os.kill(w, signal.SIGKILL)
    assert not left, f"pool workers {left} outlived reproduce"


def _constant_epsilon(**kw):
    """A small LSTM run whose epsilon is 0.2 throughout: continuing it to a larger budget
    then changes nothing that the first episodes saw."""
    return small(encoder="lstm", agent={"epsilon_start": 0.2, "epsilon_end": 0.2}, **kw)


def test_a_continued_run_is_the_run_trained_to_the_larger_budget(tmp_path):
    """Continuing a finished 32-episode run to 64 episodes gives, row for row, the log of a
    64-episode run trained in one go (each round re-seeds from the seed and its index, and
    the checkpoint holds every other state)."""
    from memrl_core.train import continue_run

    train(_constant_epsilon(num_episodes=32), tmp_path / "source", progress=False)
    continue_run(tmp_path / "source", _constant_epsilon(num_episodes=64), tmp_path / "more")
    assert not (tmp_path / "more" / "done").exists()
    meta = json.loads((tmp_path / "more" / "config.json").read_text())
    assert meta["continues"] == "source" and meta["config"]["num_episodes"] == 64
    log = train(_constant_epsilon(num_episodes=64), tmp_path / "more", progress=False).log
    whole = train(_constant_epsilon(num_episodes=64), tmp_path / "whole", progress=False).log
    assert [r["episodes"] for r in log] == [0, 16, 32, 48, 64]
    assert _strip_wall(log) == _strip_wall(whole)
    assert _strip_wall(log[:3]) == _strip_wall(read_log(tmp_path / "source"))


@pytest.mark.parametrize("change, match", [
    ({"num_episodes": 32}, "num_episodes must be > the source's 32"),
    ({"num_episodes": 64, "seed": 1}, "but for num_episodes"),
    ({"num_episodes": 400}, r"at most 32 / epsilon_fraction"),  # 0.1 * 400 > 32
])
def test_a_continuation_that_is_not_one_is_refused(tmp_path, change, match):
    from memrl_core.train import continue_run

    train(small(encoder="lstm", num_episodes=32), tmp_path / "source", progress=False)
    with pytest.raises(ValueError, match=match):
        continue_run(tmp_path / "source", small(encoder="lstm", **change), tmp_path / "more")
    assert not (tmp_path / "more").exists()


def test_an_unfinished_run_is_not_continued(tmp_path):
    from memrl_core.train import continue_run

    (tmp_path / "source").mkdir()
    with pytest.raises(RunDirError, match="not a finished run"):
        continue_run(tmp_path / "source", small(num_episodes=64), tmp_path / "more")


def test_the_cli_continues_a_finished_run_given_the_same_options(tmp_path):
    first = [a if a != "80" else "32" for a in _cli_args(tmp_path / "source")]
    subprocess.run(first, check=True, cwd=ROOT, capture_output=True)
    more = [a if a != "80" else "64" for a in _cli_args(tmp_path / "more")]
    subprocess.run([*more, "--continue-from", str(tmp_path / "source")], check=True, cwd=ROOT,
                   capture_output=True)
    log = read_log(tmp_path / "more")
    assert [r["episodes"] for r in log] == [0, 16, 32, 48, 64]
    assert _strip_wall(log[:3]) == _strip_wall(read_log(tmp_path / "source"))
    bad = [a if a != "80" else "16" for a in _cli_args(tmp_path / "less")]
    out = subprocess.run([*bad, "--continue-from", str(tmp_path / "source")], cwd=ROOT,
                         capture_output=True, text=True)
    assert out.returncode != 0 and "num_episodes must be > the source's 32" in out.stderr


_FAULTS = """
import resource, sys, torch
from memrl_core.train import hold_freed_memory
held = sys.argv[1] == "1" and hold_freed_memory()
def cycle():  # what an update does: allocate its activations, use them, free them
    blocks = [torch.ones(1 << 20) for _ in range(12)]  # 12 blocks of 4 MiB
    del blocks
cycle()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(10):
    cycle()
print(held, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux") or
                    os.confstr("CS_GNU_LIBC_VERSION") is None, reason="glibc's allocator")
def test_held_memory_is_not_faulted_in_again():
    """Ten rounds of allocating and freeing 48 MiB in 4 MiB blocks: by glibc's defaults the
    memory freed at the top of the heap (or a block's own mapping) goes back to the kernel,
    and the rounds fault at least one round's 12 * 1024 pages in again (most often every
    round's); with :func:`hold_freed_memory` they reuse the first round's pages and fault
    fewer than a quarter of one round's."""
    def faults(hold: str) -> tuple[str, int]:
        out = subprocess.run([sys.executable, "-c", _FAULTS, hold], capture_output=True,
                             text=True, check=True, cwd=ROOT).stdout.split()
        return out[0], int(out[1])
    (held_default, default), (held, kept) = faults("0"), faults("1")
    assert (held_default, held) == ("False", "True")
    assert default >= 12 * 1024 * 0.9  # pages of 4 KiB
    assert kept < 12 * 1024 / 4
