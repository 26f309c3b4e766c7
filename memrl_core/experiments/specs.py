"""Every experiment of the book as plain data: one :class:`ExperimentSpec` per figure.

An experiment is a sweep: every *arm* (a sequence model: LSTM, or GPT with ``N`` layers and
``H`` heads) is trained at every value of one swept variable, once per seed. The variable is
the spec's :attr:`~ExperimentSpec.sweep`:

* ``"T"``: the memory length of a T-Maze (Ni et al. 2023, Sec. 5.1 and 5.2), DDQN with the
  paper's hyperparameters (App. D.1, Tables 4 and 5);
* ``"phase2_len"``: the phase-2 length of a pixel task (Passive Visual Match, Key-to-Door; Sec.
  5.1 and 5.2), SAC-Discrete on the CNN embedder (:mod:`.pixel` says what is bent);
* ``"env"``: the task itself, for the -P / -V occlusion benchmark (Sec. 5.3), context-64 TD3
  (:mod:`.occlusion` says what is bent).

The grid, the seeds and each run's training budget form a :class:`Budget`; each spec has two:

* ``quick``: seconds to a minute, for CI and for the live widgets of the chapters;
* ``full``: what produced the committed results in ``results/<experiment>/``.

A spec's ``agent`` settings hold for both budgets, but for ``bf16``: ``quick`` runs train in
float32, so that they take seconds on any CPU (one without AMX or AVX-512-BF16, as most
laptops, emulates bfloat16 an order of magnitude slower than float32). On such a CPU
``reproduce --fp32`` trains the ``full`` runs in float32 too (:meth:`RunSpec.in_float32`): the
same runs in another arithmetic, which the results keep apart by each run's config.

:meth:`ExperimentSpec.runs` unrolls a spec into its table of runs, one :class:`RunSpec` row
per (arm, grid value, seed), whose :meth:`RunSpec.config` is a
:class:`~memrl_core.train.TrainConfig`. Runs are named by what they train, not by the
experiment that asks for them, so the Active T-Maze and the layer-scaling experiments share
their GPT (2, 2) runs (trained once).

The T-Maze ``full`` budgets are bent from the paper's (8000 episodes on Passive and 4000 on
Active T-Maze, ``T`` up to 1500 and 500, 10 seeds, on GPUs for days) to about an hour of two
worker processes on a 2-core CPU: fewer episodes (300), short mazes (``T <= 50`` passive,
``T <= 20`` active), 5 seeds instead of 10, and bfloat16 autocast in the updates. The update
ratio stays the paper's 0.25 gradient steps per environment step, the batch its 64 whole
episodes, the learning rate its 3e-4, the epsilon schedule its
``linear(1, 1/T, 0.1 * num_episodes)``.

The paper's ratio gives an episode of ``T`` steps ``T / 4`` updates on ``T``-step sequences, so
the cost of a sweep grows as ``T^2``. The *protocol study* (:data:`PROTOCOL_STUDY`, four specs
``passive-study-*``) measures cheaper schedules for longer mazes at ``T = 50``: a fixed number
of updates per episode (cost linear in ``T``), at four settings of updates per episode, batch,
learning rate and episodes, GPT only, 3 seeds. :data:`PASSIVE_LONG` (``passive-long``) is the
memory sweep at the chosen schedule (8 updates of 32 episodes per episode, learning rate 1e-3,
2000 episodes) up to ``T = 200``, with the GPT's attention logits bounded by QK normalisation
(:data:`GPT_1_QK`): without a bound, the junction step of the runs that stayed at 0.5 put all
its attention on itself and none on the oracle (``experiments.junction``); a soft cap
(:data:`GPT_1_CAPPED`, ``passive-long-cap``) saturates instead and leaves some runs with
uniform attention. :data:`PASSIVE_LONG_CONTINUED` (``passive-long-continued``) trains the
``T = 100`` and ``200`` runs of ``passive-long`` on to twice the episodes, for the seeds where
a run ended below 0.95. :data:`PASSIVE_LONG_FP32` (``passive-long-fp32``) ablates the
arithmetic: the GPT of ``passive-long`` at ``T = 20`` in float32, and
:data:`PASSIVE_LONG_HALF` (``passive-long-half``) the network size: the same GPT with every
width halved; :data:`PASSIVE_LONG_HALF_LR` (``passive-long-half-lr``) runs the latter at the
paper's learning rate at ``T = 100`` and ``200``, and :data:`PASSIVE_LONG_HALF_CONTINUED`
(``passive-long-half-continued``) trains on its runs that ended below 0.95 to twice the
episodes; :data:`PASSIVE_LONG_HALF_TARGET` (``passive-long-half-target``) runs it at
``T = 200`` with the target network's lag per episode at the paper's, and
:data:`PASSIVE_LONG_HALF_UPDATES` (``passive-long-half-updates``) with four times the
updates per episode; :data:`PASSIVE_LONG_HALF_FP32` (``passive-long-half-fp32``) trains its
first 3 seeds at ``T = 200`` in float32, and
:data:`PASSIVE_LONG_HALF_FP32_CONTINUED` (``passive-long-half-fp32-continued``) trains them
on to the paper's 8000 episodes, and :data:`PASSIVE_LONG_HALF_FP32_LR`
(``passive-long-half-fp32-lr``) trains them from the start for 8000 episodes at the paper's
learning rate; :data:`PASSIVE_LONG_HALF_NSTEP` (``passive-long-half-nstep``) trains the GPT of
``passive-long-half`` on its grid with 16-step targets, and
:data:`PASSIVE_LONG_HALF_NSTEP_CONTINUED` trains its runs at ``T = 200`` on to twice the
episodes. :data:`ACTIVE_LONG` and
:data:`ACTIVE_LONG_SCALING` run Active T-Maze at the same protocol, and
:data:`ACTIVE_LONG_LR` (``active-long-lr``) and :data:`ACTIVE_LONG_TAU` (``active-long-tau``)
ablate its learning rate and its target update rate at ``T = 50``;
:data:`ACTIVE_LONG_TAU_CONTINUED` (``active-long-tau-continued``) trains the latter on to twice
the episodes, and :data:`ACTIVE_LONG_FAST_TARGET` (``active-long-fast-target``) doubles the
rate at ``T = 100``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import torch

from memrl_core.agents.common import SequenceAgent
from memrl_core.budget import BUDGETS
from memrl_core.models import ModelConfig
from memrl_core.train import TrainConfig, make_agent, resolve_device, without_bf16

PASSIVE, ACTIVE = "memrl/PassiveTMaze-v0", "memrl/ActiveTMaze-v0"
VISUAL_MATCH, KEY_TO_DOOR = "memrl/PassiveVisualMatch-CHW-v0", "memrl/KeyToDoor-CHW-v0"
HORIZONS = {"Pendulum": 200, "HalfCheetah": 1000}
"""The episode length of each body of the occlusion tasks."""
OCCLUSION_TASKS = {f"memrl/{body}-{part}-v0": f"{body}-{part}"
                   for body in HORIZONS for part in ("P", "V")}
TASK_NAMES = {PASSIVE: "Passive T-Maze", ACTIVE: "Active T-Maze",
              VISUAL_MATCH: "Passive Visual Match", KEY_TO_DOOR: "Key-to-Door",
              **OCCLUSION_TASKS}
"""The name of each task in figures and tables."""
TASK_KEYS = {PASSIVE: "passive", ACTIVE: "active", VISUAL_MATCH: "vm", KEY_TO_DOOR: "ktd",
             **{env: name.lower() for env, name in OCCLUSION_TASKS.items()}}
"""The first word of each task's run ids."""
SWEEPS = ("T", "phase2_len", "env")
CONTEXT = 64  # the paper's context length on the occlusion tasks (App. D.1)


