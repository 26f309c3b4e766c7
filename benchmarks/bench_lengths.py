"""Time to compute every length of the Passive and Active T-Mazes exactly, against T.

    .venv/bin/python benchmarks/bench_lengths.py                 # T = 10, 25, 50, 100
    .venv/bin/python benchmarks/bench_lengths.py --T 10 100 200  # any horizons
    .venv/bin/python benchmarks/bench_lengths.py --brute 6       # also brute force up to T = 6

Each row is one ``analyze`` call (belief merging, memrl_core.lengths.scalable), on one thread.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from memrl_core.lengths import analyze  # noqa: E402
from memrl_core.lengths.tasks import active_tmaze, passive_tmaze  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=int, nargs="+", default=[10, 25, 50, 100])
    parser.add_argument("--brute", type=int, default=0,
                        help="also time brute force (exact.py) for T up to this value")
    args = parser.parse_args()
    print(f"{'task':8} {'T':>5} {'method':9} {'r^M':>5} {'tr^M':>5} {'l_mem':>5} "
          f"{'l_value':>7} {'c^M':>5} {'seconds':>8}", flush=True)
    for T in args.T:
        for name, build in (("passive", passive_tmaze), ("active", active_tmaze)):
            methods = ["scalable"] + (["exact"] if T <= args.brute else [])
            for method in methods:
                model = build(T)
                start = time.perf_counter()
                r = analyze(model, method=method)
                seconds = time.perf_counter() - start
                print(f"{name:8} {T:>5} {method:9} {r.reward_memory:>5} "
                      f"{r.transition_memory:>5} {r.policy_memory:>5} {r.value_memory:>7} "
                      f"{r.credit_assignment:>5} {seconds:>8.2f}", flush=True)


if __name__ == "__main__":
    main()
