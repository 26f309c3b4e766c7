"""Results of an experiment on disk, and the paper's summary statistics of them.

Layout (committed for the ``full`` budget; ``quick`` results go under the ignored ``runs/``)::

    results/<experiment>/<run-id>.csv   one row per evaluation: RESULT_COLUMNS, then the losses
    results/<experiment>/runs.json      {"experiment", "budget", "spec", "runs": {run-id: meta},
                                         "total_wall_s", "total_cpu_s"}

where each run's ``meta`` holds its config, seed, versions, hardware, ``wall_s`` (training wall
time, from the run's log; it survives interruptions) and ``cpu_s`` (its process CPU time, kept
at each checkpoint as well; a run whose calls were killed before that count was kept holds only
the CPU of the calls that returned).

The protocol of the paper (App. D, "Plotting details"): the **final performance** of a run is
the mean of its evaluations during the last 5% of its interactions, i.e. the rows whose
``env_steps >= 0.95 * env_steps_total`` (:func:`final_performance`); a figure shows the mean over
seeds and its 95% confidence interval (:func:`memrl_core.stats.mean_ci95`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from memrl_core.agents.common import RLConfig
from memrl_core.experiments.specs import Arm, ExperimentSpec, get_experiment
from memrl_core.models import ModelConfig
from memrl_core.models.history import PAPER_EMBED
from memrl_core.stats import mean_ci95
from memrl_core.train import TrainConfig, atomic_write, read_json, same_run

REPO_ROOT = Path(__file__).resolve().parents[2]
RESULTS_ROOT = REPO_ROOT / "results"
WORK_ROOT = REPO_ROOT / "runs"
ID_COLUMNS = ("env", "T", "encoder", "layers", "heads", "seed")
RESULT_COLUMNS = (*ID_COLUMNS, "env_steps", "episodes", "updates", "eval_return",
                  "eval_success", "train_return", "wall_s")
METRICS = ("eval_success", "eval_return")
FINAL_FRACTION = 0.05


def results_dir(experiment: str, budget: str, root: Path | None = None) -> Path:
    """``results/<experiment>`` for ``full``; ``runs/results-quick/<experiment>`` for ``quick``."""
    if root is not None:
        return Path(root) / experiment
    if budget == "full":
        return RESULTS_ROOT / experiment
    return WORK_ROOT / "results-quick" / experiment


@dataclass
class RunResult:
    """One run's evaluations: ``log[column]`` is an array over the evaluation rows. ``value``
    is the run's value of the spec's swept variable (``T``, the phase-2 length, the task),
    ``T`` its episode length."""

    run_id: str
    arm: Arm
    value: Any
    T: int
    seed: int
    log: dict[str, np.ndarray]
    meta: dict[str, Any]


@dataclass
class ExperimentResults:
    """All finished runs of one experiment at one budget."""

    spec: ExperimentSpec
    budget: str
    runs: list[RunResult]
    meta: dict[str, Any]

    def select(self, arm: Arm, value: Any) -> list[RunResult]:
        """The runs of ``arm`` at grid value ``value`` (on the T-Mazes: ``T``), in seed
        order."""
        return sorted((r for r in self.runs if r.arm == arm and r.value == value),
                      key=lambda r: r.seed)

    @property
    def grid(self) -> list[Any]:
        """The grid values that have runs, in the order of the budget's grid (values off the
        grid after them, sorted)."""
        have = {r.value for r in self.runs}
        grid = self.spec.budget(self.budget).grid
        return [v for v in grid if v in have] + sorted(have - set(grid))

    @property
    def Ts(self) -> list[int]:
        """The episode lengths that have runs, in increasing order."""
        return sorted({r.T for r in self.runs})


def final_performance(log: dict[str, np.ndarray], metric: str,
                      fraction: float = FINAL_FRACTION) -> float:
    """Mean of ``log[metric]`` over the evaluations in the last ``fraction`` of the
    interactions: rows with ``env_steps >= (1 - fraction) * max(env_steps)`` (paper, App. D)."""
    return float(np.mean(np.asarray(log[metric], dtype=float)[final_rows(log, fraction)]))


def final_rows(log: dict[str, np.ndarray], fraction: float = FINAL_FRACTION) -> np.ndarray:
    """Which evaluation rows :func:`final_performance` averages: those with ``env_steps >=
    (1 - fraction) * max(env_steps)``."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    steps = np.asarray(log["env_steps"], dtype=float)
    if steps.size == 0:
        raise ValueError("the log has no evaluation rows")
    return steps >= (1.0 - fraction) * steps.max()


