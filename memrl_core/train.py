"""The training loop: collect, update, evaluate, log, checkpoint, resume (Ni et al. 2023, Sec. 5).

``train(TrainConfig(...), run_dir)`` runs one agent on one task with one seed and writes:

* ``config.json``: ``{"config": the TrainConfig, "agent_config", "seed",
  "versions": python/torch/numpy/gymnasium/memrl_core, "device", "hardware"}``;
* ``log.csv``: one row per evaluation, columns :data:`LOG_COLUMNS` then the agent's
  ``metrics`` (means since the previous row; ``nan`` in the row before any update);
* ``checkpoint.pt``: everything the run needs to go on, and its config, written after every
  evaluation;
* ``cpu_s.json``: ``{"cpu_s": the process CPU seconds of the training so far}``, the count
  that the checkpoint holds, written after it: a kill loses only the CPU of the work it loses;
* ``done``: an empty marker, last;
* ``.lock``: held (``flock``) by the one process that trains the folder.

Every file is written whole or not at all (:func:`atomic_write`), and a damaged one is named in
the error that refuses it.

Calling ``train`` again on the same folder returns at once if ``done`` is there, or resumes
from ``checkpoint.pt``: on CPU with the same config a run killed at any moment (even ``kill -9``)
ends with the same ``log.csv`` as an uninterrupted one, ``wall_s`` aside. That holds because
each collection round ``i`` re-seeds its environments from ``(seed, i)`` and the checkpoint
holds the networks, optimiser, replay, counters and the numpy/torch random states.

A finished run can be continued to a larger episode budget in a new folder
(:func:`continue_run`): the new folder starts as a copy of the finished one, and ``train`` goes
on from its last episode.

The loop (whole-episode replay, Sec. 5): rounds of ``num_envs`` episodes played together in a
vector environment (``gymnasium.make_vec``; the T-Mazes step all of them in numpy), then
``updates_per_step`` gradient updates per environment step collected (paper: 0.25; an episode
of ``T`` steps then buys ``T / 4`` updates, each on ``T``-step sequences, so a sweep's cost
grows as ``T^2``), or ``updates_per_episode`` per episode whatever its length (cost linear in
``T``), each on ``batch_size`` sequences sampled uniformly over the stored episodes. Every
``eval_every`` episodes (and before the first, and at the end) the greedy policy plays
``eval_episodes`` episodes: ``eval_return`` is their mean return, ``eval_success`` the fraction with
``info["success"]`` (``nan`` if the task has no such key).
"""

from __future__ import annotations

import contextlib
import csv
import ctypes
import dataclasses
import fcntl
import json
import math
import os
import platform
import secrets
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import memrl_core
from memrl_core.agents import ALGOS, NonFiniteError, SequenceAgent
from memrl_core.agents.common import cpu_has_native_bf16
from memrl_core.checks import (
    MAX_BATCH,
    MAX_COUNT,
    MAX_ENVS,
    MAX_HORIZON,
    MAX_SEED,
    MAX_UPDATE_RATE,
    MAX_WIDTH,
    Range,
    check_fields,
    check_number,
)
from memrl_core.models.history import ModelConfig
from memrl_core.replay import EpisodicReplay

LOG_COLUMNS = ("env_steps", "episodes", "updates", "eval_return", "eval_success",
               "train_return", "wall_s")
_MODEL_FIELDS = tuple(f.name for f in dataclasses.fields(ModelConfig))
LOCK_FILE = ".lock"
CHECKPOINT_KEYS = ("agent", "replay", "rng", "torch_rng", "cuda_rng", "counters", "rows", "sums",
                   "counts", "train_returns")


class RunDirError(ValueError):
    """A run folder that cannot be used as asked: in use by another process, holding another
    run, or with a damaged file. The message names the folder or the file."""


AGENT_LIMITS = {"hidden": Range(1, MAX_WIDTH), "batch_size": Range(1, MAX_BATCH),
                "policy_delay": Range(1, MAX_COUNT), "context": Range(1, MAX_HORIZON)}
"""Ranges of the agents' integer hyperparameters (their own ``validate`` checks the rest)."""