def task_body(env: str) -> str:
    """``"Pendulum"`` for ``memrl/Pendulum-P-v0``; raises ``ValueError`` for other ids."""
    if env not in OCCLUSION_TASKS:
        raise ValueError(f"env must be one of {tuple(OCCLUSION_TASKS)}, got {env!r}")
    return OCCLUSION_TASKS[env].rsplit("-", 1)[0]


@dataclass(frozen=True)
class Arm:
    """One curve of a figure: a sequence model with ``layers`` layers (and ``heads`` heads);
    for GPT, ``attn_cap > 0`` soft-caps its attention logits and ``qk_norm > 0`` bounds them
    by QK normalisation (``CausalSelfAttention``)."""

    encoder: str
    layers: int = 1
    heads: int = 1
    attn_cap: float = 0.0
    qk_norm: float = 0.0

    def model(self) -> ModelConfig:
        """The history encoder of this arm, the paper's sizes otherwise."""
        return ModelConfig(encoder=self.encoder, layers=self.layers, heads=self.heads,
                           attn_cap=self.attn_cap, qk_norm=self.qk_norm)

    @property
    def key(self) -> str:
        """Short name used in run ids, e.g. ``lstm-1l``, ``gpt-2l2h``, ``gpt-1l1h-cap3`` or
        ``gpt-1l1h-qk3``."""
        if self.encoder == "lstm":
            return f"lstm-{self.layers}l"
        bound = (f"-cap{self.attn_cap:g}" if self.attn_cap else "") + \
            (f"-qk{self.qk_norm:g}" if self.qk_norm else "")
        return f"{self.encoder}-{self.layers}l{self.heads}h{bound}"

    @property
    def label(self) -> str:
        """Legend label, e.g. ``LSTM``, ``GPT (2 layers, 2 heads)``, ``GPT (1 layer, 1 head,
        cap 3)`` or ``GPT (1 layer, 1 head, QK-norm 3)``."""
        if self.encoder == "lstm":
            return "LSTM" if self.layers == 1 else f"LSTM ({self.layers} layers)"
        bound = (f", cap {self.attn_cap:g}" if self.attn_cap else "") + \
            (f", QK-norm {self.qk_norm:g}" if self.qk_norm else "")
        return f"GPT ({self.layers} layer{'s' * (self.layers > 1)}, " \
               f"{self.heads} head{'s' * (self.heads > 1)}{bound})"


Pairs = tuple[tuple[str, Any], ...]
"""Settings as a tuple of ``(name, value)`` pairs, so that a frozen spec can hold them."""
_COUNTS = ("eval_every", "eval_episodes", "num_envs", "learning_starts")


