"""Seconds to compute every length of the Passive and Active T-Mazes against the horizon T.

    .venv/bin/python benchmarks/bench_lengths.py                  # T = 50 ... 1500
    .venv/bin/python benchmarks/bench_lengths.py --T 50 100 200   # any horizons
    .venv/bin/python benchmarks/bench_lengths.py --limit 120      # seconds allowed per run
    .venv/bin/python benchmarks/bench_lengths.py --code DIR       # time another checkout
    .venv/bin/python benchmarks/bench_lengths.py --baseline DIR   # and DIR beside it

Each run is one ``analyze`` call (the full analysis: memory lengths, l_mem(pi*), l_value(pi*),
c^M) with ``method`` scalable (belief merging) or exact (brute force), in a fresh process on
one thread, so that a run past ``--limit`` seconds can be stopped. The exact method runs on
its own horizons (``--exact-T``, small: it enumerates about 4^(T-1) histories) and the
scalable one on ``--T``. Once a run of a series (maze, method, checkout) is stopped or refused
(the model is too large for the method), the series' larger horizons are skipped.

On a shared machine the seconds grow with the load: every row shows the 1-minute load
average (``os.getloadavg``) when it finished, out of the machine's CPUs. With ``--baseline``
each horizon is timed with the baseline checkout and then with ``--code``, one right after
the other, and the row shows their ratio, which the load inflates far less than the seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HORIZONS = (50, 100, 200, 300, 500, 700, 1000, 1500)
EXACT_HORIZONS = (4, 6, 8, 10, 12, 50)
ONE_RUN = """
import json, sys, time
from memrl_core.lengths import ModelTooLargeError, analyze
from memrl_core.lengths.tasks import active_tmaze, passive_tmaze
maze, T, method = sys.argv[1], int(sys.argv[2]), sys.argv[3]
model = (passive_tmaze if maze == "passive" else active_tmaze)(T)
start = time.perf_counter()
try:
    r = analyze(model, method=method)
except ModelTooLargeError as e:
    print(json.dumps({"refused": type(e).__name__ + ": " + str(e)[:40] + "..."}))
    raise SystemExit(0)
print(json.dumps({"seconds": time.perf_counter() - start, "lengths": [
    r.reward_memory, r.transition_memory, r.policy_memory, r.value_memory,
    r.credit_assignment]}))
"""


def one_run(maze: str, T: int, method: str, limit: float, code: Path) -> dict:
    """The child's result, or ``{"stopped": limit}`` when it ran past ``limit`` seconds."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "PYTHONPATH": str(code)}
    try:
        done = subprocess.run([sys.executable, "-c", ONE_RUN, maze, str(T), method],
                              capture_output=True, text=True, timeout=limit, env=env,
                              cwd=code, check=True)
    except subprocess.TimeoutExpired:
        return {"stopped": limit}
    return json.loads(done.stdout.strip().splitlines()[-1])


def shown(result: dict | None, limit: float) -> str:
    """A result as a 9-character cell: seconds, ``> limit`` or ``-`` (refused or skipped)."""
    if result is None or "refused" in result:
        return f"{'-':>9}"
    if "stopped" in result:
        return f"{'> ' + format(limit, 'g'):>9}"
    return f"{result['seconds']:9.2f}"


def note(result: dict | None) -> str:
    if result is None:
        return "skipped (a smaller T was stopped or refused)"
    if "refused" in result:
        return "refused: " + result["refused"]
    if "stopped" in result:
        return "stopped; larger T skipped"
    return str(tuple(result["lengths"]))


def checkout(name: str, path: Path) -> Path:
    if not (path / "memrl_core" / "lengths").is_dir():
        raise SystemExit(f"{name} must be a checkout with memrl_core/lengths, got {path}")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=int, nargs="+", default=list(HORIZONS),
                        help="horizons of the scalable method (default 50 ... 1500)")
    parser.add_argument("--exact-T", type=int, nargs="+", default=list(EXACT_HORIZONS),
                        help="horizons of the exact method (default 4 ... 50)")
    parser.add_argument("--methods", nargs="+", choices=("scalable", "exact"),
                        default=["scalable", "exact"])
    parser.add_argument("--mazes", nargs="+", choices=("passive", "active"),
                        default=["passive", "active"])
    parser.add_argument("--limit", type=float, default=60.0,
                        help="seconds allowed per run (default 60)")
    parser.add_argument("--code", type=Path, default=Path(__file__).resolve().parents[1],
                        help="the checkout whose memrl_core is timed (default: this one)")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="a checkout timed beside --code at every horizon")
    args = parser.parse_args()
    for name, values in (("--T", args.T), ("--exact-T", args.exact_T)):
        if min(values) < 4:
            raise SystemExit(f"{name} must be >= 4 (the Active T-Maze's least), got "
                             f"{min(values)}")
    if not args.limit > 0:
        raise SystemExit(f"--limit must be > 0 seconds, got {args.limit}")
    code = checkout("--code", args.code)
    runs = {"code": code}
    if args.baseline is not None:
        runs = {"baseline": checkout("--baseline", args.baseline), "code": code}
    print(f"{os.cpu_count()} CPUs; limit {args.limit:g} s per run; " + "; ".join(
        f"{name} {path}" for name, path in runs.items()), flush=True)
    heads = "".join(f" {name:>9}" for name in runs)
    ratio = "  ratio" if len(runs) == 2 else ""
    print(f"{'maze':8} {'method':9} {'T':>5}{heads}{ratio}  load  lengths (m_reward, "
          f"m_transit, l_mem, l_value, c^M)", flush=True)
    for maze in args.mazes:
        for method in args.methods:
            horizons = sorted(args.T if method == "scalable" else args.exact_T)
            live = dict.fromkeys(runs, True)
            for T in horizons:
                if not any(live.values()):
                    break
                results = {name: one_run(maze, T, method, args.limit, path) if live[name]
                           else None for name, path in runs.items()}
                for name, result in results.items():
                    live[name] = result is not None and "seconds" in result
                cells = "".join(f" {shown(r, args.limit)}" for r in results.values())
                if ratio:
                    b, c = results["baseline"], results["code"]
                    both = all(r is not None and "seconds" in r for r in (b, c))
                    cells += (f" {b['seconds'] / c['seconds']:6.1f}x" if both
                              else f" {'-':>7}")
                last = results["code"] if results["code"] is not None else next(
                    (r for r in results.values() if r is not None), None)
                print(f"{maze:8} {method:9} {T:5d}{cells} {os.getloadavg()[0]:5.1f}  "
                      f"{note(last)}", flush=True)


if __name__ == "__main__":
    main()
