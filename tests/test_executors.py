"""The executors of ``reproduce`` (memrl_core.experiments.executors): a small Passive T-Maze
sweep (both encoders) gives the same results/ files on a real local Ray instance and through
submitit's local executor as on the local pool; a driver killed with ``kill -9`` mid-sweep
on Ray and started again trains no finished run twice and loses no result; the sbatch script
of a Slurm sweep; the options checked before any work."""

from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import ray
import torch

from memrl_core.__main__ import main
from memrl_core.experiments import EXPERIMENTS, reproduce, specs
from memrl_core.experiments.executors import (
    Finished,
    LocalPool,
    RayRuns,
    SlurmRuns,
    make_executor,
    start_local_ray,
    training,
    training_label,
)
from memrl_core.train import run_dir_lock

torch.set_num_threads(1)
TIMING_KEYS = ("wall_s", "cpu_s")  # the only fields that may differ between two sweeps
BOTH = specs.ExperimentSpec(  # one quick run per encoder
    name="tiny-both", title="tiny, both encoders", sweep="T", env=specs.PASSIVE, algo="ddqn",
    arms=(specs.LSTM, specs.GPT_1),
    quick=specs.Budget(grid=(4,), seeds=(0,), num_episodes=40, eval_every=5),
    full=specs.Budget(grid=(4,), seeds=(0,), num_episodes=10, eval_every=5),
    reference=0.5, reference_label="Markovian")


@pytest.fixture(scope="module")
def ray_address():
    """A real local Ray instance of 2 CPUs for this module; its GCS address."""
    start_local_ray(num_cpus=2)
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


def _csv_rows(path: Path) -> list[list[str]]:
    """The CSV's cells as written, its ``wall_s`` column left out."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, name in enumerate(rows[0]) if name != "wall_s"]
    return [[row[i] for i in keep] for row in rows]


def _meta(path: Path) -> dict:
    """``runs.json`` without what depends on the clock or the executor."""
    meta = json.loads(path.read_text())
    for key in ("total_wall_s", "total_cpu_s", "invocations"):
        meta.pop(key)
    for run in meta["runs"].values():
        for key in TIMING_KEYS:
            run.pop(key)
    return meta


def _sweep(root: Path, executor=None) -> Path:
    logs: list[str] = []
    assert reproduce([BOTH.name], "quick", workers=2, results_root=root / "res",
                     work_root=root / "work", log=logs.append, executor=executor) == []
    assert "2 runs, 0 finished, 2 to train" in logs[0]
    return root / "res" / BOTH.name


def test_sweep_gives_the_same_results_on_ray_submitit_and_the_local_pool(tmp_path, ray_address,
                                                                          monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, BOTH.name, BOTH)
    run_ids = sorted(run.run_id for run in BOTH.runs("quick"))
    reference = _sweep(tmp_path / "local")
    assert sorted(p.name for p in reference.iterdir()) == [
        ".lock", *(f"{r}.csv" for r in run_ids), "runs.json"]  # .lock: the driver's lock
    ray_folder = _sweep(tmp_path / "ray", RayRuns())  # the instance of this module
    slurm_folder = _sweep(tmp_path / "slurm", SlurmRuns(tmp_path / "slurm" / "submitit",
                                                         time_min=10, cluster="local"))
    for folder, where in ((ray_folder, "Ray at a local instance"),
                          (slurm_folder, "submitit's local executor")):
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            p.name for p in reference.iterdir())
        for run_id in run_ids:
            assert _csv_rows(folder / f"{run_id}.csv") == _csv_rows(
                reference / f"{run_id}.csv"), f"{run_id}: {where} differs from the local pool"
        assert _meta(folder / "runs.json") == _meta(reference / "runs.json")
        (call,) = json.loads((folder / "runs.json").read_text())["invocations"]
        assert call["executor"].startswith(where) and call["trained"] == 2
    # the runs that could train at once: 2 pool workers, 2 Ray CPUs, the 2 array tasks
    for folder in (reference, ray_folder, slurm_folder):
        assert json.loads((folder / "runs.json").read_text())["invocations"][0]["workers"] == 2
    # submitit kept its job files (logs, pickles) in its own folder, outside the run folders
    assert list((tmp_path / "slurm" / "submitit").glob("*/*_result.pkl"))


EPISODES, EVAL_EVERY = 240, 5  # each tiny run: a few seconds, 49 evaluations (checkpoints)
_DRIVER = f"""
import sys
from pathlib import Path
from memrl_core.experiments import EXPERIMENTS, reproduce, specs
from memrl_core.experiments.executors import make_executor
EXPERIMENTS["tiny"] = specs.ExperimentSpec(
    name="tiny", title="tiny", sweep="T", env=specs.PASSIVE, algo="ddqn",
    arms=(specs.Arm("lstm"),),
    quick=specs.Budget(grid=(4,), seeds=(0, 1, 2), num_episodes={EPISODES},
                       eval_every={EVAL_EVERY}),
    full=specs.Budget(grid=(4,), seeds=(0,), num_episodes=10, eval_every=5),
    reference=0.5, reference_label="Markovian")