@dataclass(frozen=True)
class Budget:
    """How much to run: the ``grid`` of values of the swept variable, the ``seeds``, and each
    run's training budget (the :class:`~memrl_core.train.TrainConfig` fields of the same
    names: a run ends after ``num_episodes`` episodes or ``env_steps`` steps, whichever is
    set). ``env_kwargs`` are env settings held fixed along the grid (the pixel tasks' first
    and last phases); ``per_value`` sets budget fields for one grid value (the occlusion tasks
    differ in their steps and evaluations), ``seeds`` among them (a continuation trains on
    only the seeds that fell short at that value)."""

    grid: tuple[Any, ...]
    seeds: tuple[int, ...]
    eval_every: int
    num_episodes: int = 0
    env_steps: int = 0
    eval_episodes: int = 10
    num_envs: int = 5
    updates_per_step: float = 0.25
    updates_per_episode: float = 0.0
    learning_starts: int = 1
    env_kwargs: Pairs = ()
    per_value: tuple[tuple[Any, Pairs], ...] = ()

    def train(self, value: Any) -> dict[str, Any]:
        """The training-budget fields of the runs at grid value ``value``."""
        fields = {name: getattr(self, name) for name in (
            "num_episodes", "env_steps", "eval_every", "eval_episodes", "num_envs",
            "updates_per_step", "updates_per_episode", "learning_starts")}
        fields.update((k, v) for k, v in self._set_at(value).items() if k != "seeds")
        return fields

    def seeds_at(self, value: Any) -> tuple[int, ...]:
        """The seeds of the runs at grid value ``value``: ``seeds``, unless ``per_value`` sets
        them for it."""
        return tuple(self._set_at(value).get("seeds", self.seeds))

    def _set_at(self, value: Any) -> dict[str, Any]:
        """What ``per_value`` sets at grid value ``value``."""
        return dict(dict(self.per_value).get(value, ()))

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first field out of its range."""
        if not self.grid or not self.seeds:
            raise ValueError(f"a budget needs at least one grid value and one seed, got "
                             f"grid={self.grid}, seeds={self.seeds}")
        if len(set(self.grid)) != len(self.grid) or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"grid and seeds must not repeat, got {self.grid}, {self.seeds}")
        for value, _ in self.per_value:
            if value not in self.grid:
                raise ValueError(f"per_value names {value!r}, which is not in the grid "
                                 f"{self.grid}")
            seeds = self.seeds_at(value)
            if not seeds or len(set(seeds)) != len(seeds):
                raise ValueError(f"{value}: seeds must be at least one and not repeat, got "
                                 f"{seeds}")
        for value in self.grid:
            f = self.train(value)
            where = "" if not self.per_value else f"{value}: "
            for name in _COUNTS:
                if f[name] < 1:
                    raise ValueError(f"{where}{name} must be >= 1, got {f[name]}")
            if f["num_episodes"] < 0 or f["env_steps"] < 0 or \
                    f["num_episodes"] + f["env_steps"] < 1:
                raise ValueError(f"{where}num_episodes or env_steps must be >= 1 (the other "
                                 f">= 0), got {f['num_episodes']} and {f['env_steps']}")
            ups, upe = f["updates_per_step"], f["updates_per_episode"]
            if not (math.isfinite(ups) and math.isfinite(upe)) or ups < 0 or upe < 0 or \
                    ups + upe <= 0:
                raise ValueError(f"{where}updates_per_step or updates_per_episode must be > 0 "
                                 f"(the other >= 0), got {ups} and {upe}")


@dataclass(frozen=True)
class RunSpec:
    """One row of an experiment's table of runs: ``arm`` with ``seed`` at grid value
    ``value`` of the swept variable, whose episodes last ``T`` actions. ``train`` holds the
    run's other :class:`~memrl_core.train.TrainConfig` fields (env, algorithm, budget, agent
    overrides)."""

    experiment: str
    run_id: str
    value: Any
    T: int
    arm: Arm
    seed: int
    budget_name: str
    train: Pairs
    source: RunSpec | None = None
    """The run this one continues (:attr:`ExperimentSpec.continues`), else ``None``."""
    model: Pairs = ()
    """The sequence-model settings (:class:`~memrl_core.models.ModelConfig` fields) that
    replace the arm's (:attr:`ExperimentSpec.model`)."""

    @property
    def env(self) -> str:
        return dict(self.train)["env"]

    def config(self) -> TrainConfig:
        return TrainConfig(**dict(self.train),
                           model=dataclasses.replace(self.arm.model(), **dict(self.model)),
                           seed=self.seed,
                           device="cpu", threads=1)

    def in_float32(self) -> RunSpec:
        """This run (and the run it continues) with bfloat16 autocast off: the same run in
        float32 arithmetic, for a CPU that emulates bfloat16 (``reproduce --fp32``)."""
        train = dict(self.train)
        train["agent"] = without_bf16(train["agent"])
        return dataclasses.replace(self, train=tuple(train.items()),
                                   source=self.source and self.source.in_float32())

    def updates_per_episode(self) -> float:
        """Gradient updates per episode collected: the budget's ``updates_per_episode``, or
        ``updates_per_step`` times the ``T`` steps of an episode."""
        return self.config().updates_for_episode(self.T)

    def cost(self) -> float:
        """A rough relative cost, for scheduling the longest runs first: the run's updates,
        each on sequences of ``T`` steps (or its training context) through ``layers``
        layers, a GPT layer costing about 2.5 LSTM layers (as measured here)."""
        c = self.config()
        updates = (c.num_episodes * self.updates_per_episode() if c.num_episodes
                   else c.env_steps * c.updates_per_step)
        per_layer = 1.0 if self.arm.encoder == "lstm" else 2.5
        return updates * (c.context or self.T) * per_layer * self.arm.layers

    def build_agent(self) -> SequenceAgent:
        """The run's freshly initialised agent (as :func:`~memrl_core.train.train` builds
        it, seeded with the run's seed), to inspect its networks."""
        cfg = self.config()
        horizon = cfg.validate()
        env = gym.make(cfg.env, **cfg.env_kwargs_full())
        torch.manual_seed(cfg.seed)
        agent = make_agent(cfg, env.observation_space, env.action_space, horizon,
                           resolve_device(cfg.device))
        env.close()
        return agent


@dataclass(frozen=True)
class ExperimentSpec:
    """One figure: the task (``env``; ``None`` when the sweep is over tasks), the algorithm,
    the swept variable, the arms, a reference line, and the ``quick``/``full`` budgets.
    ``label`` tags the run ids of a spec whose runs differ from another's with the same
    names (a study setting, an ablated temperature). ``model`` holds sequence-model settings
    (:class:`~memrl_core.models.ModelConfig` fields, e.g. narrower widths) that every arm
    takes in place of the paper's. ``continues`` names the experiment whose
    runs (same arm, grid value and seed, at the same budget's name) this one's continue to a
    larger ``num_episodes`` (:func:`~memrl_core.train.continue_run`)."""

    name: str
    title: str
    sweep: str
    env: str | None
    algo: str
    arms: tuple[Arm, ...]
    quick: Budget
    full: Budget
    reference: float | None
    reference_label: str
    agent: Pairs = field(default=(("bf16", True),))
    label: str = ""
    continues: str = ""
    model: Pairs = ()

    def __post_init__(self) -> None:
        if self.sweep not in SWEEPS:
            raise ValueError(f"sweep must be one of {SWEEPS}, got {self.sweep!r}")
        if (self.env is None) != (self.sweep == "env"):
            raise ValueError("env is the task of a sweep over T or phase2_len, and None for a "
                             f"sweep over env; got env={self.env!r}, sweep={self.sweep!r}")

    @property
    def task(self) -> str:
        """The task's name, e.g. ``Passive T-Maze``."""
        return TASK_NAMES[self.env] if self.env else "-P / -V occlusion tasks"

    def budget(self, name: str) -> Budget:
        if name not in BUDGETS:
            raise ValueError(f"budget must be one of {BUDGETS}, got {name!r}")
        return self.quick if name == "quick" else self.full

    def run(self, budget: str, arm: Arm, value: Any, seed: int) -> RunSpec:
        """The run of ``arm`` with ``seed`` at grid value ``value``, trained with the budget
        ``budget`` (``value`` may lie off its grid: a live run at another ``T``)."""
        b = self.budget(budget)
        agent = dict(self.agent) if budget == "full" else without_bf16(dict(self.agent))
        train: dict[str, Any] = {"algo": self.algo, **b.train(value), "agent": agent}
        if self.sweep == "T":
            env, T, point = self.env, int(value), f"-T{value}"
            train["T"] = T
        elif self.sweep == "phase2_len":
            if value < 1:
                raise ValueError(f"phase2_len must be >= 1, got {value}")
            kwargs = {**dict(b.env_kwargs), "phase2_len": value}
            env, T, point = self.env, kwargs["phase1_len"] + value + kwargs["phase3_len"], \
                f"-p{value}"
            train["env_kwargs"] = kwargs
        else:
            env, T, point = value, HORIZONS[task_body(value)], ""
            train.update(horizon=T, context=CONTEXT)
        tag = f"-{self.label}" if self.label else ""
        run_id = f"{TASK_KEYS[env]}{tag}{point}-{arm.key}-s{seed}"
        source = None
        if self.continues:
            of = get_experiment(self.continues)
            grid = of.budget(budget)
            if arm not in of.arms or value not in grid.grid or \
                    seed not in grid.seeds_at(value):
                raise ValueError(f"{self.name} continues {of.name}, whose {budget} budget has "
                                 f"no run of {arm.key} at {value} with seed {seed}")
            source = of.run(budget, arm, value, seed)
        return RunSpec(self.name, run_id, value, T, arm, seed, budget,
                       tuple({"env": env, **train}.items()), source, self.model)

    def runs(self, budget: str) -> list[RunSpec]:
        """The table of runs at ``budget``: arms x grid x seeds (those of each grid value),
        in that order."""
        b = self.budget(budget)
        b.validate()
        return [self.run(budget, arm, value, seed)
                for arm in self.arms for value in b.grid for seed in b.seeds_at(value)]