def final_table(results: ExperimentResults, metric: str = "eval_success") -> list[dict[str, Any]]:
    """One row per (arm, grid value): ``arm, value, T, n`` (seeds), ``mean``, ``ci95``
    (half-width) and the per-seed ``values`` of the final performance in ``metric``."""
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}, got {metric!r}")
    rows = []
    for arm in results.spec.arms:
        for value in results.grid:
            runs = results.select(arm, value)
            if not runs:
                continue
            values = [final_performance(r.log, metric) for r in runs]
            mean, half = mean_ci95(values)
            rows.append({"arm": arm, "value": value, "T": runs[0].T, "n": len(values),
                         "mean": float(mean),
                         "ci95": float(half), "values": values})
    return rows


def count_solved(runs: Sequence[RunResult], solved: float = 0.95) -> int:
    """How many of ``runs`` end at a final success (:func:`milestones`) of ``solved`` or
    more."""
    return sum(milestones(r)["final"] >= solved for r in runs)


def milestones(run: RunResult, solved: float = 0.95) -> dict[str, Any]:
    """When the greedy policy of a Passive T-Maze run first reached the junction, first
    walked the corridor to a goal, and first solved the task, which needs memory as well.

    ``reaches``: the episode of the first evaluation with a mean return of 0 or more (every
    step of the corridor that does not step right costs ``1 / (T - 1)``, and only the last
    reward is positive: every episode walked to ``J`` and took the last action there);
    ``walks``: of the first with a success above 0 (to end on a goal the agent must step
    right at each of the ``T - 1`` corridor steps, then turn); ``solves``: of the
    first at ``solved`` or more (a guess at the junction ends on the goal half of the time, so
    19 of 20 episodes by chance has probability ``21 / 2^20``, about 2e-5); ``None`` where the
    run never did. With ``seed``, ``final`` (the final success) and ``episodes`` (the run's
    last)."""
    if not 0.5 < solved <= 1.0:
        raise ValueError(f"solved must be in (0.5, 1], got {solved}")
    success, episodes = run.log["eval_success"], run.log["episodes"]

    def first(hit: np.ndarray) -> int | None:
        return int(episodes[np.argmax(hit)]) if hit.any() else None

    return {"seed": run.seed, "reaches": first(run.log["eval_return"] >= 0.0),
            "walks": first(success > 0), "solves": first(success >= solved),
            "final": final_performance(run.log, "eval_success"),
            "episodes": int(episodes.max())}


def solved_spells(run: RunResult, solved: float = 0.95) -> list[tuple[int, int]]:
    """The spells in which a run held the task solved: each longest stretch of consecutive
    evaluations at a success of ``solved`` or more, as the episodes of its first and last
    evaluation, in order. A run that solves the task and keeps it has one spell, ending at its
    last evaluation; a run that solves it and loses it again has a spell that ends before."""
    if not 0.5 < solved <= 1.0:
        raise ValueError(f"solved must be in (0.5, 1], got {solved}")
    hit = (np.asarray(run.log["eval_success"], dtype=float) >= solved).astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, hit, 0]))  # where a spell starts, then ends
    episodes = run.log["episodes"]
    return [(int(episodes[a]), int(episodes[b - 1])) for a, b in zip(edges[::2], edges[1::2],
                                                                      strict=True)]


def q_bound(T: int, gamma: float) -> float:
    """The largest mean of ``Q(h_t, a_t)`` over the ``T`` steps of a T-Maze episode that any
    policy can have. Every reward is at most 0 but the last, ``r_T <= 1``, so
    ``Q(h_t, a_t) <= gamma^(T - t)``, and the mean over ``t = 1..T`` is at most
    ``(1 - gamma^T) / (T (1 - gamma))`` (1 at ``gamma = 1``). The optimal policy of Passive
    T-Maze reaches it."""
    if T < 1 or not 0.0 <= gamma <= 1.0:
        raise ValueError(f"T must be >= 1 and gamma in [0, 1], got T={T}, gamma={gamma}")
    return 1.0 if gamma == 1.0 else (1.0 - gamma**T) / (T * (1.0 - gamma))