@dataclass
class TrainConfig:
    """One training run. Budgets: the run stops when either is reached (0 = no limit)."""

    env: str = field(default="memrl/PassiveTMaze-v0", metadata={"help": "Gymnasium env id"})
    T: int | None = field(default=None, metadata={
        "help": "episode length T, passed to the env as kwarg T (T-Mazes)",
        "range": Range(1, MAX_HORIZON)})
    env_kwargs: dict[str, Any] = field(default_factory=dict, metadata={
        "help": "other env kwargs, as JSON, e.g. '{\"T\": 50}'"})
    algo: str = field(default="ddqn", metadata={
        "help": "ddqn | sac_discrete | td3 | td3_context (TD3 acting on its last context steps)"})
    model: ModelConfig = field(default_factory=ModelConfig, metadata={
        "help": "the history encoder (its fields are the options --encoder, --layers, ...)"})
    agent: dict[str, Any] = field(default_factory=dict, metadata={
        "help": "agent hyperparameters overriding the paper's defaults, e.g. {\"lr\": 1e-3}"})
    seed: int = field(default=0, metadata={"help": "random seed (networks, env, replay)",
                                           "range": Range(0, MAX_SEED)})
    num_episodes: int = field(default=1000, metadata={
        "help": "episode budget (0 = none); epsilon decays over a fraction of it",
        "range": Range(0, MAX_COUNT)})
    env_steps: int = field(default=0, metadata={"help": "environment-step budget (0 = none)",
                                                "range": Range(0, MAX_COUNT)})
    eval_every: int = field(default=50, metadata={"help": "episodes between evaluations",
                                                  "range": Range(1, MAX_COUNT)})
    eval_episodes: int = field(default=10, metadata={"help": "greedy episodes per evaluation",
                                                     "range": Range(1, MAX_ENVS)})
    updates_per_step: float = field(default=0.25, metadata={
        "help": "gradient updates per environment step (paper: 0.25)",
        "range": Range(0.0, MAX_UPDATE_RATE)})
    updates_per_episode: float = field(default=0.0, metadata={
        "help": "gradient updates per episode collected, whatever its length; "
                "0 = use updates_per_step instead", "range": Range(0.0, MAX_UPDATE_RATE)})
    num_envs: int = field(default=8, metadata={"help": "episodes collected together per round",
                                               "range": Range(1, MAX_ENVS)})
    learning_starts: int = field(default=1, metadata={
        "help": "episodes stored before the first update", "range": Range(0, MAX_COUNT)})
    buffer_size: int = field(default=1_000_000, metadata={
        "help": "replay capacity in steps, at least the horizon + 1 (paper: 1e6)",
        "range": Range(2, MAX_COUNT)})
    context: int = field(default=0, metadata={
        "help": "train on windows of this many steps (0 = whole episodes, paper's T-Mazes)",
        "range": Range(0, MAX_HORIZON)})
    horizon: int | None = field(default=None, metadata={
        "help": "longest episode, at least the env's episode length (default: T, or the "
                "env's max_episode_steps)", "range": Range(1, MAX_HORIZON)})
    target_return: float | None = field(default=None, metadata={
        "help": "stop early once an evaluation's mean return reaches this value"})
    device: str = field(default="auto", metadata={"help": "auto (cuda if present) | cpu | cuda"})
    threads: int = field(default=0, metadata={
        "help": "torch CPU threads (0 = auto: 1, measured fastest for these small models)",
        "range": Range(0, 1024)})

    @classmethod
    def from_json(cls, saved: dict[str, Any]) -> TrainConfig:
        """The config stored as ``saved`` (``dataclasses.asdict`` through JSON), also as older
        versions stored it: with the model's options at the top level instead of under
        ``model``, or without the options added since (they take their defaults). Raises
        ``ValueError`` on a key that is no option."""
        saved = dict(saved)
        model = dict(saved.pop("model", {}))
        for name in _MODEL_FIELDS:
            if name in saved:
                model[name] = saved.pop(name)
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(saved) - names) + sorted(f"model.{k}" for k in
                                                      set(model) - set(_MODEL_FIELDS))
        if unknown:
            raise ValueError(f"not options of TrainConfig: {unknown}")
        return cls(**saved, model=ModelConfig(**model))

    def updates_for_episode(self, steps: int) -> float:
        """The gradient updates owed to an episode of ``steps`` steps: ``updates_per_episode``,
        or ``updates_per_step`` times its steps."""
        return self.updates_per_episode or self.updates_per_step * steps

    def agent_config(self) -> Any:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {tuple(ALGOS)}, got {self.algo!r}")
        cfg_cls = ALGOS[self.algo][1]
        names = {f.name for f in dataclasses.fields(cfg_cls)}
        unknown = sorted(set(self.agent) - names)
        if unknown:
            raise ValueError(f"agent: unknown {self.algo} hyperparameter(s) {unknown}; "
                             f"allowed: {sorted(names)}")
        kwargs = dict(self.agent)
        if isinstance(kwargs.get("hidden"), list):  # as JSON stores a tuple
            kwargs["hidden"] = tuple(kwargs["hidden"])
        cfg = cfg_cls(**kwargs)
        check_fields(cfg, "agent", AGENT_LIMITS)
        cfg.validate()
        return cfg

    def env_kwargs_full(self) -> dict[str, Any]:
        kwargs = dict(self.env_kwargs)
        if self.T is not None:
            kwargs["T"] = self.T
        return kwargs

    def validate(self) -> int:
        """Check every option before any work; return the horizon. Raises ``ValueError`` (or
        ``TypeError`` for a value of the wrong type) naming the option and its allowed values."""
        check_fields(self)
        self.model.validate()
        self.agent_config()  # checks the agent's hyperparameters
        if self.num_episodes == 0 and self.env_steps == 0:
            raise ValueError("set a budget: num_episodes > 0 or env_steps > 0")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ValueError(f"device must be auto, cpu or cuda, got {self.device!r}")
        if self.device == "cuda" and not torch.cuda.is_available():
            raise ValueError("device='cuda' but CUDA is not available")
        try:
            spec = gym.spec(self.env)
        except gym.error.Error as e:
            raise ValueError(f"env: unknown environment id {self.env!r} ({e})") from None
        env = gym.make(self.env, **self.env_kwargs_full())  # the env checks its own kwargs
        try:
            length = spec.max_episode_steps or getattr(env.unwrapped, "T", None)
            if self.horizon is not None and length is not None and self.horizon < length:
                raise ValueError(f"horizon={self.horizon} is shorter than the episodes of "
                                 f"{self.env!r} ({length} steps): set horizon >= {length} or "
                                 "leave it unset")
            horizon = self.horizon or length
            if horizon is None or horizon < 1:
                raise ValueError(f"horizon: cannot tell the episode length of {self.env!r}; "
                                 "set horizon (>= 1)")
            check_number("horizon", horizon, Range(1, MAX_HORIZON), True)
            if self.buffer_size < horizon + 1:
                raise ValueError(f"buffer_size must hold one whole episode: at least horizon "
                                 f"+ 1 = {horizon + 1} steps, got buffer_size={self.buffer_size}")
            # an agent built once, on the CPU, checks that the spaces suit the algorithm
            make_agent(self, env.observation_space, env.action_space, horizon, "cpu")
        finally:
            env.close()
        return int(horizon)