def spec_summary(spec: ExperimentSpec, budget: str) -> dict[str, Any]:
    """The budget's numbers as a plain dict (for a chapter's captions): its fields, the
    training budget of each grid value, the episode length ``T`` of each, the number of
    runs and the agent's settings."""
    b = spec.budget(budget)
    return {**dataclasses.asdict(b), "train": {v: b.train(v) for v in b.grid},
            "Ts": tuple(spec.run(budget, spec.arms[0], v, b.seeds_at(v)[0]).T for v in b.grid),
            "runs": len(spec.runs(budget)), "agent": dict(spec.agent)}


# -- the T-Maze sweeps --------------------------------------------------------------------------

LSTM = Arm("lstm")
GPT_1 = Arm("gpt", 1, 1)
GPT_2 = Arm("gpt", 2, 2)
GPT_4 = Arm("gpt", 4, 4)
GPT_1_CAPPED = Arm("gpt", 1, 1, attn_cap=3.0)
"""GPT (1, 1) whose attention logits are soft-capped at 3: no step's weight falls below
``e^-6`` of the largest. The cap saturates where the logits grow far past 3, and then passes
no gradient (``passive-long-cap``)."""
GPT_1_QK = Arm("gpt", 1, 1, qk_norm=3.0)
"""GPT (1, 1) whose attention logits are ``3 cos(q, k)`` (QK normalisation): the same bound
as the cap, ``e^-6``, without its saturation."""
GPT_2_QK = Arm("gpt", 2, 2, qk_norm=3.0)
GPT_4_QK = Arm("gpt", 4, 4, qk_norm=3.0)
SEEDS = (0, 1, 2, 3, 4)
PAPER_AGENT = (("bf16", True),)
"""The paper's DDQN settings (batch 64, learning rate 3e-4: the agent's defaults), in bf16."""
_K8_AGENT = (("batch_size", 32), ("bf16", True), ("lr", 1e-3))
_QUICK = Budget(grid=(10,), seeds=(0,), num_episodes=100, eval_every=5)
_ACTIVE_300 = Budget(grid=(10, 20), seeds=SEEDS, num_episodes=300, eval_every=5)
_MARKOV = "optimal Markovian policy (0.5)"
_GREEDY = "greedy for immediate reward (0.5)"


def _tmaze(name: str, title: str, env: str, arms: tuple[Arm, ...], full: Budget,
           agent: Pairs = PAPER_AGENT, label: str = "", model: Pairs = ()) -> ExperimentSpec:
    """A T-Maze sweep over ``T`` with DDQN, the shared ``quick`` budget and the task's
    reference line (0.5 on both mazes)."""
    return ExperimentSpec(name=name, title=title, sweep="T", env=env, algo="ddqn", arms=arms,
                          quick=_QUICK, full=full, agent=agent, label=label, reference=0.5,
                          reference_label=_MARKOV if env == PASSIVE else _GREEDY, model=model)


def _study(updates_per_episode: float, batch_size: int, lr: float,
           num_episodes: int = 4000) -> ExperimentSpec:
    """One setting of the protocol study: GPT (1, 1) on Passive T-Maze at ``T = 50``,
    ``num_episodes`` episodes (40 evaluations), ``updates_per_episode`` updates of
    ``batch_size`` episodes at learning rate ``lr`` per episode collected, 3 seeds; run ids
    carry the setting."""
    label = f"k{updates_per_episode:g}-b{batch_size}-lr{lr:g}"
    return _tmaze(
        f"passive-study-{label}",
        f"Passive T-Maze, {updates_per_episode:g} update(s) per episode, batch {batch_size}, "
        f"learning rate {lr:g}, {num_episodes} episodes",
        PASSIVE, (GPT_1,),
        Budget(grid=(50,), seeds=(0, 1, 2), num_episodes=num_episodes,
               eval_every=num_episodes // 40, eval_episodes=20, num_envs=10,
               updates_per_episode=updates_per_episode),
        agent=(("batch_size", batch_size), ("bf16", True), ("lr", lr)), label=label)


PROTOCOL_STUDY = (_study(1, 32, 1e-3), _study(1, 64, 1e-3), _study(2, 32, 5e-4),
                  _study(8, 32, 1e-3, num_episodes=2000))
"""Cheaper update schedules for long mazes, measured at ``T = 50`` (module docstring)."""


def _k8(Ts: tuple[int, ...]) -> Budget:
    """The chosen protocol (module docstring) on the grid ``Ts``, 5 seeds."""
    return Budget(grid=Ts, seeds=SEEDS, num_episodes=2000, eval_every=50, eval_episodes=20,
                  num_envs=10, updates_per_episode=8)


PASSIVE_LONG = _tmaze(
    "passive-long",
    "Memory at longer T: Passive T-Maze, 8 updates per episode (paper's Figs. 2 left and 3)",
    PASSIVE, (LSTM, GPT_1_QK), _k8((20, 30, 50, 100, 200)), agent=_K8_AGENT, label="k8")