def travel_episodes(T: int, tau: float, updates_per_episode: float, n_step: int = 1) -> float:
    """The episodes that the reward at the last of ``T`` steps takes to reach the value of
    the first step through the bootstrapped targets, when the trained network fits its
    targets at once. The target of step ``t``, ``r_t + gamma Q'(h_{t+1}, .)``, reads the
    target network, which follows the trained one by Polyak averaging at rate ``tau``: a
    change of the trained values reaches it after ``1 / tau`` updates on average (the mean
    of a geometric lag). The first step's value lies ``T - 1`` such lags behind the last
    reward: ``(T - 1) / tau`` updates, ``(T - 1) / (tau U)`` episodes at ``U`` updates per
    episode. With ``n_step``-step targets a lag carries the reward ``n`` steps, and the steps
    within ``n`` of the end read it directly: ``ceil(T / n) - 1`` lags. A time scale, not a
    bound: a network that generalises across steps can carry the reward back faster, and one
    that fits slowly, slower."""
    if T < 1 or not 0.0 < tau <= 1.0 or not updates_per_episode > 0 or n_step < 1:
        raise ValueError(f"T must be >= 1, tau in (0, 1], updates_per_episode > 0 and n_step "
                         f">= 1, got T={T}, tau={tau}, updates_per_episode="
                         f"{updates_per_episode}, n_step={n_step}")
    return (math.ceil(T / n_step) - 1) / (tau * updates_per_episode)


def run_bound(run: RunResult) -> float:
    """The :func:`q_bound` of a T-Maze run: at its ``T`` and the discount of its config."""
    return q_bound(run.T, TrainConfig.from_json(run.meta["config"]).agent_config().gamma)


def overestimate(run: RunResult) -> dict[str, Any] | None:
    """Where the mean ``Q(h_t, a_t)`` that a T-Maze run logs (over the replayed steps of its
    update batches) first rose above :func:`q_bound`: no policy's values average that high,
    so the estimates had diverged. ``None`` if it never did; else ``episode`` (the first
    evaluation above it), ``q_max`` (the highest logged), ``bound`` and ``return_final``
    (the final greedy return)."""
    bound = run_bound(run)
    q = np.asarray(run.log["q_mean"], dtype=float)
    above = np.nan_to_num(q, nan=-np.inf) > bound
    if not above.any():
        return None
    return {"episode": int(run.log["episodes"][np.argmax(above)]), "q_max": float(np.nanmax(q)),
            "bound": bound, "return_final": float(run.log["eval_return"][-1])}


def peak(run: RunResult, fraction: float = FINAL_FRACTION) -> dict[str, Any]:
    """The best stretch of a T-Maze run beside its end. The final performance averages the
    evaluations of the last ``fraction`` of the interactions (:func:`final_performance`);
    ``success`` is the best mean success over any as many consecutive evaluations, and
    ``episode`` the last episode of that stretch. ``q`` and ``q_final`` are the mean logged
    ``Q(h_t, a_t)`` over that stretch and over the final one, ``bound`` their
    :func:`q_bound`, ``final`` the final success."""
    n = int(np.sum(final_rows(run.log, fraction)))  # the final stretch: the last n rows
    window = np.ones(n) / n
    means = np.convolve(np.asarray(run.log["eval_success"], dtype=float), window, "valid")
    best = int(np.argmax(means))
    q = np.convolve(np.asarray(run.log["q_mean"], dtype=float), window, "valid")
    return {"success": float(means[best]), "episode": int(run.log["episodes"][best + n - 1]),
            "q": float(q[best]), "q_final": float(q[-1]), "bound": run_bound(run),
            "final": final_performance(run.log, "eval_success", fraction)}


def score(results: ExperimentResults, threshold: float = 0.9) -> dict[str, float]:
    """The experiment's score per arm: the fraction of its grid values that the arm *solves*,
    i.e. whose mean final success rate over seeds is at least ``threshold``."""
    if not 0.0 <= threshold <= 1.0:
        raise ValueError(f"threshold must be in [0, 1], got {threshold}")
    out: dict[str, float] = {}
    table = final_table(results, "eval_success")
    for arm in results.spec.arms:
        rows = [row for row in table if row["arm"] == arm]
        if rows:
            out[arm.label] = sum(row["mean"] >= threshold for row in rows) / len(rows)
    return out


def write_run_csv(path: Path, run_id_fields: dict[str, Any], rows: list[dict[str, float]]) -> None:
    """Write one run's log rows, prefixed with its identifying columns (``ID_COLUMNS``), whole
    or not at all (:func:`~memrl_core.train.atomic_write`)."""
    metric_cols = [k for k in rows[0] if k not in RESULT_COLUMNS]
    cols = [*RESULT_COLUMNS, *metric_cols]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols)
            w.writeheader()
            for row in rows:
                w.writerow({**run_id_fields, **{k: repr(float(row[k])) for k in cols
                                                if k not in ID_COLUMNS}})

    atomic_write(path, write)


