"""Bad inputs, each answered before any work by one error that names the parameter.

Every case asserts the error's type and that its message names the parameter (or, for the
command line, that it exits with status 2 and one line of stderr naming the option); the
training cases also assert that nothing was written to the run folder. No case trains.
"""

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from memrl_core import exercises
from memrl_core.__main__ import main
from memrl_core.envs.tmaze import PassiveTMazeVectorEnv
from memrl_core.lengths.model import TabularPOMDP
from memrl_core.train import RunDirError, TrainConfig, train

torch.set_num_threads(1)
NAN, INF = float("nan"), float("inf")


def small(**kw) -> TrainConfig:
    base = dict(env="memrl/PassiveTMaze-v0", T=6, num_episodes=16, eval_every=16,
                eval_episodes=2, device="cpu", threads=1)
    return TrainConfig.from_json({**base, **kw})  # model options at the top level, too


# -- TrainConfig through the Python API ----------------------------------------------------
CONFIGS = [
    (dict(seed=-1), ValueError, "seed"),
    (dict(seed=2**64), ValueError, "seed"),
    (dict(seed=1.5), TypeError, "seed"),
    (dict(seed=True), TypeError, "seed"),
    (dict(T=10**9), ValueError, "T"),
    (dict(T=6.0), TypeError, "T"),
    (dict(num_episodes=10**30), ValueError, "num_episodes"),
    (dict(num_episodes=-1), ValueError, "num_episodes"),
    (dict(env_steps=-1), ValueError, "env_steps"),
    (dict(eval_every=0), ValueError, "eval_every"),
    (dict(eval_episodes=10**9), ValueError, "eval_episodes"),
    (dict(num_envs=10**9), ValueError, "num_envs"),
    (dict(num_envs=0), ValueError, "num_envs"),
    (dict(num_envs="8"), TypeError, "num_envs"),
    (dict(learning_starts=-1), ValueError, "learning_starts"),
    (dict(buffer_size=3), ValueError, "buffer_size"),
    (dict(buffer_size=10**12), ValueError, "buffer_size"),
    (dict(context=-1), ValueError, "context"),
    (dict(horizon=0), ValueError, "horizon"),
    (dict(horizon=3), ValueError, "horizon"),
    (dict(horizon=3, encoder="gpt"), ValueError, "horizon"),
    (dict(horizon=10**9), ValueError, "horizon"),
    (dict(target_return=NAN), ValueError, "target_return"),
    (dict(target_return=INF), ValueError, "target_return"),
    (dict(updates_per_step=NAN), ValueError, "updates_per_step"),
    (dict(updates_per_step=1e9), ValueError, "updates_per_step"),
    (dict(updates_per_episode=INF), ValueError, "updates_per_episode"),
    (dict(dropout=NAN), ValueError, "dropout"),
    (dict(dropout=1.0), ValueError, "dropout"),
    (dict(layers=0), ValueError, "layers"),
    (dict(layers=10**6), ValueError, "layers"),
    (dict(hidden_size=10**9), ValueError, "hidden_size"),
    (dict(heads=3), ValueError, "heads"),
    (dict(obs_embed=0), ValueError, "obs_embed"),
    (dict(act_embed=-1), ValueError, "act_embed"),
    (dict(threads=-1), ValueError, "threads"),
    (dict(device="tpu"), ValueError, "device"),
    (dict(env=None), TypeError, "env"),
    (dict(env_kwargs=[1]), TypeError, "env_kwargs"),
    (dict(agent={"grad_clip": NAN}), ValueError, "grad_clip"),
    (dict(agent={"lr": INF}), ValueError, "lr"),
    (dict(agent={"lr": NAN}), ValueError, "lr"),
    (dict(agent={"gamma": NAN}), ValueError, "gamma"),
    (dict(agent={"tau": 0.0}), ValueError, "tau"),
    (dict(agent={"batch_size": 1.5}), TypeError, "batch_size"),
    (dict(agent={"batch_size": 10**9}), ValueError, "batch_size"),
    (dict(agent={"hidden": ["abc"]}), TypeError, "hidden"),
    (dict(agent={"hidden": [1.5, 2]}), TypeError, "hidden"),
    (dict(agent={"hidden": []}), TypeError, "hidden"),
    (dict(agent={"hidden": 64}), TypeError, "hidden"),
    (dict(agent={"bf16": "maybe"}), TypeError, "bf16"),
    (dict(agent={"epsilon_fraction": NAN}), ValueError, "epsilon_fraction"),
    (dict(agent={"epsilon_end": INF}), ValueError, "epsilon_end"),
    (dict(algo="sac_discrete", agent={"alpha": NAN}), ValueError, "alpha"),
]


