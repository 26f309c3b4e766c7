"""Seconds and peak memory of the sampled memory-length estimators against the number of
episodes and the horizon.

    .venv/bin/python benchmarks/bench_estimators.py                      # the default grid
    .venv/bin/python benchmarks/bench_estimators.py --episodes 100 1000 --horizons 10 100
    .venv/bin/python benchmarks/bench_estimators.py --predictive        # also prediction

The rollouts are arrays, not an environment (collection is the environment's cost): fair
bits for observations and actions over 3 observation values, and a reward that reads the
observation 3 steps back, so that the suffix tree has something to find. Counting runs with
``pool_time`` off and on; its peak is the traced (numpy and Python) allocation. Prediction
(the ladder k = 0 .. 4, 400 training steps) reports seconds only: torch's memory is not traced.
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

import numpy as np

from memrl_core.lengths.estimate import estimate_memory_lengths
from memrl_core.lengths.predictive import predictive_memory_lengths
from memrl_core.lengths.rollouts import Rollouts


def rollouts(episodes: int, horizon: int, seed: int = 0) -> Rollouts:
    rng = np.random.default_rng(seed)
    obs = rng.integers(3, size=(episodes, horizon + 1))
    act = rng.integers(2, size=(episodes, horizon))
    rew = np.zeros((episodes, horizon))
    rew[:, 2:] = act[:, 2:] == obs[:, :horizon - 2] % 2
    return Rollouts.from_episodes(list(obs), list(act), list(rew), 2)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, nargs="+", default=[100, 1000, 10_000])
    p.add_argument("--horizons", type=int, nargs="+", default=[10, 100, 1000])
    p.add_argument("--max-samples", type=int, default=2_000_000,
                   help="skip grid points with more samples")
    p.add_argument("--predictive", action="store_true")
    args = p.parse_args()
    print(f"load average: {os.getloadavg()[0]:.2f}")
    print(f"{'episodes':>9s} {'T':>5s} {'pooled':>6s} {'seconds':>8s} {'peak MiB':>9s} "
          f"{'m_reward':>8s} {'tested':>6s}")
    for E in args.episodes:
        for T in args.horizons:
            if E * T > args.max_samples:
                continue
            r = rollouts(E, T)
            for pool in (False, True):
                tracemalloc.start()
                start = time.perf_counter()
                est = estimate_memory_lengths(r, pool_time=pool)
                seconds = time.perf_counter() - start
                peak = tracemalloc.get_traced_memory()[1] / 2**20
                tracemalloc.stop()
                print(f"{E:9d} {T:5d} {pool!s:>6s} {seconds:8.2f} {peak:9.1f} "
                      f"{est.reward_memory:8d} {est.longest_tested:6d}")
            if args.predictive and E * T <= 200_000:
                start = time.perf_counter()
                fit = predictive_memory_lengths(r, ks=[0, 1, 2, 3, 4], train_steps=400,
                                                progress=False)
                print(f"{'':>9s} {'':>5s} {'fit':>6s} {time.perf_counter() - start:8.2f} "
                      f"{'':>9s} {fit.reward_memory:8d}")


if __name__ == "__main__":
    main()