def read_run_csv(path: Path) -> dict[str, np.ndarray]:
    """The numeric columns of a run's CSV as arrays (``env`` and ``encoder`` dropped)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path} has no evaluation rows")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]
            if k not in ("env", "encoder")}


def read_runs_meta(experiment: str, budget: str,
                   root: Path | None = None) -> tuple[Path, dict[str, Any]]:
    """The results folder of ``experiment`` at ``budget`` and its parsed ``runs.json``; raises
    ``FileNotFoundError`` (saying which ``reproduce`` command makes it) if there is none."""
    folder = results_dir(experiment, budget, root)
    meta_path = folder / "runs.json"
    if not meta_path.exists():
        raise FileNotFoundError(f"no results at {folder}: run `python -m memrl_core reproduce "
                                f"{experiment} --budget {budget}` first")
    return folder, read_json(meta_path)


def load_results(experiment: str, budget: str = "full",
                 root: Path | None = None) -> ExperimentResults:
    """Read the runs of the spec's sweep (:meth:`ExperimentSpec.runs` at the budget of
    ``runs.json``) that ``runs.json`` holds *with the config the spec gives them today* (in
    bfloat16 or in float32: :func:`~memrl_core.train.same_run`), and their CSVs. A run left
    by another grid or another config (a sweep being re-run at a new budget, cut short) is
    not read. Raises ``FileNotFoundError`` if the experiment has no
    results there yet (run ``python -m memrl_core reproduce``)."""
    spec = get_experiment(experiment)
    spec.budget(budget)  # a bad budget name: ValueError before any file is read
    folder, meta = read_runs_meta(experiment, budget, root)
    runs = []
    for run in spec.runs(meta["budget"]):
        m = meta["runs"].get(run.run_id)
        if m is not None and same_run(m["config"], run.config()):
            runs.append(RunResult(run.run_id, run.arm, run.value, run.T, run.seed,
                                  read_run_csv(folder / f"{run.run_id}.csv"), m))
    return ExperimentResults(spec, meta["budget"], runs, meta)


def with_continuations(base: ExperimentResults, more: ExperimentResults) -> ExperimentResults:
    """``base`` with each run that a run of ``more`` continues (its ``meta["continues"]``)
    replaced by that continuation: the sweep of ``base`` where every run that ``more`` trained
    on ends at its larger budget. Raises ``ValueError`` if ``more`` does not continue
    ``base``'s experiment, or if a continuation's log does not begin with the log of the run
    in ``base`` that it continues: its source was trained again (on another kind of CPU the
    same seed rounds differently and parts within a few hundred updates), and ``base`` holds
    the other training; :func:`~.runner.refresh` rewrites ``base`` from the run folders that
    were continued."""
    if more.spec.continues != base.spec.name:
        raise ValueError(f"{more.spec.name} does not continue {base.spec.name} (it continues "
                         f"{more.spec.continues or 'nothing'})")
    later = {r.meta["continues"]: r for r in more.runs}
    for run in base.runs:
        if run.run_id in later and not _begins_with(later[run.run_id].log, run.log):
            raise ValueError(f"{later[run.run_id].run_id} in {more.spec.name} does not begin "
                             f"with the log of {run.run_id} in {base.spec.name}: it continues "
                             "another training of that run; rewrite those results from "
                             "the run folders it continued (experiments.runner.refresh)")
    return ExperimentResults(base.spec, base.budget,
                             [later.get(r.run_id, r) for r in base.runs], base.meta)


def _begins_with(log: dict[str, np.ndarray], head: dict[str, np.ndarray]) -> bool:
    """Whether the rows of ``log`` begin with those of ``head``, in every column but the wall
    clock's."""
    n = len(next(iter(head.values())))
    return all(len(log.get(k, ())) >= n and np.array_equal(log[k][:n], v, equal_nan=True)
               for k, v in head.items() if k != "wall_s")


def schedule(config: TrainConfig) -> str:
    """The update schedule and the agent's batch and learning rate of a run, in words."""
    agent = config.agent_config()
    every = (f"{config.updates_per_episode:g} updates per episode" if config.updates_per_episode
             else f"{config.updates_per_step:g} updates per environment step")
    return f"{every}, batch of {agent.batch_size} whole episodes, learning rate {agent.lr:g}"


