"""Speed of the memory-based DDQN agents on the Passive T-Maze (issue 4's numbers).

Prints, for T = 21 and T = 51 and batches of 64 whole episodes:
  * ms per gradient update (LSTM and GPT, 1 layer), for each precision / thread setting asked;
  * environment steps per second when acting (64 episodes played together, epsilon-greedy);
  * wall time to the first evaluation with return 1.0 at T = 21 (3 seeds), fp32 and bf16,
    which also shows whether bf16 autocast changes what is learned;
  * with ``--only profile``: where the time of an update goes (torch profiler): the number of
    aten calls, the recurrence kernels of the LSTM, the attention kernel, and the top ops.

    .venv/bin/python benchmarks/bench_agents.py                      # everything
    .venv/bin/python benchmarks/bench_agents.py --only update --threads 1 2 --bf16 0 1
    .venv/bin/python benchmarks/bench_agents.py --attention math     # unfused attention
    .venv/bin/python benchmarks/bench_agents.py --lstm-path autocast  # autocast's own LSTM
    .venv/bin/python benchmarks/bench_agents.py --only profile --threads 2 --bf16 1
"""

from __future__ import annotations

import argparse
import itertools
import math
import shutil
import tempfile
import time

import numpy as np
import torch
import torch.nn.functional as F

from memrl_core.agents import DDQN, DDQNConfig
from memrl_core.envs import PassiveTMazeVectorEnv
from memrl_core.models import ModelConfig
from memrl_core.models import gpt as gpt_module
from memrl_core.models.lstm import LSTMEncoder
from memrl_core.replay import EpisodicReplay
from memrl_core.train import TrainConfig, play, train


def math_attention(q, k, v, dropout_p=0.0, is_causal=False):
    """softmax(Q K^T / sqrt(d) + M) V written out, to compare with the fused kernel."""
    s = q @ k.transpose(-2, -1) / math.sqrt(q.shape[-1])
    if is_causal:
        T, S = s.shape[-2:]
        s = s.masked_fill(torch.ones(T, S, dtype=torch.bool).triu(1), float("-inf"))
    return F.dropout(s.softmax(-1), dropout_p) @ v


def autocast_lstm_forward(self, x, mask=None):
    """``LSTMEncoder.forward`` without its own bfloat16 path: autocast's LSTM, to compare."""
    z, _ = self.lstm(x)
    return z if mask is None else z * mask.unsqueeze(-1).to(z.dtype)


def make_agent(T: int, encoder: str, bf16: bool) -> tuple[DDQN, EpisodicReplay]:
    torch.manual_seed(0)
    envs = PassiveTMazeVectorEnv(64, T)
    agent = DDQN(envs.single_observation_space, envs.single_action_space,
                 ModelConfig(encoder=encoder), DDQNConfig(bf16=bf16), T)
    replay = EpisodicReplay(1_000_000, (2,))
    for e in play(agent, envs, 0, greedy=False):
        replay.add_episode(e["obs"], e["actions"], e["rewards"], e["terminated"])
    return agent, replay


def ms_per_update(T: int, encoder: str, bf16: bool, n: int = 40, repeats: int = 3) -> float:
    agent, replay = make_agent(T, encoder, bf16)
    rng = np.random.default_rng(0)
    for _ in range(5):
        agent.update(replay.sample(64, rng))
    best = math.inf
    for _ in range(repeats):  # best of a few: the machine is shared
        t0 = time.perf_counter()
        for _ in range(n):
            agent.update(replay.sample(64, rng))
        best = min(best, (time.perf_counter() - t0) / n * 1000)
    return best


def profile_update(T: int, encoder: str, bf16: bool, n: int = 20, top: int = 8) -> str:
    """A summary of ``n`` profiled updates: ms per update, aten calls per update, the ms per
    update of the LSTM recurrence (oneDNN ``mkldnn_rnn_layer`` forward and backward) and of the
    fused attention, and the ``top`` ops by self time."""
    from torch.profiler import ProfilerActivity, profile

    agent, replay = make_agent(T, encoder, bf16)
    rng = np.random.default_rng(0)
    batches = [replay.sample(64, rng) for _ in range(n + 5)]
    for b in batches[:5]:
        agent.update(b)
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        t0 = time.perf_counter()
        for b in batches[5:]:
            agent.update(b)
        ms = (time.perf_counter() - t0) / n * 1000
    events = prof.key_averages()

    def self_ms(prefix: str) -> float:
        return sum(e.self_cpu_time_total for e in events if e.key.startswith(prefix)) / n / 1e3

    calls = sum(e.count for e in events) / n
    ranked = sorted(events, key=lambda e: -e.self_cpu_time_total)[:top]
    tops = ", ".join(f"{e.key.removeprefix('aten::')} {e.self_cpu_time_total / n / 1e3:.1f}"
                     for e in ranked)
    return (f"{ms:.1f} ms/update (profiled), {calls:.0f} aten calls; LSTM kernels "
            f"{self_ms('aten::mkldnn_rnn_layer'):.1f} ms, attention "
            f"{self_ms('aten::_scaled_dot_product'):.1f} ms; top self ms: {tops}")