"""The memory sweep at the protocol the study chose (module docstring): ``T`` up to 200."""
PASSIVE_LONG_CONTINUED = dataclasses.replace(
    _tmaze("passive-long-continued",
           "Passive T-Maze at T = 100 and 200: the seeds of passive-long where a run ended "
           "below 0.95, continued from 2000 to 4000 episodes",
           PASSIVE, (LSTM, GPT_1_QK),
           dataclasses.replace(_k8((100, 200)), seeds=(3, 4), num_episodes=4000,
                               per_value=((200, (("seeds", (0, 1)),)),)),
           agent=_K8_AGENT, label="k8-cont"),
    quick=dataclasses.replace(_QUICK, num_episodes=200), continues="passive-long")
"""The budget test of :data:`PASSIVE_LONG`: its runs at ``T = 100`` and ``200`` of the seeds
where a run of either arm ended below a final success of 0.95 (seeds 3 and 4 at ``T = 100``,
0 and 1 at ``T = 200``; chapter 06 names any such run left out), trained on at the same
protocol, epsilon staying at ``1/T``, to twice the episodes."""
PASSIVE_LONG_RATIO = _tmaze(
    "passive-long-ratio",
    "The paper's update ratio at the episodes of passive-long: Passive T-Maze, 0.25 updates "
    "of 64 episodes per step, learning rate 3e-4, 2000 episodes",
    PASSIVE, (LSTM, GPT_1_QK),
    dataclasses.replace(_k8((20, 30)), updates_per_episode=0.0),  # 0: per step instead
    label="ratio")
"""The ablation of the update schedule of :data:`PASSIVE_LONG`: the same arms, episodes and
evaluations under the paper's DDQN settings (0.25 updates per environment step of batches of
64, learning rate 3e-4), at the two smallest ``T`` of its grid."""
PASSIVE_LONG_CAP = _tmaze(
    "passive-long-cap",
    "The soft cap in place of QK normalisation: Passive T-Maze at the protocol of "
    "passive-long",
    PASSIVE, (GPT_1_CAPPED,), _k8((20, 30, 50)), agent=_K8_AGENT, label="k8")
"""The same sweep with the GPT's logits soft-capped at 3 instead (the ablation of the bound,
up to ``T = 50``)."""
PASSIVE_LONG_FP32 = _tmaze(
    "passive-long-fp32",
    "The arithmetic in float32: Passive T-Maze at the protocol of passive-long, T = 20",
    PASSIVE, (GPT_1_QK,), dataclasses.replace(_k8((20,)), seeds=(0, 1, 2)),
    agent=tuple(without_bf16(dict(_K8_AGENT)).items()), label="k8-fp32")
"""The ablation of bfloat16 autocast in :data:`PASSIVE_LONG`: its GPT at ``T = 20`` in float32,
the arithmetic of its runs trained on a CPU that emulates bfloat16 (``reproduce --fp32``)."""
PASSIVE_LONG_HALF = _tmaze(
    "passive-long-half",
    "Half the paper's widths: Passive T-Maze at the protocol of passive-long, GPT width 64, "
    "embeddings 32 and 32, Q head (128, 128)",
    PASSIVE, (GPT_1_QK,), PASSIVE_LONG.full, agent=_K8_AGENT + (("hidden", (128, 128)),),
    label="k8-half", model=(("hidden_size", 64), ("obs_embed", 32), ("act_embed", 32)))
"""The ablation of the network size of :data:`PASSIVE_LONG`: its GPT with every width halved
(sequence model 128 to 64, observation and action embeddings 64 to 32, Q head (256, 256) to
(128, 128)), a quarter of the trained parameters, on the same grid. An update costs a
fraction as much (``benchmarks/bench_headline.py --only widths`` measures it); the small ``T``
show whether the narrower network learns the same, the long ones whether it learns them in
fewer seconds."""
PASSIVE_LONG_HALF_LR = _tmaze(
    "passive-long-half-lr",
    "The paper's learning rate at half widths: Passive T-Maze at T = 100 and 200, the GPT of "
    "passive-long-half, learning rate 3e-4",
    PASSIVE, (GPT_1_QK,), _k8((100, 200)),
    agent=tuple({**dict(PASSIVE_LONG_HALF.agent), "lr": 3e-4}.items()), label="k8-half-lr3e-4",
    model=PASSIVE_LONG_HALF.model)
"""The ablation of the learning rate of :data:`PASSIVE_LONG_HALF` at its two longest ``T``:
the same GPT, episodes and updates at the paper's learning rate 3e-4 instead of 1e-3. Before
the junction is reached, a step's penalty, ``1/(T-1)``, is the only signal that tells the
corridor's right action from the others; a smaller step leaves less noise in the value
estimates against it, and also learns the walk more slowly (chapter 06 shows which
mattered)."""
PASSIVE_LONG_HALF_CONTINUED = dataclasses.replace(
    _tmaze("passive-long-half-continued",
           "Passive T-Maze at half widths: the runs of passive-long-half that ended below "
           "0.95, continued from 2000 to 4000 episodes",
           PASSIVE, (GPT_1_QK,),
           dataclasses.replace(_k8((50, 100, 200)), num_episodes=4000,
                               per_value=((50, (("seeds", (4,)),)), (100, (("seeds", (3,)),)))),
           agent=PASSIVE_LONG_HALF.agent, label="k8-half-cont", model=PASSIVE_LONG_HALF.model),
    quick=dataclasses.replace(_QUICK, num_episodes=200), continues="passive-long-half")
"""The budget test of :data:`PASSIVE_LONG_HALF`, the cheapest network that solved ``T = 100``:
its runs that ended below a final success of 0.95 (seed 4 at ``T = 50``, seed 3 at
``T = 100``, every seed at ``T = 200``), trained on at the same protocol, epsilon staying at
``1/T``, to twice the episodes. Twice the episodes at ``T = 200`` give epsilon about as many
chances to take each turn at the junction (:func:`~.junction.turn_explorations`) as the
source's 2000 episodes gave at ``T = 100``."""
PAPER_TARGET_LAG = 0.005 * 200 / 4 / 8
"""The target update rate that gives 8 updates per episode at ``T = 200`` the paper's lag of
the target network in episodes: ``tau U`` at the paper's rate 0.005 and ``U = 0.25 T`` updates
per episode is 0.25 an episode, and ``0.25 / 8 = 1/32``."""
PASSIVE_LONG_HALF_TARGET = _tmaze(
    "passive-long-half-target",
    "The paper's target lag per episode at half widths: Passive T-Maze at T = 200, the GPT of "
    "passive-long-half, target update rate 1/32",
    PASSIVE, (GPT_1_QK,), _k8((200,)),
    agent=PASSIVE_LONG_HALF.agent + (("tau", PAPER_TARGET_LAG),), label="k8-half-tau1-32",
    model=PASSIVE_LONG_HALF.model)
