"""Seconds to compute every length of the Passive and Active T-Mazes against the horizon T.

    .venv/bin/python benchmarks/bench_lengths.py                  # T = 50 ... 1500
    .venv/bin/python benchmarks/bench_lengths.py --T 50 100 200   # any horizons
    .venv/bin/python benchmarks/bench_lengths.py --limit 120      # seconds allowed per run
    .venv/bin/python benchmarks/bench_lengths.py --code DIR       # time another checkout
    .venv/bin/python benchmarks/bench_lengths.py --baseline DIR   # and DIR beside it
    .venv/bin/python benchmarks/bench_lengths.py --table1         # every Table 1 model

Each run is one ``analyze`` call (the full analysis: memory lengths, l_mem(pi*), l_value(pi*),
c^M) with ``method`` scalable (belief merging) or exact (brute force), in a fresh process on
one thread, so that a run past ``--limit`` seconds can be stopped. The exact method runs on
its own horizons (``--exact-T``, small: it enumerates about 4^(T-1) histories) and the
scalable one on ``--T``. Once a run of a series (task, method, checkout) is stopped or refused
(the model is too large for the method), the series' larger horizons are skipped.
``--table1`` runs every row of Table 1 that has a finite model with a horizon
(:data:`memrl_core.lengths.table1.TABLE1`) instead of the two mazes, scalable only, and says
where each stops: refused (which limit), stopped (``--limit``) or failed (for instance out
of memory while the model itself is built: its ``P`` is a dense ``S x A x S`` array).

On a shared machine the seconds grow with the load: every row shows the 1-minute load
average (``os.getloadavg``) when it finished, out of the machine's CPUs. With ``--baseline``
each horizon is timed with the baseline checkout and then with ``--code``, one right after
the other, and the row shows their ratio, which the load inflates far less than the seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

HORIZONS = (50, 100, 200, 300, 500, 700, 1000, 1500)
EXACT_HORIZONS = (4, 6, 8, 10, 12, 50)
MAZES = ("passive", "active")
ONE_RUN = """
import json, sys, time
from memrl_core.lengths import ModelTooLargeError, analyze
from memrl_core.lengths.table1 import TABLE1
from memrl_core.lengths.tasks import active_tmaze, passive_tmaze
task, T, method = sys.argv[1], int(sys.argv[2]), sys.argv[3]
start = time.perf_counter()
try:
    if task in ("passive", "active"):
        model = (passive_tmaze if task == "passive" else active_tmaze)(T)
    else:
        model = next(e for e in TABLE1 if e.name == task).model(T)
    built = time.perf_counter()
    print(json.dumps({"built": built - start}), flush=True)
    r = analyze(model, method=method)
except ModelTooLargeError as e:
    print(json.dumps({"refused": str(e)[:90] + "..."}))
    raise SystemExit(0)
except MemoryError:
    print(json.dumps({"failed": f"out of memory after {time.perf_counter() - start:.0f} s"}))
    raise SystemExit(0)
print(json.dumps({"seconds": time.perf_counter() - built, "lengths": [
    r.reward_memory, r.transition_memory, r.policy_memory, r.value_memory,
    r.credit_assignment], "states": model.num_states, "build": built - start}))
"""


def one_run(task: str, T: int, method: str, limit: float, code: Path,
            memory_gb: float) -> dict:
    """The child's result, ``{"stopped": limit}`` when it ran past ``limit`` seconds, or
    ``{"failed": why}`` when it died; its address space is capped at ``memory_gb`` GiB, so a
    model too large for memory fails alone instead of crowding the machine."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "PYTHONPATH": str(code)}
    cap = int(memory_gb * 2**30)

    def limit_memory() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    try:
        done = subprocess.run([sys.executable, "-c", ONE_RUN, task, str(T), method],
                              capture_output=True, text=True, timeout=limit, env=env,
                              cwd=code, preexec_fn=limit_memory)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        built = [json.loads(line)["built"] for line in out.splitlines() if '"built"' in line]
        return {"stopped": limit, "built": built[0] if built else None}
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
        return {"failed": last[:90]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def shown(result: dict | None, limit: float) -> str:
    """A result as a 9-character cell: seconds, ``> limit`` or ``-`` (refused or skipped)."""
    if result is None or "refused" in result or "failed" in result:
        return f"{'-':>9}"
    if "stopped" in result:
        return f"{'> ' + format(limit, 'g'):>9}"
    return f"{result['seconds']:9.2f}"


def note(result: dict | None) -> str:
    if result is None:
        return "skipped (a smaller T was stopped or refused)"
    if "refused" in result:
        return "refused: " + result["refused"]
    if "failed" in result:
        return "failed: " + result["failed"]
    if "stopped" in result:
        where = ("while the model was built" if result.get("built") is None else
                 f"in the analysis (model built in {result['built']:.1f} s)")
        return f"stopped {where}; larger T skipped"
    return f"{tuple(result['lengths'])}, S = {result['states']}, built in {result['build']:.1f} s"


def table1_tasks(code: Path) -> list[str]:
    """The rows of Table 1 with a model (names as in ``TABLE1``), read in a child of ``code``;
    a row whose builder or model note an earlier row has (the same model) is left out."""
    listing = ("import json; from memrl_core.lengths.table1 import TABLE1\n"
               "seen, names = set(), []\n"
               "for e in TABLE1:\n"
               "    if e.has_model and not {e.build, e.model_note} & seen:\n"
               "        names.append(e.name)\n"
               "    seen |= {e.build, e.model_note}\n"
               "print(json.dumps(names))")
    done = subprocess.run([sys.executable, "-c", listing], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(code)}, cwd=code, check=True)
    return json.loads(done.stdout)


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
    parser.add_argument("--mazes", nargs="+", choices=MAZES, default=list(MAZES))
    parser.add_argument("--table1", action="store_true",
                        help="every Table 1 model with a horizon instead of the mazes")
    parser.add_argument("--limit", type=float, default=60.0,
                        help="seconds allowed per run (default 60)")
    parser.add_argument("--memory-gb", type=float, default=8.0,
                        help="memory allowed per run, GiB (default 8)")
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
    if not args.memory_gb >= 1:
        raise SystemExit(f"--memory-gb must be >= 1, got {args.memory_gb}")
    code = checkout("--code", args.code)
    runs = {"code": code}
    if args.baseline is not None:
        runs = {"baseline": checkout("--baseline", args.baseline), "code": code}
    print(f"{os.cpu_count()} CPUs; limit {args.limit:g} s and {args.memory_gb:g} GiB per run; "
          + "; ".join(
        f"{name} {path}" for name, path in runs.items()), flush=True)
    heads = "".join(f" {name:>9}" for name in runs)
    ratio = "  ratio" if len(runs) == 2 else ""
    print(f"{'task':8} {'method':9} {'T':>5}{heads}{ratio}  load  lengths (m_reward, "
          f"m_transit, l_mem, l_value, c^M)", flush=True)
    tasks, methods = list(args.mazes), list(args.methods)
    if args.table1:
        tasks, methods = table1_tasks(code), ["scalable"]
    for task in tasks:
        for method in methods:
            horizons = sorted(args.T if method == "scalable" else args.exact_T)
            live = dict.fromkeys(runs, True)
            for T in horizons:
                if not any(live.values()):
                    break
                results = {name: one_run(task, T, method, args.limit, path, args.memory_gb)
                           if live[name]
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
                print(f"{task[:8]:8} {method:9} {T:5d}{cells} {os.getloadavg()[0]:5.1f}  "
                      f"{note(last)}", flush=True)


if __name__ == "__main__":
    main()