def widths(config: TrainConfig) -> str:
    """The widths of a run's network in words where they differ from the paper's (Tables 2
    to 4: the sequence model, the observation and action embeddings, the Q head), else
    ``""``."""
    m = config.model
    ours = (m.hidden_size, *m.vector_embeds(), tuple(config.agent_config().hidden))
    paper = (ModelConfig.hidden_size, *PAPER_EMBED[m.encoder], RLConfig.hidden)
    if ours == paper:
        return ""
    return (f"widths: sequence model {ours[0]}, observation and action embeddings {ours[1]} "
            f"and {ours[2]}, Q head {ours[3]} (the paper's: {paper[0]}, {paper[1]} and "
            f"{paper[2]}, {paper[3]})")


def arithmetic(results: ExperimentResults) -> str:
    """Which runs computed their updates in bfloat16 autocast and which in float32 (as each
    run's saved config says), and on what CPUs the float32 ones trained when the spec asks for
    bfloat16 (``reproduce --fp32``, on a CPU that emulates it where each run's hardware record
    says so)."""
    fp32 = [r for r in results.runs if not r.meta["config"]["agent"].get("bf16")]
    if not fp32:
        return "bfloat16 autocast in the updates of every run"
    if len(fp32) == len(results.runs):
        return "float32 throughout"
    groups: dict[tuple[str, Any], list[int]] = {}
    for r in fp32:
        groups.setdefault((r.arm.label, r.value), []).append(r.seed)
    which = "; ".join(f"{label} at {results.spec.sweep} = {value}, seed"
                      f"{'s' * (len(seeds) > 1)} {', '.join(map(str, sorted(seeds)))}"
                      for (label, value), seeds in groups.items())
    cpus = sorted({r.meta["hardware"].get("cpu_capability", "unrecorded") for r in fp32})
    emulated = all(r.meta["hardware"].get("native_bf16") is False for r in fp32)
    return (f"bfloat16 autocast in the updates of {len(results.runs) - len(fp32)} runs, "
            f"float32 in {len(fp32)} ({which}), trained on a CPU with {' / '.join(cpus)} "
            "kernels" + (", which emulates bfloat16" if emulated else ""))


def seeds_text(results: ExperimentResults) -> str:
    """The seeds that have runs, e.g. ``seeds [0, 1, 2]``; where the grid values differ in
    them, each set with the values that have it, e.g. ``seeds [0, 1, 2] at T = 20, 30;
    [0, 1] at T = 100``."""
    at: dict[tuple[int, ...], list[Any]] = {}
    for value in results.grid:
        seeds = tuple(sorted({r.seed for r in results.runs if r.value == value}))
        at.setdefault(seeds, []).append(value)
    if len(at) == 1:
        return f"seeds {list(next(iter(at)))}"
    sweep = results.spec.sweep
    return "seeds " + "; ".join(f"{list(seeds)} at {sweep} = {', '.join(map(str, values))}"
                                for seeds, values in at.items())


def describe(results: ExperimentResults) -> str:
    """What was run, in words: grid, seeds, budget, update schedule, the time it took and
    the arithmetic."""
    spec = results.spec
    if not results.runs:
        return f"{spec.task} ({spec.name}, {results.budget} budget): no runs yet"
    b = spec.budget(results.budget)
    walls = [r.meta["wall_s"] for r in results.runs]
    cpus = [r.meta["cpu_s"] for r in results.runs if r.meta.get("cpu_s") is not None]
    hw = results.runs[0].meta["hardware"]
    calls = results.meta.get("invocations", [])
    config = spec.runs(results.budget)[0].config()
    return "\n".join([
        f"{spec.task} ({spec.name}, {results.budget} budget): DDQN, "
        f"arms {', '.join(a.label for a in spec.arms)}",
        f"{spec.sweep} in {results.grid}, {seeds_text(results)}, "
        f"{b.num_episodes} episodes per run, {schedule(config)}, greedy evaluation of "
        f"{b.eval_episodes} episodes every {b.eval_every} episodes",
        *filter(None, [widths(config)]),
        (f"{len(results.runs)} runs; training wall time per run {min(walls):.0f} to "
         f"{max(walls):.0f} s, total {sum(walls) / 60:.1f} min" if len(walls) > 1 else
         f"1 run; training wall time {walls[0]:.0f} s ({walls[0] / 60:.1f} min)")
        + f"; CPU time {sum(cpus) / 60:.1f} min",
        f"on {hw.get('cpu_count')} shared CPU cores ({hw.get('machine')}), "
        f"{hw.get('torch_threads')} torch thread per run"
        + (f", {at_once} run{'s' * (at_once > 1)} at a time"
           if (at_once := max((c["workers"] for c in calls), default=0)) else
           " (no reproduce call that trained these ran to its end)"),
        f"arithmetic: {arithmetic(results)}",
    ])
