"""Command line: ``python -m memrl_core <command> ...`` (or ``memrl <command>``).

Commands live in :data:`COMMANDS`; to add one, write one function that configures its
subparser and returns the function that runs it, decorated with :func:`command`::

    @command("lengths", "compute memory and credit-assignment lengths")
    def _lengths(p: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
        p.add_argument("--task")
        return lambda args: ...

``train`` options are generated from :class:`memrl_core.train.TrainConfig` and the
:class:`memrl_core.models.ModelConfig` it nests (one ``--name`` per field, its help string,
default and allowed range); the agent's hyperparameters are set with repeated
``--agent KEY=VALUE`` and listed, per algorithm, at the end of ``train --help``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import tracemalloc
import types
import typing
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

Runner = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], Runner]]] = {}


def command(name: str, help: str):
    """Register ``configure(parser) -> runner`` as the subcommand ``name``."""

    def register(configure: Callable[[argparse.ArgumentParser], Runner]):
        COMMANDS[name] = (help, configure)
        return configure

    return register


def _field_type(tp: Any) -> tuple[Callable[[str], Any], bool]:
    """argparse ``type`` for a dataclass field annotation, and whether ``None`` is allowed."""
    args = typing.get_args(tp)
    optional = (typing.get_origin(tp) in (typing.Union, types.UnionType)
                and type(None) in args)
    if optional:
        tp = next(a for a in args if a is not type(None))
    if tp is bool:
        return _parse_bool, optional
    if typing.get_origin(tp) is dict or tp is dict:
        return _parse_json_object, optional
    return tp, optional


def _parse_bool(s: str) -> bool:
    if s.lower() in ("1", "true", "yes"):
        return True
    if s.lower() in ("0", "false", "no"):
        return False
    raise argparse.ArgumentTypeError(f"expected true/false, got {s!r}")


def _parse_json_object(s: str) -> dict[str, Any]:
    try:
        value = json.loads(s)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {s!r} ({e})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {s!r}")
    return value


def _parse_agent_value(cfg_cls: type, key: str, raw: str) -> Any:
    """``--agent KEY=VALUE``: the value parsed with the type of ``cfg_cls.KEY`` (its range is
    checked with the whole config, by ``TrainConfig.validate``)."""
    fields = {f.name: f for f in dataclasses.fields(cfg_cls)}
    if key not in fields:
        raise ValueError(f"--agent: unknown hyperparameter {key!r} for this algo; "
                         f"allowed: {sorted(fields)}")
    hints = typing.get_type_hints(cfg_cls)
    parse, optional = _field_type(hints[key])
    if optional and raw.lower() == "none":
        return None
    try:
        if key == "hidden":
            return tuple(int(h) for h in raw.split(","))
        return parse(raw)
    except (ValueError, argparse.ArgumentTypeError):
        wanted = {"hidden": "comma-separated integers, e.g. 256,256", int: "an integer",
                  float: "a number", _parse_bool: "true or false"}
        kind = wanted.get(key) or wanted.get(parse, parse.__name__)
        raise ValueError(f"--agent {key}: expected {kind}, got {raw!r}") from None


def agent_help() -> str:
    """Every agent hyperparameter of every algorithm, with its default and help string."""
    from memrl_core.agents import ALGOS
    from memrl_core.train import AGENT_LIMITS

    lines = ["agent hyperparameters (--agent KEY=VALUE, repeatable):"]
    for algo, (_, cfg_cls) in ALGOS.items():
        lines.append(f"  {algo}:")
        for f in dataclasses.fields(cfg_cls):
            default = ",".join(map(str, f.default)) if f.name == "hidden" else f.default
            limit = AGENT_LIMITS.get(f.name)
            each = "each " if f.name == "hidden" else ""
            allowed = f"; {each}{limit.text(True)}" if limit else ""
            lines.append(f"    {f.name:<18} {f.metadata.get('help', '')} "
                         f"(default: {default}{allowed})")
    return "\n".join(lines)


@command("train", "train one agent on one task (writes a run folder; resumes if it exists)")
def _train(p: argparse.ArgumentParser) -> Runner:
    from memrl_core.agents import ALGOS
    from memrl_core.agents.common import emulated_bf16_note
    from memrl_core.models import ModelConfig
    from memrl_core.train import TrainConfig, continue_run, train

    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = agent_help()
    p.add_argument("--run-dir", type=Path, required=True,
                   help="run folder (config.json, log.csv, checkpoint.pt, done)")
    p.add_argument("--no-progress", action="store_true", help="no tqdm progress bar")
    p.add_argument("--continue-from", type=Path, default=None, metavar="RUN_DIR",
                   help="a finished run folder to start from when --run-dir is new: the same "
                        "options with a larger --num-episodes train it on from its last "
                        "episode (default: none)")
    for owner in (TrainConfig, ModelConfig):  # the model's options, flattened: --encoder, ...
        hints = typing.get_type_hints(owner)
        for f in dataclasses.fields(owner):
            if f.name == "model":
                continue
            if f.name == "agent":
                p.add_argument("--agent", action="append", default=[], metavar="KEY=VALUE",
                               help="an agent hyperparameter overriding the paper's default, "
                                    "e.g. --agent lr=1e-3 --agent hidden=128,128 (repeatable; "
                                    "list below)")
                continue
            parse, _ = _field_type(hints[f.name])
            default = f.default_factory() if f.default_factory is not dataclasses.MISSING \
                else f.default
            allowed = f.metadata.get("range")
            limits = f"; {allowed.text(parse is int)}" if allowed else ""
            p.add_argument(f"--{f.name.replace('_', '-')}", dest=f.name, type=parse,
                           default=default, metavar=f.name.upper(),
                           help=f"{f.metadata['help']} (default: {default}{limits})"
                           .replace("%", "%%"))

    def run(args: argparse.Namespace) -> int:
        kwargs = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainConfig)
                  if f.name not in ("agent", "model")}
        model = ModelConfig(**{f.name: getattr(args, f.name)
                               for f in dataclasses.fields(ModelConfig)})
        if kwargs["algo"] not in ALGOS:
            raise ValueError(f"--algo must be one of {tuple(ALGOS)}, got {kwargs['algo']!r}")
        agent: dict[str, Any] = {}
        for item in args.agent:
            key, sep, raw = item.partition("=")
            if not sep:
                raise ValueError(f"--agent expects KEY=VALUE, got {item!r}")
            agent[key] = _parse_agent_value(ALGOS[kwargs["algo"]][1], key, raw)
        config = TrainConfig(**kwargs, model=model, agent=agent)
        config.validate()
        if config.agent_config().bf16 and config.device != "cuda":
            note = emulated_bf16_note()
            if note:
                print(note, file=sys.stderr)
        if args.continue_from is not None and not (args.run_dir / "config.json").exists():
            continue_run(args.continue_from, config, args.run_dir)
        result = train(config, args.run_dir, progress=not args.no_progress)
        final = result.final
        print(f"{result.run_dir}: episodes {int(final['episodes'])}, "
              f"eval_return {final['eval_return']:.4f}, eval_success {final['eval_success']:.3f}")
        return 0

    return run


@command("reproduce", "run an experiment's sweep (resumable, parallel); write results/")
def _reproduce(p: argparse.ArgumentParser) -> Runner:
    from memrl_core.experiments import EXPERIMENTS, reproduce
    from memrl_core.experiments.executors import EXECUTORS, make_executor
    from memrl_core.experiments.runner import ORDERS

    p.add_argument("experiments", nargs="+", metavar="EXPERIMENT",
                   help=f"one or more of {', '.join(EXPERIMENTS)}, or all")
    p.add_argument("--budget", choices=("quick", "full"), default="quick",
                   help="quick (seconds, CI) or full (the committed results) (default: quick)")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="where the runs train: local processes, Ray tasks or a Slurm job "
                        "array; ray and slurm need the cluster extra (default: local)")
    p.add_argument("--workers", type=int, default=None,
                   help="local: parallel training processes, one torch thread each; ray "
                        "without --ray-address: the runs at a time on a new local Ray "
                        "instance; an integer >= 1 (default: 2)")
    p.add_argument("--work-root", type=Path, default=None,
                   help="the folder of the run folders (<work-root>/<budget>/<run-id>); on a "
                        "cluster, one that every node mounts at the same path (default: runs)")
    p.add_argument("--only", action="append", default=[], metavar="PATTERN",
                   help="train only the unfinished runs whose id matches one of these "
                        "shell-style patterns, e.g. 'active-k8-T20-*-s0' (repeatable; finished "
                        "runs are exported whatever the patterns) (default: every run)")
    p.add_argument("--order", choices=ORDERS, default="grid",
                   help="the order the runs train in: grid (smaller T first, seed by seed, so "
                        "that a sweep cut short has every arm at its first values) or cost "
                        "(the most expensive first, so that no worker ends on a long run "
                        "alone) (default: grid)")
    p.add_argument("--dry-run", action="store_true",
                   help="print the runs that would train, in their order, and exit: nothing "
                        "trains and nothing is written")
    p.add_argument("--fp32", action="store_true",
                   help="train in float32 the runs that the specs give bfloat16 autocast, for "
                        "a CPU without AMX or AVX-512-BF16 (it emulates bfloat16, an order of "
                        "magnitude slower); results hold runs of either arithmetic, each "
                        "with its config")
    p.add_argument("--ray-address", default=None,
                   help="ray: the cluster to run on, auto or HOST:PORT or ray://HOST:PORT "
                        "(default: a local Ray instance)")
    p.add_argument("--cpus-per-run", type=float, default=None,
                   help="ray, slurm: CPUs each run holds, a number > 0 (whole on Slurm) "
                        "(default: 1)")
    p.add_argument("--gpus-per-run", type=float, default=None,
                   help="ray, slurm: GPUs each run holds, a number >= 0 (a fraction shares a "
                        "GPU on Ray; whole on Slurm) (default: 0)")
    p.add_argument("--partition", default=None,
                   help="slurm: the partition (default: the cluster's default partition)")
    p.add_argument("--time-min", type=int, default=None,
                   help="slurm: each run's time limit in minutes, an integer >= 1; a run "
                        "stopped by it resumes at the next reproduce (default: 60)")

    def run(args: argparse.Namespace) -> int:
        names = list(EXPERIMENTS) if args.experiments == ["all"] else args.experiments
        executor = make_executor(
            args.executor, workers=args.workers, ray_address=args.ray_address,
            cpus_per_run=args.cpus_per_run, gpus_per_run=args.gpus_per_run,
            partition=args.partition, time_min=args.time_min, work_root=args.work_root)
        return 1 if reproduce(names, args.budget, work_root=args.work_root,
                              executor=executor, only=args.only,
                              dry_run=args.dry_run, float32=args.fp32,
                              order=args.order) else 0

    return run


MAX_MODEL_BYTES = 2**30  # the memory that building a task model for ``lengths`` may take
PROBE_BYTES = 2**24  # the largest model built to estimate the size of a larger one


def _build_bytes(entry: Any, T: int) -> int:
    """The peak memory (bytes) of building the model of ``entry`` at horizon ``T``."""
    tracemalloc.start()
    try:
        entry.model(T)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def check_model_size(entry: Any, T: int) -> None:
    """Raise ``ValueError`` if building the model of the Table 1 row ``entry`` at horizon ``T``
    would take more than :data:`MAX_MODEL_BYTES`, without building it: the models at horizons
    ``min_T, 2 min_T, 4 min_T, ... < T`` are built while they stay under :data:`PROBE_BYTES`,
    and the size at ``T`` is extrapolated as a power of the horizon fitted to the last two."""
    sizes: list[tuple[int, int]] = []
    t = entry.min_T
    while t < T and (len(sizes) < 2 or _power_law(sizes, t) <= PROBE_BYTES):
        sizes.append((t, _build_bytes(entry, t)))
        t *= 2
    if len(sizes) < 2 or _power_law(sizes, T) <= MAX_MODEL_BYTES:
        return
    (_, n1), (t2, n2) = sizes[-2:]
    largest = t2 * (MAX_MODEL_BYTES / n2) ** (1 / math.log2(n2 / n1)) if n2 > n1 else t2
    raise ValueError(f"--T {T}: the {entry.name} model would need about "
                     f"{_power_law(sizes, T) / 2**30:.3g} GiB, more than the "
                     f"{MAX_MODEL_BYTES / 2**30:g} GiB allowed; use T <= about {int(largest)}")


def _power_law(sizes: list[tuple[int, int]], T: int) -> float:
    """The size at ``T`` of ``n = c T^k`` through the last two ``(t, n)`` of ``sizes``."""
    (t1, n1), (t2, n2) = sizes[-2:]
    power = max(0.0, math.log(n2 / n1) / math.log(t2 / t1))
    return n2 * (T / t2) ** power


@command("lengths", "compute the memory and credit-assignment lengths of a Table 1 task")
def _lengths(p: argparse.ArgumentParser) -> Runner:
    from memrl_core.lengths import analyze
    from memrl_core.lengths.table1 import TABLE1

    p.add_argument("task", nargs="?",
                   help="a Table 1 row with a finite model, or a unique prefix (see --list)")
    p.add_argument("--T", type=int, nargs="+", default=[8],
                   help="horizons, each at least the task's smallest (see --list) and small "
                        f"enough for its model to fit in {MAX_MODEL_BYTES / 2**30:g} GiB "
                        "(default: 8)")
    p.add_argument("--method", choices=("auto", "exact", "scalable"), default="auto",
                   help="brute force (exact), belief merging (scalable) or auto (default)")
    p.add_argument("--witness", action="store_true", help="print each length's witness")
    p.add_argument("--list", action="store_true", help="list the tasks and the paper's estimates")

    def run(args: argparse.Namespace) -> int:
        rows = {e.name.lower(): e for e in TABLE1 if e.has_model}
        if args.list or args.task is None:
            for e in TABLE1:
                model = f"model, T >= {e.min_T}" if e.has_model else "no model"
                print(f"{e.name:34s} paper: l_mem {e.paper_policy_memory:6s} "
                      f"m^M {e.paper_memory:6s} c^M {e.paper_credit:6s} ({model})")
            return 0
        query = args.task.lower()
        matches = [e for name, e in rows.items() if name.startswith(query)]
        entry = rows.get(query) or (matches[0] if len(matches) == 1 else None)
        if entry is None:
            raise ValueError(f"task must be a Table 1 row with a model, one of "
                             f"{sorted(e.name for e in rows.values())}; got {args.task!r}")
        for T in args.T:
            if T < entry.min_T:
                raise ValueError(f"--T must be an integer >= {entry.min_T} for {entry.name}, "
                                 f"got {T}")
            check_model_size(entry, T)
        print(f"{entry.name} ({entry.model_note}) paper: l_mem(pi*) = "
              f"{entry.paper_policy_memory}, m^M = {entry.paper_memory}, "
              f"c^M = {entry.paper_credit}")
        for T in args.T:
            report = analyze(entry.model(T), method=args.method)
            print(f"T = {T}: {report}")
            if args.witness:
                for name, result in report.details.items():
                    print(f"  {name}: {result}")
        return 0

    return run


@command("check", "check what a lab needs: Python, torch, the environments, MuJoCo, widgets")
def _check(p: argparse.ArgumentParser) -> Runner:
    from memrl_core.exercises import setup_check

    return lambda args: 0 if all(ok for ok, _ in setup_check().values()) else 1


class _Parser(argparse.ArgumentParser):
    """A parser whose errors are one line (``-h`` gives the usage), as the package's own."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Runner]]:
    parser = _Parser(
        prog="python -m memrl_core",
        description="Memory and credit assignment in RL (Ni et al. 2023), at small scale.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    runners: dict[str, Runner] = {}
    for name, (help_text, configure) in COMMANDS.items():
        runners[name] = configure(sub.add_parser(name, help=help_text, description=help_text))
    return parser, runners


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the command; a bad option exits with status 2 and a message."""
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    try:
        return runners[args.command](args)
    except (ValueError, TypeError) as e:
        parser.exit(2, f"{parser.prog} {args.command}: error: {e}\n")


if __name__ == "__main__":
    sys.exit(main())
