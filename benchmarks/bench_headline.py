"""What a headline result costs: Passive T-Maze under the paper's update protocol (0.25 updates
per environment step, batch 64: the sweep ``passive-tmaze``), under the cheaper schedules of
the protocol study (a fixed number of updates per episode: ``passive-study-*``) and under the
one chosen for the long mazes (``passive-long``: 8 updates of 32 episodes, QK-norm GPT).

  --only update         ms per DDQN update, LSTM, GPT (1 layer) and QK-norm GPT, mazes
                        T = 50, 100 and 200 (51, 101 and 201 inputs a sequence), batch 64
                        and 32, bf16, 1 thread (what one worker of `reproduce` uses)
  --only widths         the network-size lever: ms per update of the QK-norm GPT at
                        T = 100 and 200, batch 32, 1 thread, at the paper's widths (sequence
                        model 128, observation and action embeddings 64, Q head (256, 256))
                        and at each divided by 2 (``passive-long-half``) and by 4, with the
                        trained parameters of each
  --only allocator      ms per update of the QK-norm GPT at half widths, T = 100 and 200,
                        batch 32, 1 thread, each in a fresh process: with glibc's default
                        allocator settings and with `train.hold_freed_memory` (what every
                        run sets)
  --only first-success  from the logs of committed results: for each run at T = 50 of the
                        sweeps and of the study (every T of ``passive-long`` and of
                        ``passive-long-half``), the updates, episodes and seconds of training
                        until its first greedy evaluation with success 1.0
  --only five-seeds     trains the GPT arm of one setting (`--setting NAME`) at T = 100, 5
                        seeds on 2 worker processes, each stopping at its first evaluation with
                        return 1.0 (success 1.0 on all its greedy episodes), or at the end of its
                        episodes (or all at `--limit-min`); prints the wall time until all 5
                        have stopped, and each seed's updates and episodes

    .venv/bin/python benchmarks/bench_headline.py --only update --only first-success
    .venv/bin/python benchmarks/bench_headline.py --only five-seeds --setting passive-long
    .venv/bin/python benchmarks/bench_headline.py --fp32 --only update --only five-seeds
    .venv/bin/python benchmarks/bench_headline.py --fp32 --only widths
    .venv/bin/python benchmarks/bench_headline.py --only allocator

The sweeps train with bfloat16 autocast, which CPUs with AMX or AVX-512-BF16 run several
times faster than float32. A CPU without either (AVX2 only, as most laptops) emulates it, an
order of magnitude slower than float32: there ``--fp32`` measures the same settings in float32
(the header names the CPU's instruction set).

Numbers, not tests: run it on an idle machine (another process on the second core slows
the update timings several-fold).
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from memrl_core.agents import DDQN, DDQNConfig
from memrl_core.envs import PassiveTMazeVectorEnv
from memrl_core.experiments import get_experiment, load_results
from memrl_core.experiments.runner import train_run
from memrl_core.experiments.specs import GPT_1, GPT_1_QK, LSTM, PROTOCOL_STUDY
from memrl_core.models import ModelConfig
from memrl_core.replay import EpisodicReplay
from memrl_core.train import hold_freed_memory, play, read_log

TS = (50, 100, 200)
ARMS = (LSTM, GPT_1, GPT_1_QK)
SETTINGS = ("passive-long", "passive-long-half", *(spec.name for spec in PROTOCOL_STUDY))


def make_agent(T: int, model: ModelConfig, batch: int, bf16: bool,
               head: tuple[int, ...] = DDQNConfig.hidden) -> tuple[DDQN, PassiveTMazeVectorEnv]:
    """A DDQN agent with Q head ``head`` for Passive T-Maze at ``T``, and ``batch`` envs."""
    torch.manual_seed(0)
    envs = PassiveTMazeVectorEnv(batch, T)
    return DDQN(envs.single_observation_space, envs.single_action_space, model,
                DDQNConfig(bf16=bf16, batch_size=batch, hidden=head), T), envs


def ms_per_update(T: int, model: ModelConfig, batch: int, bf16: bool,
                  head: tuple[int, ...] = DDQNConfig.hidden, n: int = 20,
                  repeats: int = 3) -> float:
    """Best of ``repeats`` means of ``n`` updates on batches of ``batch`` random episodes."""
    agent, envs = make_agent(T, model, batch, bf16, head)
    replay = EpisodicReplay(1_000_000, (2,))
    for e in play(agent, envs, 0, greedy=False):
        replay.add_episode(e["obs"], e["actions"], e["rewards"], e["terminated"])
    rng = np.random.default_rng(0)
    agent.update(replay.sample(batch, rng))  # warm-up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            agent.update(replay.sample(batch, rng))
        best = min(best, (time.perf_counter() - t0) / n * 1000)
    return best


def print_widths(bf16: bool, batch: int = 32) -> None:
    """ms per update of the QK-norm GPT at the paper's widths and at each divided by 2 and 4."""
    print(f"\nms per update of {GPT_1_QK.label} by width, batch {batch}, "
          f"{'bf16' if bf16 else 'fp32'}, 1 thread (best of 3 means of 20)")
    print(f"{'width':<8} {'GPT':>4} {'obs, act':>9} {'Q head':>11} {'trained':>8}"
          + "".join(f" {f'T = {T}':>8} {'of paper':>9}" for T in TS[1:]))
    paper: dict[int, float] = {}
    for divisor in (1, 2, 4):
        model = dataclasses.replace(GPT_1_QK.model(), hidden_size=128 // divisor,
                                    obs_embed=64 // divisor, act_embed=64 // divisor)
        head = tuple(h // divisor for h in DDQNConfig.hidden)
        params = sum(p.numel() for p in make_agent(TS[1], model, batch, bf16, head)[0].params)
        row = f"{f'1/{divisor}':<8} {model.hidden_size:>4} " \
              f"{f'{model.obs_embed}, {model.act_embed}':>9} {str(head):>11} {params:>8}"
        for T in TS[1:]:
            ms = ms_per_update(T, model, batch, bf16, head)
            paper.setdefault(T, ms)
            row += f" {ms:8.1f} {ms / paper[T]:9.2f}"
        print(row)


def held_ms_per_update(T: int, bf16: bool, hold: bool) -> float:
    """:func:`ms_per_update` of the GPT of ``passive-long-half`` at ``T`` (batch 32), in
    this process after :func:`~memrl_core.train.hold_freed_memory` if ``hold``."""
    torch.set_num_threads(1)
    if hold and not hold_freed_memory():
        raise RuntimeError("hold_freed_memory: not glibc, nothing to measure")
    half = get_experiment("passive-long-half")
    model = dataclasses.replace(GPT_1_QK.model(), **dict(half.model))
    return ms_per_update(T, model, 32, bf16, dict(half.agent)["hidden"])


def print_allocator(bf16: bool) -> None:
    """ms per update with glibc's default allocator settings and with freed memory held."""
    print("\nms per update of the GPT of passive-long-half, batch 32, "
          f"{'bf16' if bf16 else 'fp32'}, 1 thread, a fresh process each (best of 3 means "
          "of 20)")
    print(f"{'T':>4} {'glibc defaults':>15} {'memory held':>12} {'ratio':>6}")
    ctx = multiprocessing.get_context("spawn")
    for T in TS[1:]:
        with ctx.Pool(1) as pool:
            default = pool.apply(held_ms_per_update, (T, bf16, False))
        with ctx.Pool(1) as pool:
            held = pool.apply(held_ms_per_update, (T, bf16, True))
        print(f"{T:>4} {default:15.1f} {held:12.1f} {held / default:6.2f}")


def first_success(rows: list[dict[str, str]]) -> tuple[float, float, float] | None:
    """(updates, episodes, wall seconds) at the first evaluation with success 1.0, if any."""
    for r in rows:
        if float(r["eval_success"]) == 1.0:
            return float(r["updates"]), float(r["episodes"]), float(r["wall_s"])
    return None


def print_first_success(label: str, logs: dict[str, list[dict[str, str]]]) -> None:
    print(f"\nfirst greedy evaluation with success 1.0 ({label})")
    w = max(map(len, logs), default=3)
    print(f"{'run':<{w}} {'updates':>8} {'episodes':>9} {'train s':>8}   of updates, episodes")
    for run_id, rows in logs.items():
        hit, last = first_success(rows), rows[-1]
        total = f"{float(last['updates']):.0f}, {float(last['episodes']):.0f}"
        if hit is None:
            print(f"{run_id:<{w}} {'never':>8} {'':>9} {'':>8}   {total}")
        else:
            print(f"{run_id:<{w}} {hit[0]:8.0f} {hit[1]:9.0f} {hit[2]:8.0f}   {total}")


def committed_logs(experiment: str, T: int | None = 50) -> dict[str, list[dict[str, str]]]:
    """The logs of ``experiment``'s committed runs at ``T`` (every ``T`` if None), by ``T``,
    then run id."""
    runs = sorted(load_results(experiment, "full").runs, key=lambda r: (r.T, r.run_id))
    return {r.run_id: [dict(zip(r.log, map(str, row), strict=True)) for row in
                       zip(*r.log.values(), strict=True)]
            for r in runs if T is None or r.T == T}


def five_seeds(setting: str, bf16: bool, limit_min: float | None, T: int = 100) -> None:
    spec = get_experiment(setting)
    gpt = next(r for r in spec.runs("full") if r.arm.encoder == "gpt")
    agent = {**gpt.config().agent, "bf16": bf16}
    configs = [dataclasses.replace(gpt.config(), T=T, seed=seed, target_return=1.0,
                                   agent=agent) for seed in range(5)]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        with multiprocessing.get_context("spawn").Pool(2) as pool:  # terminated on leaving
            runs = pool.starmap_async(train_run, [(dataclasses.asdict(c), f"{tmp}/s{c.seed}")
                                                  for c in configs])
            runs.wait(None if limit_min is None else 60 * limit_min)
        wall = time.perf_counter() - t0
        stopped = "" if runs.ready() else f", stopped at the limit of {limit_min:g} min"
        print(f"\n{gpt.arm.label}, Passive T-Maze T = {T}, {spec.title}, "
              f"{'bf16' if bf16 else 'fp32'}, {len(configs)} seeds on 2 processes, each until "
              f"its first evaluation with success 1.0: {wall / 60:.1f} min wall{stopped}")
        for c in configs:
            rows = read_log(f"{tmp}/s{c.seed}") if Path(f"{tmp}/s{c.seed}").exists() else []
            if not rows:
                print(f"  seed {c.seed}: not started")
                continue
            last = rows[-1]
            reached = "reached" if last["eval_success"] == 1.0 else "NOT reached"
            print(f"  seed {c.seed}: {reached} after {last['updates']:.0f} updates, "
                  f"{last['episodes']:.0f} episodes, {last['wall_s']:.0f} s "
                  f"(last evaluation: success {last['eval_success']:.2f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append",
                        choices=["update", "widths", "allocator", "first-success",
                                 "five-seeds"])
    parser.add_argument("--setting", default=SETTINGS[0], choices=SETTINGS,
                        help="the sweep or study setting whose GPT arm the five seeds train")
    parser.add_argument("--fp32", action="store_true",
                        help="float32 instead of the sweeps' bfloat16 autocast")
    parser.add_argument("--limit-min", type=float, default=None,
                        help="five-seeds: stop after this many minutes and report where each "
                             "seed got (default: no limit)")
    args = parser.parse_args()
    parts = args.only or ["update", "widths", "allocator", "first-success", "five-seeds"]
    bf16 = not args.fp32
    torch.set_num_threads(1)
    print(f"torch {torch.__version__}, CPU instruction set "
          f"{torch.backends.cpu.get_cpu_capability()}, {'bf16' if bf16 else 'fp32'}")
    if "update" in parts:
        print(f"ms per update, {'bf16' if bf16 else 'fp32'}, 1 thread (best of 3 means of 20)")
        print(f"{'':<12} {'T':>4} {'batch 64 (paper)':>17} {'batch 32 (ours)':>16}")
        for arm in ARMS:
            for T in TS:
                b64, b32 = (ms_per_update(T, arm.model(), b, bf16) for b in (64, 32))
                print(f"{arm.key:<12} {T:>4} {b64:17.1f} {b32:16.1f}")
        ours = get_experiment("passive-long").runs("full")[0].config().updates_per_episode
        print(f"updates per episode: paper 0.25 T ({', '.join(f'{T / 4:g}' for T in TS)} at "
              f"T = {', '.join(map(str, TS))}), passive-long {ours:g}")
    if "widths" in parts:
        print_widths(bf16)
    if "allocator" in parts:
        print_allocator(bf16)
    if "first-success" in parts:
        for name in ("passive-tmaze", *(spec.name for spec in PROTOCOL_STUDY)):
            print_first_success(get_experiment(name).title, committed_logs(name))
        for name in ("passive-long", "passive-long-half"):
            print_first_success(get_experiment(name).title, committed_logs(name, None))
    if "five-seeds" in parts:
        if args.limit_min is not None and not args.limit_min > 0:
            parser.error(f"--limit-min must be > 0, got {args.limit_min}")
        five_seeds(args.setting, bf16, args.limit_min)


if __name__ == "__main__":
    main()