"""The ablation of the target update rate of :data:`PASSIVE_LONG_HALF` at ``T = 200``. The
final reward reaches the value of a step ``k`` steps before the junction through ``k`` lags
of the target network (:func:`~.results.travel_episodes`): at the protocol's 8 updates per
episode and the paper's rate 0.005 that takes about 5000 episodes at ``T = 200``, at the
paper's ratio (50 updates per episode there) 800. Until it arrives, the corridor's right
action leads the others by no more than a step's penalty, ``1/(T - 1)``. At the rate
:data:`PAPER_TARGET_LAG` the travel takes the paper's 800 episodes."""
PASSIVE_LONG_HALF_UPDATES = _tmaze(
    "passive-long-half-updates",
    "Four times the updates at half widths: Passive T-Maze at T = 200, the GPT of "
    "passive-long-half, 32 updates per episode",
    PASSIVE, (GPT_1_QK,), dataclasses.replace(_k8((200,)), updates_per_episode=32),
    agent=PASSIVE_LONG_HALF.agent, label="k32-half", model=PASSIVE_LONG_HALF.model)
"""The ablation of the number of updates of :data:`PASSIVE_LONG_HALF` at ``T = 200``: 32
updates per episode instead of 8, at the paper's target update rate 0.005, so that the
final reward travels to the corridor's first step in about 1250 episodes
(:func:`~.results.travel_episodes`) instead of 5000. The paper's ratio makes 50 updates an
episode there (400 000 in 8000 episodes); this run makes 64 000 in 2000. Where
:data:`PASSIVE_LONG_HALF_TARGET` shortens the lag by a faster target at the same updates,
this one shortens it by more updates at the same target rate."""
PASSIVE_LONG_HALF_FP32 = _tmaze(
    "passive-long-half-fp32",
    "The arithmetic at the longest maze: Passive T-Maze at T = 200, the GPT of "
    "passive-long-half in float32",
    PASSIVE, (GPT_1_QK,), dataclasses.replace(_k8((200,)), seeds=(0, 1, 2)),
    agent=tuple(without_bf16(dict(PASSIVE_LONG_HALF.agent)).items()), label="k8-half-fp32",
    model=PASSIVE_LONG_HALF.model)
"""The ablation of bfloat16 autocast in :data:`PASSIVE_LONG_HALF` where its runs fall short,
at ``T = 200``: its first 3 seeds in float32. :data:`PASSIVE_LONG_FP32` compares the two
arithmetics at ``T = 20``, where the goal's share of the junction's attention, about ``1/T``
at the start, is ten times larger; bfloat16 keeps 8 significant bits, so a share of
``1/200`` is close to the rounding of the sums it sits in."""
PASSIVE_LONG_HALF_FP32_CONTINUED = dataclasses.replace(
    _tmaze("passive-long-half-fp32-continued",
           "The paper's episodes at the longest maze: the runs of passive-long-half-fp32 "
           "continued from 2000 to 8000 episodes",
           PASSIVE, (GPT_1_QK,), dataclasses.replace(PASSIVE_LONG_HALF_FP32.full,
                                                     num_episodes=8000),
           agent=PASSIVE_LONG_HALF_FP32.agent, label="k8-half-fp32-cont",
           model=PASSIVE_LONG_HALF.model),
    quick=dataclasses.replace(_QUICK, num_episodes=200), continues="passive-long-half-fp32")
"""The budget test at the paper's episodes (Table 5: 8000 for Passive T-Maze): the runs of
:data:`PASSIVE_LONG_HALF_FP32`, all of which ended below 0.95 at ``T = 200``, trained on at the
same protocol, epsilon staying at ``1/T``, to four times their episodes. The paper's epsilon
decays over its first 800 episodes; here it decayed over the source's first 200."""
PASSIVE_LONG_HALF_FP32_LR = _tmaze(
    "passive-long-half-fp32-lr",
    "The paper's learning rate and episodes at the longest maze: Passive T-Maze at T = 200, "
    "the GPT of passive-long-half-fp32 at learning rate 3e-4 for 8000 episodes",
    PASSIVE, (GPT_1_QK,), dataclasses.replace(PASSIVE_LONG_HALF_FP32.full, num_episodes=8000),
    agent=tuple({**dict(PASSIVE_LONG_HALF_FP32.agent), "lr": 3e-4}.items()),
    label="k8-half-fp32-lr3e-4-e8k", model=PASSIVE_LONG_HALF.model)
"""The runs of :data:`PASSIVE_LONG_HALF_FP32_CONTINUED` solved ``T = 200`` within the paper's
8000 episodes and fell back while the final reward's value was still travelling down the
corridor; this sweep trains the same float32 GPT from the start at the paper's learning rate
3e-4 (Table 4) for the paper's 8000 episodes (Table 5), so that each update moves the corridor's
values less while they travel. Epsilon decays over a tenth of the episodes, as in the paper:
over 800, where the continued runs' decayed over their sources' first 200."""
NSTEP = 16
"""The ``n`` of the ``n``-step targets of :data:`PASSIVE_LONG_HALF_NSTEP`."""
PASSIVE_LONG_HALF_NSTEP = _tmaze(
    "passive-long-half-nstep",
    f"{NSTEP}-step targets at half widths: Passive T-Maze at the protocol of "
    f"passive-long-half, DDQN with {NSTEP}-step returns",
    PASSIVE, (GPT_1_QK,), PASSIVE_LONG_HALF.full,
    agent=PASSIVE_LONG_HALF.agent + (("n_step", NSTEP),), label=f"k8-half-n{NSTEP}",
    model=PASSIVE_LONG_HALF.model)