root, address = Path(sys.argv[1]), sys.argv[2]
failed = reproduce(["tiny"], "quick", results_root=root / "res", work_root=root / "work",
                   executor=make_executor("ray", ray_address=address))
sys.exit(1 if failed else 0)
"""


def _log_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_killed_ray_driver_restarts_without_retraining_or_losing_results(tmp_path, ray_address):
    """Three runs on 2 Ray CPUs: the driver is killed (-9) once the first two are exported and
    the third trains; the restarted driver trains the third alone, from its checkpoint."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    res, work = tmp_path / "res" / "tiny", tmp_path / "work" / "quick"
    third = "passive-T4-lstm-1l-s2"
    proc = subprocess.Popen([sys.executable, "-c", _DRIVER, str(tmp_path), ray_address],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            assert proc.poll() is None, f"the driver ended on its own:\n{proc.stdout.read()}"
            meta = res / "runs.json"
            exported = json.loads(meta.read_text())["runs"] if meta.exists() else {}
            log = work / third / "log.csv"
            if len(exported) == 2 and log.exists() and len(_log_rows(log)) >= 3:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the sweep never reached two exported runs and a third in training")
    finally:
        proc.kill()
        proc.wait()
    assert third not in exported and not (work / third / "done").exists()
    before = _log_rows(work / third / "log.csv")
    kept = {p.name: p.read_bytes() for p in res.glob("*.csv")}
    assert sorted(kept) == sorted(f"{r}.csv" for r in exported)
    first_cpu = {r: (work / r / "cpu_s.json").read_bytes() for r in exported}
    # Ray ends the killed driver's tasks: the third run's folder is let go
    deadline = time.time() + 30
    while time.time() < deadline and training(work / third):
        time.sleep(0.1)
    assert not training(work / third), "the killed driver's task trains on"

    again = subprocess.run([sys.executable, "-c", _DRIVER, str(tmp_path), ray_address],
                           env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "3 runs, 2 finished, 1 to train" in again.stdout
    for name, content in kept.items():  # the exported results, untouched
        assert (res / name).read_bytes() == content
    for r, content in first_cpu.items():  # no second training call on a finished run
        assert (work / r / "cpu_s.json").read_bytes() == content
    meta = json.loads((res / "runs.json").read_text())
    assert sorted(meta["runs"]) == sorted([*exported, third])
    after = _log_rows(work / third / "log.csv")
    assert [float(r["episodes"]) for r in after] == list(range(0, EPISODES + 1, EVAL_EVERY))
    # resumed, not restarted: the rows checkpointed before the kill are kept as they were,
    # wall clock included (the last one may have been written after the last checkpoint)
    assert after[:len(before) - 1] == before[:-1]
    assert meta["invocations"][-1]["trained"] == 1


def test_sbatch_script_of_a_slurm_sweep(tmp_path, monkeypatch):
    """The script submitit's SlurmExecutor sends to ``sbatch`` for 3 runs: one job array of 3
    tasks with the options asked for, running submitit's job runner on the job folder. Only
    ``srun`` has to be on PATH (submitit looks for it); nothing is submitted."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "srun").write_text("#!/bin/sh\nexit 1\n")
    (bin_dir / "srun").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    executor = make_executor("slurm", partition="gpu-long", time_min=90, gpus_per_run=1,
                             cpus_per_run=4, work_root=tmp_path / "shared")
    assert isinstance(executor, SlurmRuns)
    lines = executor.sbatch_script(3).splitlines()
    assert lines[0] == "#!/bin/bash"
    jobs = tmp_path / "shared" / "submitit"  # beside the run folders, on the shared filesystem
    assert {"#SBATCH --array=0-2%3", "#SBATCH --partition=gpu-long", "#SBATCH --time=90",
            "#SBATCH --gpus-per-node=1", "#SBATCH --cpus-per-task=4",
            "#SBATCH --job-name=memrl", f"#SBATCH --output={jobs}/%A_%a/%A_%a_0_log.out",
            f"#SBATCH --error={jobs}/%A_%a/%A_%a_0_log.err"} <= set(lines)
    (command,) = [line for line in lines if "submitit.core._submit" in line]
    assert command.startswith("srun ") and command.endswith(
        f"{sys.executable} -u -m submitit.core._submit {jobs}/%j")
    # one run: a plain job, exactly the file submitit's own SlurmExecutor writes for it
    single = executor.sbatch_script(1)
    assert "#SBATCH --array" not in single and f"--output={jobs}/%j/%j_0_log.out" in single
    slurm = executor.submitit_executor()._executor
    assert single == slurm._make_submission_file_text(slurm._submitit_command_str, "uid")


def test_training_probe_sees_the_run_folder_lock(tmp_path):
    """``flock`` locks belong to open files, so the probe's own open of the lock file conflicts
    with the trainer's lock even in the same process, as it does across processes."""
    folder = tmp_path / "run"
    assert not training(folder)  # no folder at all
    folder.mkdir()
    with run_dir_lock(folder):
        assert training(folder)
        assert training(folder), "the probe must not take the lock for itself"
    assert (folder / ".lock").exists() and not training(folder)


def test_a_failed_run_is_reported_and_the_others_go_on(tmp_path):
    def boom(config, run_dir):
        raise RuntimeError(f"no room in {Path(run_dir).name}\nsecond line")

    def ok(config, run_dir):
        return 1.5

    bar = io.StringIO()
    with LocalPool(1) as pool:
        pool.submit("a", boom, {}, tmp_path / "a")
        pool.submit("b", ok, {}, tmp_path / "b")
        out = {f.run_id: f for f in pool.as_finished(total=3, done=1, file=bar)}
    assert out["a"].error == "RuntimeError: no room in a" and out["b"].error is None
    assert out["b"].cpu_s == 1.5
    # the bar: one run finished before, then a, then b, each named while it trains
    shown = bar.getvalue()
    assert all(f"{n}/3 [" in shown for n in (1, 2, 3))
    assert shown.index("1/3") < shown.index("training: a") < shown.index("2/3") < shown.index(
        "training: b") < shown.index("3/3")
    last = shown.splitlines()[-1].split("\r")[-1]  # the bar as it is left
    assert "3/3 [" in last and last.endswith("training: -]")


def test_the_bar_names_four_runs_in_training_and_counts_the_rest():
    assert training_label([]) == "training: -"
    assert training_label(["a", "b"]) == "training: a, b"
    names = [f"r{i}" for i in range(6)]
    assert training_label(names) == "training: r0, r1, r2, r3 and 2 more"


def test_a_failed_run_is_reported_on_ray_and_submitit(tmp_path, ray_address):
    """The run's own exception comes back as one line naming it; the other run ends well."""
    for executor in (RayRuns(), SlurmRuns(tmp_path / "submitit", time_min=5, cluster="local")):
        with executor:
            executor.submit("bad", lambda config, run_dir: config["lr"] / 0, {"lr": 1.0},
                            tmp_path / "bad")
            executor.submit("good", lambda config, run_dir: config["lr"] * 2, {"lr": 1.25},
                            tmp_path / "good")
            out = {f.run_id: f for f in executor.as_finished(total=2)}
        assert out["bad"].error == "ZeroDivisionError: float division by zero", executor
        assert out["good"] == Finished("good", cpu_s=2.5)


@pytest.mark.parametrize(("argv", "message"), [
    (["--executor", "ray", "--partition", "p"], "--partition applies to --executor slurm"),
    (["--time-min", "30"], "--time-min applies to --executor slurm, not local"),
    (["--gpus-per-run", "1"], "--gpus-per-run applies to --executor ray or slurm"),
    (["--executor", "local", "--ray-address", "auto"], "--ray-address applies to --executor ray"),
    (["--executor", "ray", "--ray-address", "auto", "--workers", "4"], "--workers applies"),
    (["--executor", "ray", "--cpus-per-run", "0"], "--cpus-per-run must be a number > 0"),
    (["--executor", "ray", "--gpus-per-run", "-1"], "--gpus-per-run must be a number >= 0"),
    (["--executor", "slurm", "--time-min", "0"], "--time-min must be an integer >= 1"),
    (["--executor", "slurm", "--gpus-per-run", "0.5"], "whole numbers on Slurm"),
    (["--executor", "slurm"], "no srun on PATH"),
])
def test_bad_executor_options_stop_before_any_work(argv, message, tmp_path, capsys,
                                                   monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no srun here
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "passive-tmaze", "--work-root", str(tmp_path / "work"), *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "work").exists()