def make_agent(
    config: TrainConfig, observation_space: gym.Space, action_space: gym.Space, horizon: int,
    device: torch.device | str,
) -> SequenceAgent:
    """The freshly initialised agent of ``config`` (its ``algo``, model and agent
    hyperparameters) for these spaces and episodes of at most ``horizon`` steps.

    Its weights are drawn from torch's global random state: :func:`train` calls
    ``torch.manual_seed(config.seed)`` just before, so that a seed gives the same agent. Raises
    ``ValueError`` if the spaces do not suit the algorithm.
    """
    agent_cls = ALGOS[config.algo][0]
    return agent_cls(observation_space, action_space, config.model,
                     config.agent_config(), horizon, device)


@dataclass
class TrainResult:
    """What ``train`` leaves: the run folder and its log rows (one dict per evaluation)."""

    run_dir: Path
    log: list[dict[str, float]]

    @property
    def final(self) -> dict[str, float]:
        return self.log[-1]


def read_log(run_dir: str | Path) -> list[dict[str, float]]:
    """The rows of ``run_dir/log.csv`` as floats (a :class:`RunDirError` naming the file if a
    value is not a number)."""
    path = Path(run_dir) / "log.csv"
    with open(path, newline="") as f:
        try:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
        except (TypeError, ValueError, csv.Error) as e:
            raise RunDirError(f"{path} is damaged ({e})") from None


CPU_FILE = "cpu_s.json"


def read_cpu_s(run_dir: Path) -> float | None:
    """The CPU seconds in ``run_dir/cpu_s.json`` (``None`` if there is no such file); a
    :class:`RunDirError` naming the file if it is damaged."""
    path = run_dir / CPU_FILE
    if not path.exists():
        return None
    value = read_json(path)
    cpu_s = value.get("cpu_s") if isinstance(value, dict) else None
    if isinstance(cpu_s, bool) or not isinstance(cpu_s, int | float):
        raise RunDirError(f"{path} is damaged (no number \"cpu_s\"); restore or delete it")
    return float(cpu_s)