"""The value-travel lever of :data:`PASSIVE_LONG_HALF`: the same GPT, grid, episodes and
updates, with DDQN's one-step target replaced by the :data:`NSTEP`-step return
(:mod:`memrl_core.agents.ddqn`). The final reward then crosses the corridor of ``T = 200`` in
about ``200 / 16`` lags of the target network instead of 200 (:func:`~.results.travel_episodes`):
about 300 episodes at 8 updates per episode, where one-step targets need 5000. The junction's
turn is the episode's last action, so its target is the final reward alone, whatever ``n``:
the memory the maze tests is the same; only how fast the corridor learns that the walk leads
somewhere changes. The small ``T`` of the grid, beside :data:`PASSIVE_LONG_HALF`'s, are the
ablation of the deviation."""
PASSIVE_LONG_HALF_NSTEP_CONTINUED = dataclasses.replace(
    _tmaze("passive-long-half-nstep-continued",
           f"Passive T-Maze at T = 200 with {NSTEP}-step targets: the runs of "
           "passive-long-half-nstep continued from 2000 to 4000 episodes",
           PASSIVE, (GPT_1_QK,), dataclasses.replace(_k8((200,)), num_episodes=4000),
           agent=PASSIVE_LONG_HALF_NSTEP.agent, label=f"k8-half-n{NSTEP}-cont",
           model=PASSIVE_LONG_HALF.model),
    quick=dataclasses.replace(_QUICK, num_episodes=200), continues="passive-long-half-nstep")
"""The budget test of :data:`PASSIVE_LONG_HALF_NSTEP` at ``T = 200``: its runs there trained on
at the same protocol, epsilon staying at ``1/T``, to twice the episodes, as
:data:`PASSIVE_LONG_HALF_CONTINUED` trains the one-step runs. The two continuations differ in
the target alone: where a one-step run that found the memory can lose it while the final
reward's value travels down the corridor, these show whether a short travel keeps it."""
ACTIVE_LONG = _tmaze(
    "active-long",
    "Credit assignment at longer T: Active T-Maze, 8 updates per episode (paper's Fig. 4 "
    "left)",
    ACTIVE, (LSTM, GPT_2_QK), _k8((20, 30, 50, 100)), agent=_K8_AGENT, label="k8")
"""The credit-assignment sweep at the same protocol, on the ``T`` it shares with
:data:`PASSIVE_LONG` up to 100: the decoupling figure compares the two at the same ``T``."""
ACTIVE_LONG_SCALING = _tmaze(
    "active-long-scaling",
    "Layers and heads at the same protocol: GPT (1,1), (2,2), (4,4) with QK-norm on Active "
    "T-Maze (paper's Fig. 5)",
    ACTIVE, (GPT_1_QK, GPT_2_QK, GPT_4_QK), _k8((20, 30)), agent=_K8_AGENT, label="k8")
"""The layer-scaling arms at two ``T`` of :data:`ACTIVE_LONG` (its GPT (2, 2) runs are
shared)."""
ACTIVE_LONG_LR = _tmaze(
    "active-long-lr",
    "The paper's learning rate at the protocol of active-long: Active T-Maze at T = 50, "
    "learning rate 3e-4",
    ACTIVE, (LSTM, GPT_2_QK), _k8((50,)),
    agent=(("batch_size", 32), ("bf16", True), ("lr", 3e-4)), label="k8-lr3e-4")
"""The ablation of the learning rate of :data:`ACTIVE_LONG` at ``T = 50``, where its GPT's
value estimates drift up late in training and its greedy policy stops walking the corridor:
the same arms, episodes and updates at the paper's learning rate 3e-4."""
ACTIVE_LONG_TAU = _tmaze(
    "active-long-tau",
    "A slower target network at the protocol of active-long: Active T-Maze at T = 50, "
    "target update rate 0.001",
    ACTIVE, (GPT_2_QK,), dataclasses.replace(_k8((50,)), seeds=(0, 1, 2)),
    agent=_K8_AGENT + (("tau", 1e-3),), label="k8-tau1e-3")
"""The ablation of the target update rate of :data:`ACTIVE_LONG` at ``T = 50``: its GPT, 3
seeds, with the Polyak rate ``tau`` at 0.001 instead of the paper's 0.005, so that the
bootstrapped targets follow the online network five times more slowly."""
ACTIVE_LONG_FAST_TARGET = _tmaze(
    "active-long-fast-target",
    "A faster target network at the protocol of active-long: Active T-Maze at T = 100, "
    "target update rate 0.01",
    ACTIVE, (LSTM, GPT_2_QK), _k8((100,)), agent=_K8_AGENT + (("tau", 1e-2),),
    label="k8-tau1e-2")
"""The other side of :data:`ACTIVE_LONG_TAU`, at ``T = 100``: at the protocol's rate 0.005 and
8 updates per episode the last reward takes about 2475 episodes to reach the first step
through the target network (:func:`~.results.travel_episodes`), more than the 2000 that a
run trains; at twice the rate it takes half as many. Both arms, 5 seeds."""
ACTIVE_LONG_TAU_CONTINUED = dataclasses.replace(
    _tmaze("active-long-tau-continued",
           "The slower target network trained on: the runs of active-long-tau continued from "
           "2000 to 4000 episodes",
           ACTIVE, (GPT_2_QK,), dataclasses.replace(ACTIVE_LONG_TAU.full, num_episodes=4000),
           agent=ACTIVE_LONG_TAU.agent, label="k8-tau1e-3-cont"),
    quick=dataclasses.replace(_QUICK, num_episodes=200), continues="active-long-tau")
"""The budget test of :data:`ACTIVE_LONG_TAU`: its 3 runs trained on at the same protocol,
epsilon staying at ``1/T``, to twice the episodes, to see whether the final reward reaches the
first step once the targets move slowly enough to stay in the range of the returns."""


# -- the pixel tasks (settings explained in :mod:`.pixel`) --------------------------------------

ALPHA = 0.01  # the entropy temperature of the pixel experiments (paper's Table 4: 0.1)


def _pixel_agent(alpha: float = ALPHA) -> Pairs:
    """The SAC-Discrete settings of the pixel runs, at temperature ``alpha``."""
    return (("bf16", True), ("batch_size", 32), ("lr", 1e-3), ("alpha", alpha))


def _pixel_budget(phase2_lens: tuple[int, ...], seeds: tuple[int, ...], num_episodes: int,
                  eval_every: int, eval_episodes: int, phase1_len: int,
                  phase3_len: int) -> Budget:
    """A pixel-task budget: the grid of phase-2 lengths between fixed first and last
    phases, 8 episodes collected together, the paper's 0.25 updates per step."""
    return Budget(grid=phase2_lens, seeds=seeds, num_episodes=num_episodes,
                  eval_every=eval_every, eval_episodes=eval_episodes, num_envs=8,
                  env_kwargs=(("phase1_len", phase1_len), ("phase3_len", phase3_len)))