@pytest.mark.parametrize("bad, error, name", CONFIGS, ids=[str(c[0]) for c in CONFIGS])
def test_a_bad_config_is_refused_before_anything_is_written(tmp_path, bad, error, name):
    with pytest.raises(error, match=rf"\b{name}\b"):
        train(small(**bad), tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


# -- the command line: one line on stderr, exit status 2 --------------------------------------
ARGV = [
    (["--agent", "bf16=maybe"], "bf16"),
    (["--agent", "hidden=abc"], "hidden"),
    (["--agent", "batch_size=1.5"], "batch_size"),
    (["--agent", "grad_clip=nan"], "grad_clip"),
    (["--agent", "lr=inf"], "lr"),
    (["--agent", "lr"], "--agent"),
    (["--num-envs", "1000000000"], "num_envs"),
    (["--seed", "-1"], "seed"),
    (["--seed", str(2**70)], "seed"),
    (["--encoder", "gpt", "--horizon", "3"], "horizon"),
    (["--horizon", "3"], "horizon"),
    (["--horizon", "0"], "horizon"),
    (["--buffer-size", "3"], "buffer_size"),
    (["--target-return", "nan"], "target_return"),
    (["--num-episodes", str(10**30)], "num_episodes"),
    (["--T", "1000000000"], "T"),
]


def _one_line_error(capsys, argv: list[str], name: str) -> None:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err, err


@pytest.mark.parametrize("argv, name", ARGV, ids=[" ".join(a) for a, _ in ARGV])
def test_a_bad_train_option_is_one_line_before_any_work(tmp_path, capsys, argv, name):
    run_dir = tmp_path / "run"
    _one_line_error(capsys, ["train", "--run-dir", str(run_dir), "--T", "6", *argv], name)
    assert not run_dir.exists()


@pytest.mark.parametrize("argv, name", [
    (["lengths", "passive t-maze", "--T", "1000000"], "--T 1000000"),
    (["lengths", "passive t-maze", "--T", "1"], "--T"),
    (["reproduce", "passive-tmaze", "--workers", "0"], "workers"),
    (["reproduce", "no-such-experiment"], "no-such-experiment"),
    (["reproduce", "passive-tmaze", "--order", "longest"], "--order"),
])
def test_other_commands_answer_in_one_line(capsys, argv, name):
    _one_line_error(capsys, argv, name)


# -- run folders that cannot be used ----------------------------------------------------------

@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished run of :func:`small` (trained once for the module)."""
    run_dir = tmp_path_factory.mktemp("finished")
    train(small(), run_dir, progress=False)
    return run_dir


def _copy(finished: Path, tmp_path: Path) -> Path:
    run_dir = tmp_path / "run"
    shutil.copytree(finished, run_dir)
    return run_dir


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "not a checkpoint"])
def test_a_damaged_checkpoint_is_named(finished, tmp_path, damage):
    run_dir = _copy(finished, tmp_path)
    (run_dir / "done").unlink()
    ckpt = run_dir / "checkpoint.pt"
    data = ckpt.read_bytes()
    if damage == "not a checkpoint":
        torch.save({"weights": torch.zeros(2)}, ckpt)
    else:
        ckpt.write_bytes({"garbage": b"\x00garbage" * 100, "truncated": data[: len(data) // 2],
                          "empty": b""}[damage])
    before = ckpt.read_bytes()
    with pytest.raises(RunDirError, match=f"{ckpt}"):
        train(small(), run_dir, progress=False)
    assert ckpt.read_bytes() == before and not (run_dir / "done").exists()


def test_a_finished_run_without_its_log_is_named(finished, tmp_path):
    run_dir = _copy(finished, tmp_path)
    (run_dir / "log.csv").unlink()
    with pytest.raises(RunDirError, match="log.csv"):
        train(small(), run_dir, progress=False)


def test_a_deleted_log_of_an_unfinished_run_is_written_again(finished, tmp_path):
    run_dir = _copy(finished, tmp_path)
    (run_dir / "log.csv").unlink()
    (run_dir / "done").unlink()
    log = train(small(), run_dir, progress=False).log
    assert [r["episodes"] for r in log] == [0, 16]


def test_a_damaged_config_json_is_named(finished, tmp_path, capsys):
    run_dir = _copy(finished, tmp_path)
    (run_dir / "config.json").write_text('{"config": {')
    with pytest.raises(RunDirError, match="config.json is damaged"):
        train(small(), run_dir, progress=False)
    (run_dir / "config.json").write_text("[]")
    _one_line_error(capsys, ["train", "--run-dir", str(run_dir), "--T", "6"], "config.json")


def test_a_run_dir_under_a_file_is_named(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    with pytest.raises(RunDirError, match="run_dir"):
        train(small(), tmp_path / "file" / "run", progress=False)
    _one_line_error(capsys, ["train", "--run-dir", str(tmp_path / "file"), "--T", "6"],
                    "run_dir")


# -- the Python API ---------------------------------------------------------------------------
P1 = [[[1.0]]]
O1 = [[1.0]]


@pytest.mark.parametrize("kwargs, error, name", [
    (dict(P=[[[1.0], [1.0, 0.0]]]), ValueError, "P"),
    (dict(P="abc"), ValueError, "P"),
    (dict(O=[["x"]]), ValueError, "O"),
    (dict(b0=[[1.0], [1.0, 2.0]]), ValueError, "b0"),
    (dict(R=[["r"]]), ValueError, "R"),
    (dict(gamma="abc"), TypeError, "gamma"),
    (dict(gamma=NAN), ValueError, "gamma"),
    (dict(horizon="3"), ValueError, "horizon"),
])
def test_tabular_pomdp_names_the_bad_argument(kwargs, error, name):
    args = {**dict(P=P1, O=O1, R=[[0.0]], b0=[1.0], horizon=1), **kwargs}
    with pytest.raises(error, match=rf"\b{name}\b"):
        TabularPOMDP(**args)


@pytest.mark.parametrize("seed, error", [
    (1.5, TypeError), ("5", TypeError), ([0, 1], ValueError), ([0, 1, 2.0], TypeError),
    (-1, ValueError), (True, TypeError),
])
def test_vector_tmaze_reset_names_the_seed(seed, error):
    envs = PassiveTMazeVectorEnv(3, T=4)
    with pytest.raises(error, match="seed"):
        envs.reset(seed=seed)


def test_vector_tmaze_takes_a_numpy_integer_seed():
    a = PassiveTMazeVectorEnv(3, T=4).reset(seed=np.int64(5))[1]["goal"]
    b = PassiveTMazeVectorEnv(3, T=4).reset(seed=5)[1]["goal"]
    assert (a == b).all()


@pytest.mark.parametrize("name", [["x"], None, 3])
def test_exercise_check_names_the_name(name):
    with pytest.raises(TypeError, match="name must be one of"):
        exercises.check(name, 1)


@pytest.mark.parametrize("action", [np.array([3.0]), np.array([0.1, 0.2]), np.array([NAN]),
                                    np.array(["a"]), None])
def test_occlusion_wrapper_rejects_a_bad_action_as_the_tmazes_do(action):
    env = gym.make("memrl/Pendulum-P-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
