"""``reproduce``: run the sweeps of one or more experiments, resumably and in parallel.

Every run trains in its own folder ``runs/<budget>/<run-id>/`` (ignored by git) through
:func:`memrl_core.train.train`, which returns at once when the run is ``done`` and resumes it
from ``checkpoint.pt`` when it was interrupted. So calling :func:`reproduce` again after a kill
(even ``kill -9``) finishes only what is left. A run whose CSV is already in the results folder
with the same config (committed results on a fresh checkout) is not trained again.

Independent runs go to a pool of ``workers`` processes (each torch with one thread, the fastest
for these small models), smaller ``T`` first (a sweep cut short still has whole curves at the
small ``T``), then seed by seed (it has every arm on its first seeds), the longest first
within one seed; a run asked for by several experiments
(the GPT (2, 2) runs of ``active-tmaze`` and ``active-scaling``) trains once. The workers end
when the ``reproduce`` process does, even by ``kill -9``. After each run
finishes, its log is copied to ``results/<experiment>/<run-id>.csv`` of every experiment that
uses it and that experiment's ``runs.json`` is rewritten (layout: :mod:`.results`), with, for
the T-Mazes, what the final agent reads at the junction (:mod:`.junction`). :func:`refresh`
rewrites those records from the finished run folders without training.

A run that another experiment shares is copied from that experiment's results when they hold
it, so that a fresh checkout (no run folders) does not train it again. ``only`` trains a subset
of the unfinished runs (patterns of run ids); ``dry_run`` lists what would train.

``float32`` (``--fp32``) trains the runs that the specs give bfloat16 autocast in float32
instead, for a CPU that emulates bfloat16 (an order of magnitude slower there); finished runs
count in either arithmetic, and each run's ``runs.json`` record keeps the config it was
trained with, so a sweep's results say which runs are which.

A run of an experiment that continues another (``ExperimentSpec.continues``) starts from the
other's finished run of the same arm, grid value and seed, which is trained first if need be.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
import json
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

from memrl_core.agents.common import emulated_bf16_note
from memrl_core.experiments.executors import Executor, LocalPool
from memrl_core.experiments.junction import readout_run
from memrl_core.experiments.results import (
    WORK_ROOT,
    final_performance,
    results_dir,
    write_run_csv,
)
from memrl_core.experiments.specs import (
    ACTIVE,
    EXPERIMENTS,
    PASSIVE,
    RunSpec,
    get_experiment,
)
from memrl_core.train import (
    RunDirError,
    TrainConfig,
    atomic_write,
    check_run_dir,
    continue_run,
    read_cpu_s,
    read_json,
    read_log,
    run_dir_lock,
    same_run,
    train,
)


def train_run(config: dict[str, Any], run_dir: str,
              source: tuple[dict[str, Any], str] | None = None) -> float:
    """Train (or resume) one run in this process; return the CPU seconds it used here (the
    run's count over all its calls is its ``cpu_s.json``, :func:`~memrl_core.train.train`). A
    run that continues another (``source``: that run's config and folder) starts, when its
    folder is new, from the finished source, which is trained first if it is not; like its
    wall time, its CPU count then includes the source's.

    The run folder's lock (:func:`~memrl_core.train.run_dir_lock`) is awaited, not refused: a
    worker left over from a killed ``reproduce`` finishes the run first."""
    folder = Path(run_dir)
    folder.mkdir(parents=True, exist_ok=True)
    with run_dir_lock(folder, wait=True):
        if source is not None and not (folder / "config.json").exists():
            train_run(*source)
            continue_run(source[1], TrainConfig.from_json(config), folder)
        t0 = time.process_time()
        train(TrainConfig.from_json(config), folder, progress=False)
    return time.process_time() - t0


def _run_meta(run: RunSpec, run_dir: Path) -> dict[str, Any]:
    saved = read_json(run_dir / "config.json")
    log = read_log(run_dir)
    return {"config": saved["config"], "seed": run.seed, "versions": saved["versions"],
            "hardware": saved["hardware"], "device": saved["device"],
            "wall_s": log[-1]["wall_s"],
            "cpu_s": read_cpu_s(run_dir),
            "final_success": final_performance(_columns(log), "eval_success"),
            "final_return": final_performance(_columns(log), "eval_return"),
            "junction": readout_run(run_dir) if run.env in (PASSIVE, ACTIVE) else None,
            **({"continues": saved["continues"]} if "continues" in saved else {})}


def refresh(experiment: str, budget: str = "full", results_root: Path | None = None,
            work_root: Path | None = None) -> int:
    """Rewrite the results of ``experiment`` from its finished run folders (their metadata
    and junction readouts, as :func:`reproduce` writes them today); trains nothing. Returns
    how many runs were rewritten."""
    folder = _ResultsFolder(experiment, budget, results_root)
    work = (Path(work_root) if work_root is not None else WORK_ROOT) / budget
    runs = [run for run in folder.spec.runs(budget) if folder.has(run)
            and (work / run.run_id / "done").exists()]
    for run in runs:
        check_run_dir(run.config(), work / run.run_id, either_arithmetic=True)
        folder.add(run, work / run.run_id)
    folder.save()
    return len(runs)


ORDERS = ("grid", "cost")
"""The orders :func:`training_order` knows."""


def training_order(runs: Sequence[RunSpec], order: str = "grid") -> list[RunSpec]:
    """The order :func:`reproduce` trains ``runs`` in. ``"grid"``: smaller ``T`` first, then
    seed by seed, the most expensive (:meth:`~.specs.RunSpec.cost`) first within one seed, so
    that a sweep cut short has every arm at its first grid values and seeds. ``"cost"``: the
    most expensive first, so that a pool of workers does not end on one long run while the
    others idle (the longest-first rule of scheduling)."""
    _check_order(order)
    if order == "cost":
        return sorted(runs, key=lambda r: (-r.cost(), r.T, r.seed))
    return sorted(runs, key=lambda r: (r.T, r.seed, -r.cost()))


def _columns(rows: list[dict[str, float]]) -> dict[str, list[float]]:
    return {k: [r[k] for r in rows] for k in rows[0]}


class _ResultsFolder:
    """``results/<experiment>/`` of one experiment: its run CSVs and ``runs.json``."""

    def __init__(self, experiment: str, budget: str, root: Path | None) -> None:
        self.spec = get_experiment(experiment)
        self.budget = budget
        self.folder = results_dir(experiment, budget, root)
        path = self.folder / "runs.json"
        self.meta: dict[str, Any] = (read_json(path) if path.exists() else
                                     {"runs": {}, "invocations": []})
        if self.meta.get("budget", budget) != budget:
            raise ValueError(f"{path} holds {self.meta['budget']!r} results, not {budget!r}")

    def has(self, run: RunSpec) -> bool:
        """Whether ``run`` is there with the same config (so it needs no training)."""
        m = self.meta["runs"].get(run.run_id)
        return (m is not None and (self.folder / f"{run.run_id}.csv").exists()
                and same_run(m["config"], run.config()))

    def add(self, run: RunSpec, run_dir: Path) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        ids = {"env": run.env, "T": run.T, "encoder": run.arm.encoder,
               "layers": run.arm.layers, "heads": run.arm.heads, "seed": run.seed}
        write_run_csv(self.folder / f"{run.run_id}.csv", ids, read_log(run_dir))
        self.meta["runs"][run.run_id] = _run_meta(run, run_dir)

    def copy(self, run: RunSpec, other: _ResultsFolder) -> None:
        """Take ``run`` from ``other``, the results of an experiment that shares it."""
        self.folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(other.folder / f"{run.run_id}.csv", self.folder / f"{run.run_id}.csv")
        self.meta["runs"][run.run_id] = other.meta["runs"][run.run_id]

    def save(self, invocation: dict[str, Any] | None = None) -> None:
        """Rewrite ``runs.json``; runs outside the spec's grid (a grid since shrunk) leave it,
        with their CSVs, so that the folder holds the spec's results and nothing else."""
        self.folder.mkdir(parents=True, exist_ok=True)
        grid = {run.run_id for run in self.spec.runs(self.budget)}
        for run_id in sorted(set(self.meta["runs"]) - grid):
            del self.meta["runs"][run_id]
            (self.folder / f"{run_id}.csv").unlink(missing_ok=True)
        runs = self.meta["runs"]
        if invocation is not None:
            self.meta["invocations"].append(invocation)
        out = {"experiment": self.spec.name, "budget": self.budget,
               "spec": dataclasses.asdict(self.spec),
               "total_wall_s": sum(m["wall_s"] for m in runs.values()),
               "total_cpu_s": sum(m["cpu_s"] or 0.0 for m in runs.values()),
               "runs": dict(sorted(runs.items())), "invocations": self.meta["invocations"]}
        atomic_write(self.folder / "runs.json", lambda p: p.write_text(json.dumps(out, indent=1)))
        self.meta = out


def reproduce(
    experiments: Sequence[str], budget: str = "quick", workers: int = 2,
    results_root: Path | None = None, work_root: Path | None = None,
    log: Callable[[str], None] = print, executor: Executor | None = None,
    only: Sequence[str] = (), dry_run: bool = False, float32: bool = False,
    order: str = "grid",
) -> list[str]:
    """Run every run of ``experiments`` at ``budget`` that is not finished yet; write results.

    The runs train on ``executor`` (:mod:`.executors`: a local pool, Ray or Slurm); ``None``:
    ``workers`` local processes in parallel (``1``: in this process). ``only``: shell-style
    patterns of run ids (``"active-k8-T20-*-s0"``); of the unfinished runs, only those that
    match one of them train (finished runs are exported whatever the patterns). ``dry_run``:
    log the runs that would train, in their order, and return without training or writing
    anything. ``float32``: train in float32 the runs that the specs give bfloat16 autocast
    (module docstring). ``order``: the order the runs train in (:func:`training_order`).
    Returns the ids of the runs that failed (their error is logged; the
    others go on)."""
    if executor is None:
        executor = LocalPool(workers)  # checks workers before any work
    if not experiments:
        raise ValueError("name at least one experiment")
    _check_patterns(experiments, budget, only)
    _check_order(order)
    if dry_run:  # reads only, so it needs no lock: it may look at a sweep that is running
        return _reproduce(experiments, budget, results_root, work_root, log, executor,
                          only, float32, order, dry_run=True)
    with ExitStack() as held:  # one driver per results folder, whatever the executor
        for name in experiments:
            held.enter_context(_driver_lock(results_dir(name, budget, results_root)))
        return _reproduce(experiments, budget, results_root, work_root, log, executor, only,
                          float32, order)


def _check_order(order: str) -> None:
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")


def _check_patterns(experiments: Sequence[str], budget: str, only: Sequence[str]) -> None:
    """Raise ``ValueError`` for a pattern of ``only`` that matches no run of ``experiments``
    at ``budget`` (a typo would otherwise train nothing, silently)."""
    ids = [run.run_id for name in experiments for run in get_experiment(name).runs(budget)]
    for pattern in only:
        if not any(fnmatch.fnmatchcase(rid, pattern) for rid in ids):
            raise ValueError(f"only: {pattern!r} matches no run of {', '.join(experiments)} "
                             f"at budget {budget!r} (its run ids look like {ids[0]!r})")


@contextmanager
def _driver_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` while one ``reproduce`` writes ``folder``; a second driver on the
    same results folder gets a :class:`RunDirError` before it reads or trains anything."""
    folder.mkdir(parents=True, exist_ok=True)
    with ExitStack() as held:
        try:
            held.enter_context(run_dir_lock(folder))
        except RunDirError:
            raise RunDirError(f"another reproduce is writing {folder}; wait for it to end "
                              "(its lock is that folder's .lock)") from None
        yield


def _reproduce(experiments: Sequence[str], budget: str, results_root: Path | None,
               work_root: Path | None, log: Callable[[str], None],
               executor: Executor, only: Sequence[str], float32: bool, order: str,
               dry_run: bool = False) -> list[str]:
    work = (Path(work_root) if work_root is not None else WORK_ROOT) / budget
    folders = {name: _ResultsFolder(name, budget, results_root) for name in experiments}
    users: dict[str, list[str]] = {}  # run-id -> experiments that use it
    runs: dict[str, RunSpec] = {}
    for name, folder in folders.items():
        for run in folder.spec.runs(budget):
            run = run.in_float32() if float32 else run
            if run.run_id in runs and runs[run.run_id].config() != run.config():
                raise ValueError(f"run {run.run_id} has two different configs")
            runs.setdefault(run.run_id, run)
            users.setdefault(run.run_id, []).append(name)
    holders = {rid: [folders[n] for n in names] for rid, names in users.items()}
    for name in EXPERIMENTS:  # the results of other experiments that share a run
        if name not in folders and any(r.run_id in runs for r in EXPERIMENTS[name].runs(budget)):
            other = _ResultsFolder(name, budget, results_root)
            for rid in set(other.meta["runs"]) & set(runs):
                holders[rid].append(other)
    todo: list[str] = []
    # (run id, experiment, the results to copy it from or None: from its run folder)
    exports: list[tuple[str, str, _ResultsFolder | None]] = []
    for rid, run in runs.items():
        need = [n for n in users[rid] if not folders[n].has(run)]
        if not need:
            continue
        have = [f for f in holders[rid] if f.has(run)]
        if have:  # in the results of an experiment that shares it: its folder is not needed
            exports += [(rid, n, have[0]) for n in need]
            continue
        check_run_dir(run.config(), work / rid)  # a folder left by an older spec: stop here
        if (work / rid / "done").exists():
            exports += [(rid, n, None) for n in need]
        else:
            todo.append(rid)
    if not dry_run:
        for rid, name, source in exports:
            if source is None:
                folders[name].add(runs[rid], work / rid)
            else:
                folders[name].copy(runs[rid], source)
        for name in sorted({name for _, name, _ in exports}):  # kept, even if killed later
            folders[name].save()
    unfinished = len(todo)
    todo = [run.run_id for run in training_order([runs[rid] for rid in todo], order)
            if not only or any(fnmatch.fnmatchcase(run.run_id, p) for p in only)]
    log(f"reproduce {', '.join(experiments)} ({budget}): {len(runs)} runs, "
        f"{len(runs) - unfinished} finished, {len(todo)} to train on {executor.describe()}"
        + (f" ({unfinished - len(todo)} more not matched by only)" if only else ""))
    if isinstance(executor, LocalPool) and any(
            runs[rid].config().agent_config().bf16 for rid in todo):
        note = emulated_bf16_note()
        if note:
            log(f"{note}; --fp32 trains them in float32")
    if dry_run:
        log(f"dry run: {len(exports)} finished run(s) to export; would train, in order:"
            + "".join(f"\n  {rid}" for rid in todo))
        return []
    t_start = time.perf_counter()
    failed: list[str] = []
    done: list[str] = []

    def finished(rid: str, cpu_s: float) -> None:
        for n in users[rid]:
            folders[n].add(runs[rid], work / rid)
            folders[n].save()
        m = folders[users[rid][0]].meta["runs"][rid]
        log(f"[{len(runs) - len(todo) + len(done)}/{len(runs)}] {rid}: final success "
            f"{m['final_success']:.2f}, return {m['final_return']:.2f}, "
            f"wall {m['wall_s']:.0f}s, cpu {cpu_s:.0f}s this call")

    with executor as runner:
        for rid in todo:
            source = runs[rid].source
            fn = train_run if source is None else functools.partial(
                train_run, source=(dataclasses.asdict(source.config()),
                                   str(work / source.run_id)))
            runner.submit(rid, fn, dataclasses.asdict(runs[rid].config()), work / rid)
        for outcome in runner.as_finished(total=len(runs), done=len(runs) - len(todo)):
            if outcome.error is not None:
                failed.append(outcome.run_id)
                log(f"{outcome.run_id} FAILED: {outcome.error}")
                continue
            done.append(outcome.run_id)
            finished(outcome.run_id, outcome.cpu_s)
        slots = runner.slots()
    invocation = {"workers": slots, "executor": executor.describe(), "trained": len(done),
                  "failed": len(failed), "elapsed_s": round(time.perf_counter() - t_start, 1)}
    for folder in folders.values():
        folder.save(invocation if done or failed else None)
    log(f"reproduce: trained {len(done)} run(s) in {invocation['elapsed_s']:.0f}s"
        + (f"; FAILED: {failed}" if failed else ""))
    return failed