def acting_steps_per_s(T: int, encoder: str) -> float:
    agent, _ = make_agent(T, encoder, False)
    envs = PassiveTMazeVectorEnv(64, T)
    agent.set_progress(0.05)
    best = math.inf
    for seed in range(3):
        t0 = time.perf_counter()
        play(agent, envs, seed, greedy=False)
        best = min(best, time.perf_counter() - t0)
    return 64 * T / best


def time_to_perfect(T: int, encoder: str, seed: int, bf16: bool) -> tuple[float, float]:
    """(wall seconds, episodes) to the first greedy evaluation with return 1.0."""
    run_dir = tempfile.mkdtemp()
    cfg = TrainConfig(T=T, encoder=encoder, seed=seed, num_episodes=600, eval_every=16,
                      eval_episodes=10, num_envs=16, target_return=1.0, device="cpu",
                      threads=torch.get_num_threads(), agent={"bf16": bf16})
    log = train(cfg, run_dir, progress=False).log
    shutil.rmtree(run_dir)
    hit = [r for r in log if r["eval_return"] >= 1.0]
    return (hit[0]["wall_s"], hit[0]["episodes"]) if hit else (math.nan, math.nan)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", choices=["update", "act", "perfect", "profile"], action="append")
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--bf16", type=int, nargs="+", default=[0, 1])
    p.add_argument("--encoders", nargs="+", default=["lstm", "gpt"])
    p.add_argument("--attention", choices=["fused", "math"], default="fused")
    p.add_argument("--lstm-path", choices=["own", "autocast"], default="own",
                   help="under bf16: the encoder's bfloat16 LSTM, or autocast's LSTM")
    p.add_argument("--perfect-threads", type=int, default=1,
                   help="torch threads of the time-to-first-perfect runs")
    p.add_argument("--seeds", type=int, default=3)
    args = p.parse_args()
    parts = args.only or ["update", "act", "perfect"]
    if args.attention == "math":
        gpt_module.F = type("F", (), {"scaled_dot_product_attention": staticmethod(
            math_attention)})
    if args.lstm_path == "autocast":
        LSTMEncoder.forward = autocast_lstm_forward
    print(f"torch {torch.__version__}, attention {args.attention}, LSTM path {args.lstm_path}")
    measures = {"update": lambda T, enc, bf16: f"{ms_per_update(T, enc, bf16):7.1f} ms",
                "profile": profile_update}
    for part in (part for part in measures if part in parts):
        for threads, bf16, T, enc in itertools.product(args.threads, args.bf16, (21, 51),
                                                       args.encoders):
            torch.set_num_threads(threads)
            print(f"{part:<7} T={T:<3} {enc:<4} threads={threads} "
                  f"{'bf16' if bf16 else 'fp32'}: {measures[part](T, enc, bool(bf16))}",
                  flush=True)
    torch.set_num_threads(1)
    if "act" in parts:
        for T in (21, 51):
            for enc in args.encoders:
                print(f"acting  T={T:<3} {enc:<4}: {acting_steps_per_s(T, enc):8.0f} env steps/s "
                      "(64 envs, threads=1)", flush=True)
    if "perfect" in parts:
        torch.set_num_threads(args.perfect_threads)
        for enc in args.encoders:
            for bf16 in args.bf16:
                res = [time_to_perfect(21, enc, s, bool(bf16)) for s in range(args.seeds)]
                cells = [f"seed {s}: {w:.1f} s, {e:.0f} ep" for s, (w, e) in enumerate(res)]
                print(f"first eval return 1.0, T=21 {enc:<4} {'bf16' if bf16 else 'fp32'} "
                      f"threads={args.perfect_threads}: " + "; ".join(cells), flush=True)


if __name__ == "__main__":
    main()