def read_json(path: Path) -> Any:
    """The JSON document in ``path``, or a :class:`RunDirError` naming the file."""
    try:
        return json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        raise RunDirError(f"{path} is damaged, not JSON ({e}); restore or delete it") from None


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """Make ``path`` the file that ``write(tmp)`` writes, whole or not at all.

    ``tmp`` is a name no other process uses (the pid and a random token); it is flushed to the
    disk (``fsync``) before ``os.replace`` renames it over ``path``, and the folder after, so
    that neither a kill nor a power loss leaves a torn file: ``path`` is the old or the new one.
    """
    tmp = path.with_name(f"{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


_LOCKED: set[Path] = set()  # the run folders whose lock this process holds


@contextlib.contextmanager
def run_dir_lock(run_dir: Path, wait: bool = False) -> Iterator[None]:
    """Hold the exclusive OS lock (``flock``) on ``run_dir/.lock``, so that one process at a
    time writes the folder. If another process holds it: wait for it (``wait``) or raise a
    :class:`RunDirError` at once. Re-entrant in one process (``reproduce`` takes it around
    :func:`train`, which takes it again)."""
    key = run_dir.resolve()
    if key in _LOCKED:
        yield
        return
    try:
        f = open(run_dir / LOCK_FILE, "a")
    except OSError as e:
        raise RunDirError(f"run_dir {run_dir}: cannot write in it ({e.strerror})") from None
    with f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise RunDirError(f"{run_dir} is in use by another process (it holds "
                              f"{run_dir / LOCK_FILE}); wait for it to end or use another "
                              "run_dir") from None
        _LOCKED.add(key)
        try:
            yield
        finally:
            _LOCKED.discard(key)


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def _seed(*key: int) -> int:
    """A 31-bit seed derived from ``key`` (independent streams for rounds and evaluations)."""
    return int(np.random.SeedSequence(list(key)).generate_state(1)[0] >> 1)


def play(
    agent: SequenceAgent, envs: gym.vector.VectorEnv, seed: int, greedy: bool
) -> list[dict[str, Any]]:
    """Play one episode in each sub-environment of ``envs`` (reset with ``seed``), all together.

    Returns per sub-env ``{"obs" [n+1, ...], "actions" [n, ...], "rewards" [n], "terminated"
    [n], "success"}``. Sub-envs that finish early keep being stepped (their later steps are
    dropped) until all have finished.
    """
    N, device = envs.num_envs, agent.device
    obs, _ = envs.reset(seed=seed)
    state = agent.initial_state(N)
    prev = torch.zeros(N, agent.history.action_dim, device=device)
    obs_l, act_l, rew_l, term_l = [obs], [], [], []
    length = np.zeros(N, np.int64)
    success = np.full(N, np.nan)
    alive = np.ones(N, bool)
    while alive.any():
        o = torch.as_tensor(obs, device=device)
        a, state = agent.act(o.float() if o.dtype == torch.float64 else o, prev, state, greedy)
        a_np = a.cpu().numpy()
        obs, r, term, trunc, info = envs.step(a_np)
        obs_l.append(obs)
        act_l.append(a_np)
        rew_l.append(r)
        term_l.append(term)
        done = alive & (term | trunc)
        if "success" in info:
            has = info.get("_success", np.ones(N, bool))
            success = np.where(done & has, np.asarray(info["success"], float), success)
        length[alive] += 1
        alive &= ~done
        prev = agent.action_features(a)
    obs_a, act_a, rew_a, term_a = (np.stack(x) for x in (obs_l, act_l, rew_l, term_l))
    return [{"obs": obs_a[: length[i] + 1, i], "actions": act_a[: length[i], i],
             "rewards": rew_a[: length[i], i].astype(np.float64),
             "terminated": term_a[: length[i], i].astype(bool), "success": success[i]}
            for i in range(N)]


def _versions() -> dict[str, str]:
    return {"python": platform.python_version(), "torch": torch.__version__,
            "numpy": np.__version__, "gymnasium": gym.__version__,
            "memrl_core": memrl_core.__version__}


def _hardware(device: torch.device, memory_held: bool) -> dict[str, Any]:
    """The machine a run trains on; ``cpu_capability`` is the instruction set that PyTorch's
    CPU kernels use (``AVX2``, ``AVX512``; with AMX or AVX-512-BF16 bfloat16 is native), and
    ``memory_held`` whether :func:`hold_freed_memory` applied (it speeds an update up)."""
    hw: dict[str, Any] = {"machine": platform.machine(), "processor": platform.processor(),
                          "cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads(),
                          "platform": platform.platform(),
                          "cpu_capability": torch.backends.cpu.get_cpu_capability(),
                          "native_bf16": cpu_has_native_bf16(), "memory_held": memory_held}
    if device.type == "cuda":
        hw["gpu"] = torch.cuda.get_device_name(device)
    return hw


_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3  # glibc's mallopt options


def hold_freed_memory() -> bool:
    """Make glibc's allocator keep the memory the process frees, for its next allocations.

    An update allocates and frees the same activations, megabytes of them at ``T = 200``,
    over and over. By default glibc gives the top of its heap back to the kernel once more
    than a threshold is free there, and serves large blocks with ``mmap``, so each update
    faults the same pages in again: at half widths and ``T = 200`` about 50 000 page faults
    a second (``perf stat``) and a sixth of an update's time on a 2-core EPYC
    (``benchmarks/bench_headline.py --only allocator``). Fixed thresholds (blocks up to 32
    MiB from the heap, trimmed only past 1 GiB free) keep those pages mapped. It changes
    where memory comes from, never a number. Returns whether it applied (on glibc only)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:  # another C library (musl)
        return False
    settings = ((_M_MMAP_THRESHOLD, 32 << 20), (_M_TRIM_THRESHOLD, 1 << 30),
                (_M_TOP_PAD, 64 << 20))
    return all(libc.mallopt(option, value) == 1 for option, value in settings)


def same_config(saved: dict[str, Any], config: TrainConfig) -> bool:
    """Whether ``saved`` (a config as stored in JSON, by this version or an older one:
    :meth:`TrainConfig.from_json`) is ``config``. An option added after ``saved`` was written
    counts as its default, so runs made before it existed still match the configs that leave
    it at its default."""
    def as_json(c: TrainConfig) -> Any:
        return json.loads(json.dumps(dataclasses.asdict(c)))

    try:
        return as_json(TrainConfig.from_json(saved)) == as_json(config)
    except (TypeError, ValueError):
        return False


def without_bf16(agent: dict[str, Any]) -> dict[str, Any]:
    """Agent settings with bfloat16 autocast off (float32 arithmetic)."""
    return {k: v for k, v in agent.items() if k != "bf16"}


def same_run(saved: dict[str, Any], config: TrainConfig) -> bool:
    """Whether ``saved`` is ``config`` up to its arithmetic (:func:`same_config` with the
    agent's ``bf16`` aside): the same task, protocol, networks and seed, trained in bfloat16
    autocast or in float32, as two CPUs of different instruction sets train it with
    different rounding. A sweep's results hold a run in either."""
    def float32(c: TrainConfig) -> TrainConfig:
        return dataclasses.replace(c, agent=without_bf16(c.agent))

    try:
        return same_config(dataclasses.asdict(float32(TrainConfig.from_json(saved))),
                           float32(config))
    except (TypeError, ValueError):
        return False


def check_run_dir(config: TrainConfig, run_dir: Path, either_arithmetic: bool = False) -> None:
    """Raise ``ValueError`` if ``run_dir/config.json`` holds a run of another config (a finished
    or a half-done one): its log and checkpoint must not be reused or mixed with this one.
    ``either_arithmetic``: the same run in bfloat16 or float32 (:func:`same_run`) passes, for
    reading a finished run rather than training it on."""
    meta_path = Path(run_dir) / "config.json"
    if meta_path.exists():
        meta = read_json(meta_path)
        if not isinstance(meta, dict) or not isinstance(meta.get("config"), dict):
            raise RunDirError(f"{meta_path} is damaged (no \"config\" object); restore or "
                              "delete it")
        if not same_run(meta["config"], config):
            raise RunDirError(f"{run_dir} holds a run of a different config; use a new run_dir "
                              "(or delete that one to train it again)")
        if not either_arithmetic and not same_config(meta["config"], config):
            raise RunDirError(f"{run_dir} holds this run in the other arithmetic (bf16 "
                              "autocast on or off); go on in its arithmetic (reproduce "
                              "--fp32 or not, as it was started) or delete it")


def read_checkpoint(config: TrainConfig, run_dir: Path) -> dict[str, Any] | None:
    """The state in ``run_dir/checkpoint.pt`` (``None`` if there is none), loaded onto the CPU
    whatever device saved it. Raises :class:`RunDirError` if the file is damaged or holds a run
    of another config (each checkpoint carries its config, so this holds even without
    ``config.json``)."""
    path = run_dir / "checkpoint.pt"
    if not path.exists():
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # noqa: BLE001  (a torn or foreign file fails in many ways)
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise RunDirError(f"{path} is damaged ({reason}); delete it to train the run again "
                          "from the start") from None
    if not isinstance(state, dict) or not set(CHECKPOINT_KEYS) <= set(state):
        raise RunDirError(f"{path} is not a checkpoint of memrl_core.train; delete it to train "
                          "the run again from the start")
    saved = state.get("config")
    if saved is None and not (run_dir / "config.json").exists():
        raise RunDirError(f"{path} does not say which config it is a run of (an older "
                          "memrl_core wrote it) and config.json is gone; use a new run_dir")
    if saved is not None and not same_config(saved, config):
        raise RunDirError(f"{path} holds a run of a different config; use a new run_dir (or "
                          "delete that one to train it again)")
    return state


def train(config: TrainConfig, run_dir: str | Path, progress: bool = True) -> TrainResult:
    """Run (or resume, or return the finished) ``config`` in ``run_dir`` (module docstring).

    Raises ``ValueError``/``TypeError`` on a bad option before anything is written,
    :class:`RunDirError` if ``run_dir`` is in use by another process, holds another run or a
    damaged file, and :class:`NonFiniteError` if a loss or gradient becomes NaN/Inf
    (``checkpoint.pt`` then still holds the last good state).
    """
    horizon = config.validate()
    run_dir = Path(run_dir)
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RunDirError(f"run_dir {run_dir}: cannot make the folder ({e.strerror})") from None
    with run_dir_lock(run_dir):
        check_run_dir(config, run_dir)
        if (run_dir / "done").exists():
            if not (run_dir / "log.csv").exists():
                raise RunDirError(f"{run_dir} is marked done but its log.csv is gone; delete "
                                  f"{run_dir / 'done'} to write it again from checkpoint.pt")
            return TrainResult(run_dir, read_log(run_dir))
        device = resolve_device(config.device)
        state = read_checkpoint(config, run_dir)
        for leftover in run_dir.glob("*.tmp"):  # of a killed process (we hold the lock)
            leftover.unlink()
        torch.set_num_threads(config.threads or 1)
        memory_held = hold_freed_memory()
        meta_path = run_dir / "config.json"
        if not meta_path.exists():
            meta = {"config": dataclasses.asdict(config), "seed": config.seed,
                    "agent_config": dataclasses.asdict(config.agent_config()),
                    "horizon": horizon, "versions": _versions(), "device": str(device),
                    "hardware": _hardware(device, memory_held), "command": sys.argv}
            atomic_write(meta_path, lambda p: p.write_text(json.dumps(meta, indent=2)))
        return _Run(config, horizon, device, run_dir).run(progress, state)


def continue_run(source_dir: str | Path, config: TrainConfig, run_dir: str | Path) -> None:
    """Make ``run_dir`` the continuation of the finished run in ``source_dir`` to the larger
    episode budget of ``config``; :func:`train` on ``run_dir`` then trains on from the
    source's last episode, and its log holds the source's rows first.

    A continuation is the source run, then more episodes of the same loop: ``config`` must be
    the source's config with a larger ``num_episodes``, and epsilon must have ended its decay
    within the source's episodes (``epsilon_fraction * num_episodes`` at most the source's
    ``num_episodes``), so that it goes on at its final value instead of rising again. Raises
    ``ValueError`` naming the field otherwise, and :class:`RunDirError` if the source is not
    finished. The files are written checkpoint first and ``config.json`` last (with
    ``"continues"``: the source folder's name), so a killed call is simply made again.
    """
    source_dir, run_dir = Path(source_dir), Path(run_dir)
    config.validate()
    if not (source_dir / "done").exists():
        raise RunDirError(f"{source_dir} is not a finished run (no done marker); train it first")
    meta = read_json(source_dir / "config.json")
    source = TrainConfig.from_json(meta["config"])
    if config.num_episodes <= source.num_episodes:
        raise ValueError(f"num_episodes must be > the source's {source.num_episodes} to "
                         f"continue it, got {config.num_episodes}")
    if not same_config(meta["config"], dataclasses.replace(config,
                                                           num_episodes=source.num_episodes)):
        raise ValueError(f"config must equal the config of {source_dir} but for num_episodes")
    decay = getattr(config.agent_config(), "epsilon_fraction", 0.0) * config.num_episodes
    if decay > source.num_episodes:
        raise ValueError(f"num_episodes must be at most {source.num_episodes} / epsilon_fraction "
                         f"for epsilon to have ended its decay by the source's end, got "
                         f"{config.num_episodes}")
    run_dir.mkdir(parents=True, exist_ok=True)
    with run_dir_lock(run_dir):
        state = torch.load(source_dir / "checkpoint.pt", map_location="cpu", weights_only=False)
        state["config"] = dataclasses.asdict(config)
        state.setdefault("cpu_s", read_cpu_s(source_dir) or 0.0)
        atomic_write(run_dir / "checkpoint.pt", lambda p: torch.save(state, p))
        log = (source_dir / "log.csv").read_bytes()
        atomic_write(run_dir / "log.csv", lambda p: p.write_bytes(log))
        meta = {**meta, "config": dataclasses.asdict(config), "continues": source_dir.name}
        atomic_write(run_dir / "config.json", lambda p: p.write_text(json.dumps(meta, indent=2)))


class _Run:
    """The state of one run and its loop; :func:`train` is the public entry."""

    def __init__(self, config: TrainConfig, horizon: int, device: torch.device, run_dir: Path):
        self.cfg, self.run_dir, self.device = config, run_dir, device
        kwargs = config.env_kwargs_full()
        self.envs = gym.make_vec(config.env, config.num_envs, **kwargs)
        self.eval_envs = gym.make_vec(config.env, config.eval_episodes, **kwargs)
        obs_space = self.envs.single_observation_space
        act_space = self.envs.single_action_space
        torch.manual_seed(config.seed)
        self.agent = make_agent(config, obs_space, act_space, horizon, device)
        discrete = isinstance(act_space, gym.spaces.Discrete)
        self.replay = EpisodicReplay(
            config.buffer_size, obs_space.shape, obs_space.dtype,
            () if discrete else act_space.shape, np.int64 if discrete else np.float32)
        self.rng = np.random.default_rng(_seed(config.seed, 1))
        self.metrics = self.agent.metrics
        self.episodes = self.env_steps = self.updates = self.rounds = 0
        self.credit = 0.0  # updates owed to the steps collected
        self.wall = self.cpu = 0.0  # training wall and process CPU seconds, over all calls
        self.rows: list[dict[str, float]] = []
        self.sums: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.train_returns: list[float] = []

    # -- checkpoint ---------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        return {"agent": self.agent.full_state_dict(), "replay": self.replay.state_dict(),
                "rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "cuda_rng": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else [],
                "counters": (self.episodes, self.env_steps, self.updates, self.rounds,
                             self.credit, self.wall),
                "rows": self.rows, "sums": self.sums, "counts": self.counts,
                "train_returns": self.train_returns, "cpu_s": self.cpu,
                "config": dataclasses.asdict(self.cfg)}

    def load(self, s: dict[str, Any]) -> None:
        self.agent.load_full_state_dict(s["agent"])
        self.replay.load_state_dict(s["replay"])
        self.rng.bit_generator.state = s["rng"]
        torch.set_rng_state(s["torch_rng"])
        if s["cuda_rng"] and torch.cuda.is_available():  # absent when resumed on a CPU
            torch.cuda.set_rng_state_all(s["cuda_rng"])
        (self.episodes, self.env_steps, self.updates, self.rounds, self.credit,
         self.wall) = s["counters"]
        self.rows, self.sums, self.counts = s["rows"], s["sums"], s["counts"]
        self.train_returns = s["train_returns"]
        # a checkpoint written before the count was kept: the CPU of the calls that returned
        self.cpu = s["cpu_s"] if "cpu_s" in s else read_cpu_s(self.run_dir) or 0.0

    def checkpoint(self) -> None:
        atomic_write(self.run_dir / "checkpoint.pt", lambda p: torch.save(self.state(), p))
        text = json.dumps({"cpu_s": self.cpu})
        atomic_write(self.run_dir / CPU_FILE, lambda p: p.write_text(text))

    def write_log(self) -> None:
        cols = [*LOG_COLUMNS, *self.metrics]

        def write(p: Path) -> None:
            with open(p, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=cols)
                w.writeheader()
                w.writerows({k: repr(float(r[k])) for k in cols} for r in self.rows)

        atomic_write(self.run_dir / "log.csv", write)

    # -- loop ---------------------------------------------------------------------------
    def finished(self) -> bool:
        c = self.cfg
        return ((c.num_episodes > 0 and self.episodes >= c.num_episodes)
                or (c.env_steps > 0 and self.env_steps >= c.env_steps)
                or (c.target_return is not None and bool(self.rows)
                    and self.rows[-1]["eval_return"] >= c.target_return))

    def progress_fraction(self) -> float:
        c = self.cfg
        fr = [self.episodes / c.num_episodes] if c.num_episodes else []
        fr += [self.env_steps / c.env_steps] if c.env_steps else []
        return min(1.0, max(fr))

    def evaluate(self) -> None:
        eps = play(self.agent, self.eval_envs, _seed(self.cfg.seed, 2, len(self.rows)),
                   greedy=True)
        row = {"env_steps": self.env_steps, "episodes": self.episodes, "updates": self.updates,
               "eval_return": float(np.mean([e["rewards"].sum(dtype=np.float64) for e in eps])),
               "eval_success": float(np.mean([e["success"] for e in eps])),
               "train_return": (float(np.mean(self.train_returns)) if self.train_returns
                                else math.nan)}
        for k in self.metrics:
            row[k] = self.sums[k] / self.counts[k] if self.counts.get(k) else math.nan
        row["wall_s"] = self.wall
        self.rows.append(row)
        self.sums, self.counts, self.train_returns = {}, {}, []

    def collect_and_update(self) -> None:
        c = self.cfg
        self.agent.set_progress(self.progress_fraction())
        eps = play(self.agent, self.envs, _seed(c.seed, 0, self.rounds), greedy=False)
        self.rounds += 1
        next_eval = (self.episodes // c.eval_every + 1) * c.eval_every
        n = min(len(eps), next_eval - self.episodes)
        if c.num_episodes:
            n = min(n, c.num_episodes - self.episodes)
        for e in eps[:n]:
            self.replay.add_episode(e["obs"], e["actions"], e["rewards"], e["terminated"])
            self.train_returns.append(float(e["rewards"].sum(dtype=np.float64)))
            steps = len(e["actions"])
            self.episodes += 1
            self.env_steps += steps
            self.credit += c.updates_for_episode(steps)
        if len(self.replay) < c.learning_starts:
            self.credit = 0.0
            return
        context = c.context or None
        bs = self.agent.cfg.batch_size
        while self.credit >= 1.0:
            batch = self.replay.sample(bs, self.rng, context).to(self.device)
            try:
                out = self.agent.update(batch)
            except NonFiniteError as e:
                raise NonFiniteError(
                    f"{e}. Run stopped at update {self.updates + 1} (episode {self.episodes}); "
                    f"{self.run_dir / 'checkpoint.pt'} keeps the last good state") from None
            for k, v in out.items():
                self.sums[k] = self.sums.get(k, 0.0) + v
                self.counts[k] = self.counts.get(k, 0) + 1
            self.updates += 1
            self.credit -= 1.0

    def run(self, progress: bool, state: dict[str, Any] | None) -> TrainResult:
        """Resume from ``state`` (a checkpoint's) or start, and train to the end."""
        from tqdm.auto import tqdm

        if state is not None:
            self.load(state)
        else:
            t0, c0 = time.perf_counter(), time.process_time()
            self.evaluate()
            self.wall += time.perf_counter() - t0
            self.cpu += time.process_time() - c0
            self.checkpoint()
        self.write_log()  # drops any row written after the checkpoint by a killed run
        total = self.cfg.num_episodes or None
        bar = tqdm(total=total, initial=self.episodes, disable=not progress, unit="ep",
                   desc=f"{self.cfg.algo}/{self.cfg.model.encoder} seed {self.cfg.seed}")
        try:
            while not self.finished():
                t0, c0 = time.perf_counter(), time.process_time()
                before = self.episodes
                self.collect_and_update()
                due = self.episodes % self.cfg.eval_every == 0 or self.finished()
                if due:
                    self.evaluate()
                self.wall += time.perf_counter() - t0
                self.cpu += time.process_time() - c0
                bar.update(self.episodes - before)
                if due:
                    self.rows[-1]["wall_s"] = self.wall
                    self.checkpoint()
                    self.write_log()
                    bar.set_postfix(eval_return=f"{self.rows[-1]['eval_return']:.3f}")
        finally:
            bar.close()
            self.envs.close()
            self.eval_envs.close()
        (self.run_dir / "done").touch()
        return TrainResult(self.run_dir, read_log(self.run_dir))