def _pixel(name: str, title: str, env: str, quick: Budget, full: Budget,
           alpha: float = ALPHA) -> ExperimentSpec:
    """A pixel-task sweep over the phase-2 length with SAC-Discrete; a run at another
    temperature than :data:`ALPHA` carries it in its id (``vm-alpha0.1-p5-gpt-1l1h-s0``)."""
    vm = env == VISUAL_MATCH
    return ExperimentSpec(
        name=name, title=title, sweep="phase2_len", env=env, algo="sac_discrete",
        arms=(LSTM, GPT_1), quick=quick, full=full, agent=_pixel_agent(alpha),
        label="" if alpha == ALPHA else f"alpha{alpha:g}",
        reference=1 / 3 if vm else 0.0,
        reference_label="optimal Markovian policy (1/3)" if vm
        else "greedy for immediate reward (0)")


_VM_QUICK = _pixel_budget((5,), (0,), 24, 8, 8, phase1_len=2, phase3_len=9)
_KTD_QUICK = _pixel_budget((5,), (0,), 24, 8, 8, phase1_len=8, phase3_len=3)


# -- the occlusion tasks (settings explained in :mod:`.occlusion`) ------------------------------

OCCLUSION_BATCH = 32  # sequences per update (paper: 64)
OCCLUSION_LR = 1e-3  # Adam learning rate (paper: 3e-4)
OCCLUSION_UPDATES_PER_STEP = 0.5  # gradient updates per environment step
OCCLUSION_ARMS = (LSTM, GPT_1)


def _steps(env_steps: int, eval_every: int, num_envs: int) -> Pairs:
    """An occlusion task's budget: ``env_steps`` per run, ``num_envs`` episodes collected
    together (learning starts after the first round), an evaluation every ``eval_every``
    episodes."""
    return (("env_steps", env_steps), ("eval_every", eval_every), ("num_envs", num_envs),
            ("learning_starts", num_envs))


_PENDULUM_P, _PENDULUM_V, _CHEETAH_P = (
    "memrl/Pendulum-P-v0", "memrl/Pendulum-V-v0", "memrl/HalfCheetah-P-v0")
OCCLUSION = ExperimentSpec(
    name="occlusion",
    title="Short-term memory: -P / -V occlusion tasks, TD3 with LSTM or GPT (paper's Sec. 5.3)",
    sweep="env", env=None, algo="td3_context", arms=OCCLUSION_ARMS,
    quick=Budget(grid=(_PENDULUM_P,), seeds=(0,), eval_every=2, eval_episodes=2,
                 updates_per_step=OCCLUSION_UPDATES_PER_STEP / 4,  # 50 updates per run
                 per_value=((_PENDULUM_P, _steps(400, 2, 2)),)),
    full=Budget(grid=(_PENDULUM_P, _PENDULUM_V, _CHEETAH_P), seeds=(0, 1, 2), eval_every=4,
                eval_episodes=5, updates_per_step=OCCLUSION_UPDATES_PER_STEP,
                per_value=((_PENDULUM_P, _steps(20000, 4, 4)),
                           (_PENDULUM_V, _steps(20000, 4, 4)),
                           (_CHEETAH_P, _steps(6000, 1, 1)))),
    agent=(("bf16", True), ("batch_size", OCCLUSION_BATCH), ("lr", OCCLUSION_LR),
           ("context", CONTEXT)),
    reference=None, reference_label="random policy")


EXPERIMENTS: dict[str, ExperimentSpec] = {s.name: s for s in (
    _tmaze("passive-tmaze", "Memory: Passive T-Maze (paper's Fig. 2 left and Fig. 3)",
           PASSIVE, (LSTM, GPT_1),
           Budget(grid=(10, 20, 30, 50), seeds=SEEDS, num_episodes=300, eval_every=5)),
    _tmaze("active-tmaze", "Credit assignment: Active T-Maze (paper's Fig. 4 left)", ACTIVE,
           (LSTM, GPT_2), _ACTIVE_300),
    _tmaze("active-scaling",
           "Layers and heads: GPT (1,1), (2,2), (4,4) on Active T-Maze (paper's Fig. 5)",
           ACTIVE, (GPT_1, GPT_2, GPT_4), _ACTIVE_300),
    *PROTOCOL_STUDY,
    PASSIVE_LONG,
    PASSIVE_LONG_CONTINUED,
    PASSIVE_LONG_CAP,
    PASSIVE_LONG_RATIO,
    PASSIVE_LONG_FP32,
    PASSIVE_LONG_HALF,
    PASSIVE_LONG_HALF_LR,
    PASSIVE_LONG_HALF_CONTINUED,
    PASSIVE_LONG_HALF_TARGET,
    PASSIVE_LONG_HALF_UPDATES,
    PASSIVE_LONG_HALF_FP32,
    PASSIVE_LONG_HALF_FP32_CONTINUED,
    PASSIVE_LONG_HALF_FP32_LR,
    PASSIVE_LONG_HALF_NSTEP,
    PASSIVE_LONG_HALF_NSTEP_CONTINUED,
    ACTIVE_LONG,
    ACTIVE_LONG_SCALING,
    ACTIVE_LONG_LR,
    ACTIVE_LONG_TAU,
    ACTIVE_LONG_TAU_CONTINUED,
    ACTIVE_LONG_FAST_TARGET,
    _pixel("visual-match",
           "Memory with pixels: Passive Visual Match (paper's Sec. 5.1, pixel-task figure)",
           VISUAL_MATCH, _VM_QUICK,
           _pixel_budget((5, 10), (0, 1, 2), 3000, 250, 40, phase1_len=2, phase3_len=9)),
    _pixel("visual-match-temperature",
           "Passive Visual Match at the paper's temperature 0.1 (our ablation of 0.01)",
           VISUAL_MATCH, _VM_QUICK,
           _pixel_budget((5,), (0, 1, 2), 3000, 250, 40, phase1_len=2, phase3_len=9),
           alpha=0.1),
    _pixel("key-to-door", "Credit assignment with pixels: Key-to-Door (paper's Fig. 4 right)",
           KEY_TO_DOOR, _KTD_QUICK,
           _pixel_budget((5, 10), (0, 1, 2), 3000, 250, 40, phase1_len=8, phase3_len=3)),
    OCCLUSION,
)}


def get_experiment(name: str) -> ExperimentSpec:
    """The spec named ``name``; raises ``ValueError`` listing the known names."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment must be one of {tuple(EXPERIMENTS)}, got {name!r}")
    return EXPERIMENTS[name]
