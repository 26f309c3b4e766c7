"""What a trained T-Maze agent reads at the junction: the probe behind "why a run waits at 0.5".

At the junction ``J`` the optimal policy turns towards the goal ``G`` shown at the oracle ``O``,
``T - 1`` steps earlier (Ni et al. 2023, Examples 1 and 2). An agent that remembers ``G`` has
``Q(h_T, up) > Q(h_T, down)`` when ``G`` is up and the reverse when it is down; an agent that does
not has the same Q-values at ``J`` whatever ``G`` was, and turns the same way every time (success
0.5). For a GPT, the attention of the junction step shows *why* it does not remember: the weight
it puts on the oracle's step.

On the Active T-Maze a run can also fail one step earlier, at the first: the optimal policy
steps left, away from the junction, to see the oracle, and no reward says so until the last step,
``T - 1`` steps later (credit-assignment length ``T``, Example 2). The Q-values of the first step
tell the two failures apart (:func:`credit_rows`): a run that remembers ``G`` at ``J`` (or
relearns it in a few dozen supervised updates) but whose greedy first action is not ``LEFT`` has
the memory the task needs and lacks the credit.

:func:`junction_readout` plays the optimal policy's history for each goal (so every agent is
probed on the same histories) and returns, per goal, the agent's Q-values at ``J`` and, for GPT,
each block's attention weight (mean over heads) from ``J`` to the oracle step and to ``J``
itself, with the logits behind them before any bound (the oracle's, and the largest of the
row: a soft cap ``c tanh(s / c)`` passes no gradient where they all lie far below ``-c``).
:func:`readout_run` loads a finished run folder and probes its final agent;
:func:`relearn` asks whether the network itself can still learn the goal at the junction;
:func:`junction_rows` collects the readouts that ``reproduce`` stored in ``runs.json``;
:func:`first_step_rows` sets the first step's Q-values beside the most any policy earns from
there and beside what the best memoryless policy earns.

On the Passive T-Maze a walk that reaches ``J`` can still end on no goal: :func:`junction_outcome`
names what the greedy policy does there for the two goals, and :func:`turn_explorations`
counts the training episodes in which epsilon alone would try a given turn with a given goal
(:func:`outcome_text` sets the two side by side).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from copy import deepcopy
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from memrl_core.agents.common import SequenceAgent, autocast
from memrl_core.agents.ddqn import epsilon_schedule
from memrl_core.envs.tmaze import DOWN, LEFT, UP
from memrl_core.envs.tmaze_policies import OptimalPolicy
from memrl_core.experiments.results import (
    ExperimentResults,
    RunResult,
    count_solved,
    travel_episodes,
)
from memrl_core.experiments.specs import ACTIVE, PASSIVE, Arm, ExperimentSpec
from memrl_core.models.gpt import GPTEncoder
from memrl_core.page import row_table, wrap
from memrl_core.train import TrainConfig, make_agent, read_checkpoint, read_json

GOALS = {"up": 1.0, "down": -1.0}  # the oracle's signal o_O[1] for G1 (up) and G2 (down)
SEES_ORACLE = 10
"""A junction step whose attention on the oracle is at least this many times a uniform row's,
``1/T``, sees the goal (:func:`outcome_text`): in the committed runs the weight lies either
within a few times ``1/T`` or near 0.5."""


def optimal_history(env_id: str, T: int, goal: float) -> tuple[np.ndarray, np.ndarray]:
    """The observations ``o_1..o_T`` and actions ``a_1..a_{T-1}`` of the optimal policy up to
    the junction of the T-Maze ``env_id``, in an episode whose oracle shows ``goal`` (+1 up,
    -1 down; the first of seeds 0, 1, ... that draws it)."""
    env = gym.make(env_id, T=T)
    policy = OptimalPolicy(env.unwrapped.active)
    for seed in range(64):
        obs, _ = env.reset(seed=seed)
        policy.reset(1)
        obs_l, act_l = [obs], []
        for _ in range(T - 1):
            a = int(policy(obs[None])[0])
            obs, *_ = env.step(a)
            obs_l.append(obs)
            act_l.append(a)
        if policy.goal_signal[0] == goal:
            return np.stack(obs_l), np.array(act_l)
    raise RuntimeError(f"no episode of 64 shows goal {goal}")  # probability 2^-64


def _inputs(agent: SequenceAgent, env_id: str,
            T: int) -> tuple[torch.Tensor, torch.Tensor, np.ndarray]:
    """The agent's inputs for the optimal history of each goal of :data:`GOALS`, in that order:
    observations ``[2, T, 2]`` and previous-action features ``[2, T, A]``; and the optimal
    actions before ``J`` that they come from, ``[2, T - 1]``."""
    histories = [optimal_history(env_id, T, goal) for goal in GOALS.values()]
    obs = torch.as_tensor(np.stack([h[0] for h in histories]), dtype=torch.float32,
                          device=agent.device)
    walk = np.stack([h[1] for h in histories])
    prev = torch.zeros(2, T, agent.history.action_dim, device=agent.device)
    prev[:, 1:] = agent.action_features(torch.as_tensor(walk, device=agent.device))
    return obs, prev, walk


@torch.no_grad()
def _read(agent: SequenceAgent, obs: torch.Tensor, prev: torch.Tensor, oracle: int,
          walk: np.ndarray | None = None) -> dict[str, Any]:
    """:func:`junction_readout` on the inputs of :func:`_inputs`; ``oracle``: the oracle's step;
    ``walk``: the optimal actions ``[goal, T - 1]`` before ``J``, to find where the greedy
    policy leaves them."""
    agent.eval()
    q = agent.q(agent.history(obs, prev)).float()  # [goal, step, action]
    seq = agent.history.seq
    maps = seq.attention(agent.history.embed(obs, prev)) if isinstance(seq, GPTEncoder) else []
    out: dict[str, Any] = {}
    for i, name in enumerate(GOALS):
        entry: dict[str, Any] = {"q": [round(float(v), 4) for v in q[i, -1]],
                                 "turn": int(q[i, -1].argmax()),
                                 "first_q": [round(float(v), 4) for v in q[i, 0]],
                                 "first_action": int(q[i, 0].argmax())}
        if walk is not None:
            off = np.flatnonzero(q[i, :-1].argmax(-1).cpu().numpy() != walk[i])
            entry["leaves"] = int(off[0]) + 1 if off.size else None
        if maps:
            entry["attn_oracle"] = [_sig3(w[i, :, -1, oracle].mean()) for w, _ in maps]
            entry["attn_self"] = [_sig3(w[i, :, -1, -1].mean()) for w, _ in maps]
            entry["logit_oracle"] = [_sig3(s[i, :, -1, oracle].mean()) for _, s in maps]
            entry["logit_max"] = [_sig3(s[i, :, -1].max()) for _, s in maps]
        out[name] = entry
    out["remembers"] = out["up"]["turn"] == UP and out["down"]["turn"] == DOWN
    return out


def _oracle_step(env_id: str, T: int) -> int:
    return int(gym.make(env_id, T=T).unwrapped.active)  # active: O is the second step


def junction_readout(agent: SequenceAgent, env_id: str, T: int) -> dict[str, Any]:
    """Per goal: ``q`` (the Q-values at ``J``, by action), ``turn`` (the greedy action there),
    ``first_q`` and ``first_action`` (the same at the first step, ``h_1 = o_1``), ``leaves``
    (the first step ``t < T`` where the greedy action is not the optimal walk's, ``None`` if
    none: the greedy episode of that goal is then the optimal history, and it ends on the goal
    exactly when ``turn`` follows it) and, for GPT,
    per block (mean over heads) ``attn_oracle`` / ``attn_self`` (the junction step's attention
    on the oracle step and on itself) and ``logit_oracle`` / ``logit_max`` (the logit on the
    oracle and the row's largest, before any bound); and ``remembers``: whether the greedy
    turn follows the goal."""
    obs, prev, walk = _inputs(agent, env_id, T)
    return _read(agent, obs, prev, _oracle_step(env_id, T), walk)


def relearn(agent: SequenceAgent, env_id: str, T: int, max_updates: int = 1000,
            check_every: int = 50, seed: int = 0) -> int | None:
    """How many supervised updates a copy of ``agent`` needs before it remembers the goal at
    the junction (:func:`junction_readout`), trained on the junction alone: batches of 32 of
    the optimal histories (random goals) ending in a random turn, with the task's terminal
    reward (1 if the turn goes towards the goal, else 0) as the target of ``Q(h_T, turn)``.
    ``0`` if it remembers already, ``None`` if not within ``max_updates``.

    Whether the RL loss or the network itself holds a run at 0.5: a fresh network learns this
    in a few dozen updates; one whose attention has collapsed cannot (its gradient towards the
    oracle is as small as its weight there)."""
    obs, prev, _ = _inputs(agent, env_id, T)
    oracle = _oracle_step(env_id, T)
    if _read(agent, obs, prev, oracle)["remembers"]:
        return 0
    copy = deepcopy(agent)
    optimiser = torch.optim.Adam([p for p in copy.parameters() if p.requires_grad],
                                 lr=copy.cfg.lr)
    towards = torch.tensor([UP, DOWN], device=copy.device)  # the turn that reaches each goal
    rng = torch.Generator().manual_seed(seed)
    with torch.random.fork_rng():  # dropout draws from the global generator
        torch.manual_seed(seed)
        for update in range(1, max_updates + 1):
            copy.train()
            goal = torch.randint(2, (32,), generator=rng).to(copy.device)
            turn = torch.where(torch.rand(32, generator=rng) < 0.5, UP, DOWN).to(copy.device)
            with autocast(copy.cfg.bf16, copy.device):
                q = copy.q(copy.history(obs[goal], prev[goal]))[:, -1].float()
            target = (turn == towards[goal]).float()
            loss = ((q.gather(-1, turn[:, None]).squeeze(-1) - target) ** 2).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            if update % check_every == 0 and _read(copy, obs, prev, oracle)["remembers"]:
                return update
    return None


@torch.no_grad()
def goal_effect_and_rounding(agent: SequenceAgent, env_id: str, T: int) -> tuple[float, float]:
    """At the junction of the optimal history of each goal (:func:`junction_readout`'s
    inputs): the goal's effect on the Q-values in float32, ``max_a |Q(h^up, a) - Q(h^down,
    a)|``, and how far bfloat16 autocast moves them, ``max |Q_bf16 - Q_fp32|`` over both
    goals and every action (dropout off)."""
    obs, prev, _ = _inputs(agent, env_id, T)
    agent.eval()
    q = []
    for bf16 in (False, True):
        with autocast(bf16, agent.device):
            q.append(agent.q(agent.history(obs, prev)).float()[:, -1])
    return float((q[0][0] - q[0][1]).abs().max()), float((q[1] - q[0]).abs().max())


def arithmetic_text(spec: ExperimentSpec, arm: Arm,
                    results: ExperimentResults | None = None) -> str:
    """:func:`goal_effect_and_rounding` of the freshly initialised agents of ``arm``'s full
    runs of the T-Maze sweep ``spec``, a line per ``T`` of its grid: the medians over its
    seeds of the effect and of the rounding, each seed's effect over its rounding and, from
    ``results`` (the sweep's trained runs), how many of its seeds ended at a success of 0.95
    or more."""
    seeds = spec.full.seeds
    lines = [wrap("The goal's effect on the junction's Q-values (float32) and bfloat16's "
                  "rounding of them, freshly initialised networks"
                  + (f"; solved: the runs of {results.spec.name} that end at 0.95 or more"
                     if results is not None else "") + ":"),
             f"{'T':>5} {'effect':>8} {'rounding':>9}  effect / rounding, seeds "
             f"{', '.join(map(str, seeds))}" + ("  solved" if results is not None else "")]
    for T in spec.full.grid:
        pairs = [goal_effect_and_rounding(spec.run("full", arm, T, s).build_agent(),
                                          spec.env, T) for s in seeds]
        effect, rounding = (float(np.median(v)) for v in zip(*pairs, strict=True))
        line = f"{T:5d} {effect:8.1e} {rounding:9.1e}  " + " ".join(
            f"{e / r:5.2f}" for e, r in pairs)
        if results is not None:
            runs = results.select(arm, T)
            line += f"  {count_solved(runs)}/{len(runs)}"
        lines.append(line)
    return "\n".join(lines)


def _oracle_weight(readout: dict[str, Any]) -> float:
    """The junction step's first-block attention on the oracle in ``readout``, the larger of
    the two goals' (a run that remembers needs to look for one goal only)."""
    return max(readout[g]["attn_oracle"][0] for g in GOALS)


def _sig3(x: torch.Tensor) -> float:
    """``x`` to three significant digits (weights of 1e-6 stay visible)."""
    return float(f"{float(x):.3g}")


def readout_run(run_dir: str | Path) -> dict[str, Any]:
    """:func:`junction_readout` of the agent saved in the finished T-Maze run ``run_dir``,
    with ``relearn``: what :func:`relearn` gives for it."""
    run_dir = Path(run_dir)
    saved = read_json(run_dir / "config.json")
    config = TrainConfig.from_json(saved["config"])
    state = read_checkpoint(config, run_dir)
    if state is None:
        raise FileNotFoundError(f"{run_dir / 'checkpoint.pt'}: no checkpoint to read")
    env = gym.make(config.env, **config.env_kwargs_full())
    agent = make_agent(config, env.observation_space, env.action_space, saved["horizon"], "cpu")
    agent.load_full_state_dict(state["agent"])
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads or 1)  # as the run trained: these models are small
    try:
        return {**junction_readout(agent, config.env, config.T),
                "relearn": relearn(agent, config.env, config.T)}
    finally:
        torch.set_num_threads(threads)


def _row(r: RunResult, j: dict[str, Any]) -> dict[str, Any]:
    """The columns every probe table starts with: the run, its final success, and whether it
    remembers the goal at ``J``."""
    return {"run_id": r.run_id, "arm": r.arm, "T": r.T, "seed": r.seed,
            "success": r.meta["final_success"], "remembers": j["remembers"]}


def junction_rows(results: ExperimentResults) -> list[dict[str, Any]]:
    """One row per GPT run of ``results`` whose ``runs.json`` holds its junction readout:
    ``run_id, arm, T, seed, success`` (final), ``remembers``, the junction step's first-block
    attention on the oracle and on itself (the larger of the two goals for ``oracle``: a run
    that remembers needs to look for one goal only; the smaller for ``self``), and, only
    where the readout has them, ``logit_max`` (the larger of the two goals' largest first-block
    logits, before any bound) and ``relearn`` (:func:`relearn`)."""
    rows = []
    for r in sorted(results.runs, key=lambda r: (r.T, r.arm.key, r.seed)):
        j = r.meta.get("junction")
        if r.arm.encoder != "gpt" or not j:
            continue
        row = _row(r, j) | {"oracle": _oracle_weight(j),
                            "self": min(j[g]["attn_self"][0] for g in GOALS)}
        if "logit_max" in j["up"]:
            row["logit_max"] = max(j[g]["logit_max"][0] for g in GOALS)
        rows.append(row | ({"relearn": j["relearn"]} if "relearn" in j else {}))
    return rows


def _active_readouts(results: tuple[ExperimentResults | None, ...],
                     key: str) -> list[tuple[RunResult, dict[str, Any]]]:
    """The Active T-Maze runs of ``results`` (``None`` skipped; a run that two sweeps share
    counts once) whose stored readout has ``key``, with that readout, by arm, ``T`` and seed."""
    runs = {r.run_id: r for res in results if res is not None for r in res.runs}
    return [(r, j) for r in sorted(runs.values(), key=lambda r: (r.arm.key, r.T, r.seed))
            if r.meta["config"]["env"] == ACTIVE and (j := r.meta.get("junction"))
            and key in j["up"]]


def credit_rows(*results: ExperimentResults | None) -> list[dict[str, Any]]:
    """One row per Active T-Maze run of ``results`` (``None`` skipped; a run that two sweeps
    share counts once) whose ``runs.json`` holds the first-step readout: ``run_id, arm, T,
    seed, success`` (final), ``remembers`` and ``relearn`` (at ``J``, as in
    :func:`junction_rows`) and ``steps_left``: whether the greedy first action is ``LEFT``,
    towards the oracle (the first observation shows no goal, so it is the same for both)."""
    return [_row(r, j) | {"relearn": j.get("relearn"),
                          "steps_left": all(j[g]["first_action"] == LEFT for g in GOALS)}
            for r, j in _active_readouts(results, "first_action")]


def _count(n: int, one: str, many: str) -> str:
    """``n`` and the verb that agrees with it: ``1 remembers``, ``3 remember``."""
    return f"{n} {one if n == 1 else many}"


def _by_arm_and_T(rows: list[dict[str, Any]]) -> list[tuple[Any, list[tuple[int, list]]]]:
    """The rows of a probe table by arm (in the order of their keys) and, within each arm, by
    ``T``: ``[(arm, [(T, rows), ...]), ...]``."""
    return [(arm, [(T, [r for r in rows if (r["arm"], r["T"]) == (arm, T)])
                   for T in sorted({r["T"] for r in rows if r["arm"] == arm})])
            for arm in sorted({r["arm"] for r in rows}, key=lambda a: a.key)]


def credit_text(rows: list[dict[str, Any]], solved: float = 0.9) -> str:
    """:func:`credit_rows` as a table, a line per (arm, T): the runs, their mean final success,
    how many remember the goal at ``J``, the most supervised updates that those that do not
    need to relearn it (``-``: some do not within the probe's budget), and how many step left
    first; then what the runs below ``solved`` lack, counted."""
    lines = [f"{'':10s} {'runs':>4s} {'final':>6s} {'remember':>9s} {'relearn':>8s} "
             f"{'left':>5s}"]
    for arm, by_T in _by_arm_and_T(rows):
        lines.append(arm.label)
        for T, group in by_T:
            again = [r["relearn"] for r in group if not r["remembers"]]
            most = "" if not again else "-" if None in again else str(max(again))
            lines.append(f"  T = {T:<4d} {len(group):4d} "
                         f"{np.mean([r['success'] for r in group]):6.2f} "
                         f"{sum(r['remembers'] for r in group):9d} {most:>8s} "
                         f"{sum(r['steps_left'] for r in group):5d}")
    low = [r for r in rows if r["success"] < solved]
    high = [r for r in rows if r["success"] >= solved]
    right = [r for r in low if not r["steps_left"]]
    text = [f"Of the {_count(len(low), 'run that ends', 'runs that end')} below a final "
            f"success of {solved:g}, "
            f"{_count(len(right), 'does', 'do')} not step left first."]
    if right:
        keep = [r for r in right if r["remembers"]]
        able = [r for r in right if not r["remembers"] and r["relearn"] is not None]
        text.append(f"Of those, {_count(len(keep), 'remembers', 'remember')} the goal at the "
                    "junction when led there along the optimal path" + (
                        f", and {_count(len(able), 'more relearns', 'more relearn')} it within "
                        f"{max(r['relearn'] for r in able)} supervised updates"
                        if able else "") + ".")
        if len(keep) + len(able) == len(right):
            text.append("Their networks can carry the goal to the junction; what they miss "
                        "is the first step, whose reward comes only at the end.")
    if high:
        text.append(f"Of the {_count(len(high), 'run', 'runs')} at or above {solved:g}, "
                    f"{_count(sum(r['steps_left'] for r in high), 'steps', 'step')} left first.")
    return "\n".join(lines) + "\n\n" + wrap(" ".join(text), indent="")


def first_step_rows(*results: ExperimentResults | None) -> list[dict[str, Any]]:
    """One row per Active T-Maze run of ``results`` (as :func:`credit_rows`) with ``q1``, the
    largest Q-value of its final agent at the first step (over the four actions), and
    ``bound``, ``gamma^(T - 1)``: the most any policy earns from the first step, since every
    reward is at most 0 but the last, at most 1 and ``T - 1`` steps later; ``guess``,
    ``gamma^(T - 1) / 2``: what the best memoryless policy earns from there, which walks right
    with no penalty and guesses at ``J``, so that its last reward is 1 for one goal of two;
    ``episodes``, those it trained, and ``travel``, those the last reward takes to reach the
    first step's value at its protocol (:func:`~.results.travel_episodes`)."""
    rows = []
    for r, j in _active_readouts(results, "first_q"):
        c = TrainConfig.from_json(r.meta["config"])
        agent = c.agent_config()
        bound = agent.gamma ** (r.T - 1)
        rows.append({"run_id": r.run_id, "arm": r.arm, "T": r.T, "seed": r.seed,
                     "q1": max(j["up"]["first_q"]), "bound": bound, "guess": bound / 2,
                     "episodes": c.num_episodes,
                     "travel": travel_episodes(r.T, agent.tau, c.updates_for_episode(r.T))})
    return rows


def first_step_text(rows: list[dict[str, Any]]) -> str:
    """:func:`first_step_rows` as a table, a line per (arm, T): the runs, the bound, the
    memoryless walk's value, the smallest and the largest of their ``q1``, how many lie above
    the bound, and the episodes the runs trained beside those the last reward takes to reach
    the first step; then how many runs lie above the bound, and by how much at most; which of
    0 (no credit yet), the walk's value (the credit of a walk that guesses) and the bound
    (the credit of the step left) the others lie nearest; and how many trained fewer episodes
    than that travel takes."""
    lines = [f"{'':10s} {'runs':>4s} {'bound':>6s} {'guess':>6s} {'largest Q(h_1, a)':>18s} "
             f"{'above':>6s} {'trained':>8s} {'travel':>7s}"]
    for arm, by_T in _by_arm_and_T(rows):
        lines.append(arm.label)
        for T, group in by_T:
            spread = "{:.2f} to {:.2f}".format(*_q1_range(group))
            lines.append(f"  T = {T:<5d} {len(group):4d} {group[0]['bound']:6.2f} "
                         f"{group[0]['guess']:6.2f} {spread:>18s} "
                         f"{sum(r['q1'] > r['bound'] for r in group):6d} "
                         f"{_span([r['episodes'] for r in group]):>8s} "
                         f"{_span([round(r['travel']) for r in group]):>7s}")
    above = [r for r in rows if r["q1"] > r["bound"]]
    short = [r for r in rows if r["episodes"] < r["travel"]]
    text = (f"{len(above)} of {len(rows)} runs value the first step above the most any "
            "policy earns from it")
    if above:
        text += f", at most {max(r['q1'] / r['bound'] for r in above):.1f} times that bound"
    if under := [r for r in rows if r["q1"] <= r["bound"]]:
        nearest = [_nearest_mark(r) for r in under]
        text += (f". Of the {len(under)} under it, {nearest.count('0')} lie nearest 0 (no "
                 f"credit has arrived), {nearest.count('guess')} nearest the value of the "
                 "memoryless walk that guesses at the junction (the credit of that walk) and "
                 f"{nearest.count('bound')} nearest the bound (the credit of the step left)")
    text += (f". {len(short)} trained fewer episodes than the last reward takes to reach the "
             "first step, one step back per lag of the target network")
    if short:
        lo, hi = _q1_range(short)
        text += f": their largest Q(h_1, a) lies between {lo:.2f} and {hi:.2f}"
        if long := [r for r in rows if r["episodes"] >= r["travel"]]:
            lo, hi = _q1_range(long)
            text += f", against {lo:.2f} to {hi:.2f} in the {len(long)} others"
    return "\n".join(lines) + "\n\n" + wrap(text + ".", indent="")


def _nearest_mark(row: dict[str, Any]) -> str:
    """Which of ``0``, the memoryless walk's value (``guess``) and the ``bound`` lies nearest
    the row's ``q1``."""
    marks = {"0": 0.0, "guess": row["guess"], "bound": row["bound"]}
    return min(marks, key=lambda k: abs(row["q1"] - marks[k]))


def _q1_range(rows: list[dict[str, Any]]) -> tuple[float, float]:
    """The smallest and the largest ``q1`` of ``rows``."""
    return min(r["q1"] for r in rows), max(r["q1"] for r in rows)


def _span(values: list[int]) -> str:
    """``12`` if every value is 12, else ``10-12``."""
    return f"{min(values)}" if min(values) == max(values) else f"{min(values)}-{max(values)}"


def walk_text(results: ExperimentResults) -> str:
    """What each run of ``results`` whose readout has ``leaves`` does with the goal: a line per
    run with its final success, whether it remembers the goal at ``J``, the supervised updates
    it needs to relearn it, and per goal the step where its greedy walk leaves the optimal one
    (``-``: it walks to ``J``); then the runs that remember the goal at ``J`` but, for some goal,
    leave the walk before it, counted: their memory is there, and it turns them too early."""
    runs = sorted(results.runs, key=lambda r: (r.T, r.arm.key, r.seed))
    rows: list[tuple[str, str]] = []
    read, early = [], []
    for r in runs:
        j = r.meta.get("junction")
        if not j or "leaves" not in j["up"]:
            continue
        read.append(r)
        leaves = [j[g]["leaves"] for g in GOALS]
        again = j.get("relearn")
        rows.append((r.run_id.removeprefix("passive-"),
                     f"{r.meta['final_success']:5.2f} {str(j['remembers']):>9s} "
                     f"{'-' if again is None else again:>7} "
                     f"{', '.join('-' if t is None else str(t) for t in leaves):>17s}"))
        if j["remembers"] and any(t is not None for t in leaves):
            early.append(r)
    text = (f"Runs that remember the goal at the junction and still leave the walk before it "
            f"for a goal: {len(early)} of {len(read)}. The goal they carry turns them "
            "early." if early else "No run that remembers the goal at the junction leaves the "
            "walk before it.")
    lines = row_table("run", f"{'final':>5s} {'remembers':>9s} {'relearn':>7s} "
                             f"{'leaves (up, down)':>17s}", rows)
    return "\n".join(lines) + "\n\n" + wrap(text, indent="")


# -- what a walk does at the junction ----------------------------------------------------------

OUTCOMES = ("remembers", "one goal", "guesses", "stops", "leaves the walk", "other")
"""What a Passive T-Maze run's greedy policy does with the goal (:func:`junction_outcome`)."""


def junction_outcome(readout: dict[str, Any]) -> str:
    """One of :data:`OUTCOMES` for a :func:`junction_readout` of Passive T-Maze: ``leaves the
    walk`` if, for some goal, the greedy policy leaves the optimal walk before ``J`` (the
    readout at ``J`` is then off its path); else, by its turns at ``J`` for the two goals:
    ``remembers`` (each towards its goal), ``one goal`` (towards one goal, and not towards the
    other: the turns differ, so the goal reached ``J``), ``guesses`` (the same turn, up or down,
    for both: the best memoryless policy), ``stops`` (neither turns: it stays at ``J`` or steps
    back, and ends on no goal), ``other`` (any other pair)."""
    if any(readout[g].get("leaves") is not None for g in GOALS):
        return "leaves the walk"
    towards = {"up": UP, "down": DOWN}
    turns = {g: readout[g]["turn"] for g in GOALS}
    hits = sum(turns[g] == towards[g] for g in GOALS)
    if hits == 2:
        return "remembers"
    if hits == 1 and turns["up"] != turns["down"]:
        return "one goal"
    if all(t in (UP, DOWN) for t in turns.values()) and turns["up"] == turns["down"]:
        return "guesses"
    if all(t not in (UP, DOWN) for t in turns.values()):
        return "stops"
    return "other"


def turn_explorations(config: TrainConfig, schedule_episodes: int | None = None) -> float:
    """The expected number of the training episodes of the Passive T-Maze run ``config`` in
    which exploration alone takes one given turn at ``J`` with one given goal, if the greedy
    policy walked the corridor from the first episode and turned elsewhere.

    An epsilon-greedy step keeps the greedy action ``right`` unless it explores (probability
    ``epsilon``) and draws one of the 3 other actions of 4, so the walk reaches ``J`` with
    probability ``(1 - 3 epsilon / 4)^(T - 1)``; there it draws the given turn with
    probability ``epsilon / 4``, and the episode shows the given goal with probability 1/2.
    Epsilon is the agent's schedule at the start of each round of ``num_envs`` episodes. The
    count is of epsilon's random actions only: a greedy policy whose values at ``J`` lie close
    together also tries other turns as its estimates move.

    ``schedule_episodes`` is the budget over which the schedule ran: ``num_episodes``, or for
    a continuation (:func:`~memrl_core.train.continue_run`) its source's, after which epsilon
    stays at its final value."""
    if config.env != PASSIVE or not config.num_episodes:
        raise ValueError("config must be a Passive T-Maze run with a num_episodes budget, got "
                         f"env={config.env!r}, num_episodes={config.num_episodes}")
    schedule = config.num_episodes if schedule_episodes is None else schedule_episodes
    if not 1 <= schedule <= config.num_episodes:
        raise ValueError(f"schedule_episodes must be in [1, {config.num_episodes}] (the run's "
                         f"num_episodes), got {schedule_episodes}")
    agent, T, n = config.agent_config(), config.T, config.num_envs
    end = 1.0 / T if agent.epsilon_end is None else agent.epsilon_end
    total = 0.0
    for start in range(0, config.num_episodes, n):
        eps = epsilon_schedule(start / schedule, agent.epsilon_start, end,
                               agent.epsilon_fraction)
        episodes = min(n, config.num_episodes - start)
        total += episodes * 0.5 * (1 - 0.75 * eps) ** (T - 1) * eps / 4
    return total


def spec_explorations(spec: ExperimentSpec, T: int, budget: str = "full") -> float:
    """:func:`turn_explorations` of the Passive T-Maze runs of ``spec`` at ``T`` (epsilon's
    schedule is the same for all its arms and seeds there); for a sweep that continues
    another, epsilon ran its schedule over the source's episodes."""
    b = spec.budget(budget)
    run = spec.run(budget, spec.arms[0], T, b.seeds_at(T)[0])
    source = run.source.config().num_episodes if run.source else None
    return turn_explorations(run.config(), source)


def outcome_text(sweeps: Sequence[ExperimentResults], min_T: int = 50) -> str:
    """Per sweep and ``T >= min_T``, the GPT runs of ``sweeps`` with a junction readout counted
    by :func:`junction_outcome`, and the expected explorations of their protocol
    (:func:`spec_explorations`), a row each (:func:`~memrl_core.page.row_table`); then, for
    the runs below a final success of 0.95 that walk to ``J``, how many stop there
    (with the largest size of their Q-values at ``J``), guess, and carry the goal there (they
    turn by it, for one goal), and how much of the junction step's attention those put on the
    oracle, against the ``1/T`` of a uniform row; last, how many of those that stop or guess
    look at the oracle with at least :data:`SEES_ORACLE` times that."""
    short = {"remembers": "rem", "one goal": "one", "guesses": "guess", "stops": "stop",
             "leaves the walk": "leave", "other": "other"}
    header = (f"{'T':>4s} " + " ".join(f"{short[o]:>5s}" for o in OUTCOMES)
              + f" {'explored':>8s}")
    rows: list[tuple[str, str]] = []  # (sweep, its cells at one T)
    low: list[tuple[RunResult, str]] = []
    for res in sweeps:
        for T in (T for T in res.Ts if T >= min_T):
            runs = [r for r in res.runs if r.T == T and r.arm.encoder == "gpt"
                    and r.meta.get("junction")]
            if not runs:
                continue
            kinds = [junction_outcome(r.meta["junction"]) for r in runs]
            low += [(r, k) for r, k in zip(runs, kinds, strict=True)
                    if r.meta["final_success"] < 0.95]
            explored = f"{spec_explorations(res.spec, T, res.budget):.2f}"
            rows.append((res.spec.name, f"{T:4d} "
                         + " ".join(f"{kinds.count(o):5d}" for o in OUTCOMES)
                         + f" {explored:>8s}"))
    lines = row_table("", header, rows)
    walked = [(r, k) for r, k in low if k not in ("leaves the walk", "other")]
    counts = Counter(k for _, k in walked)
    carry = [r for r, k in walked if k == "one goal"]
    stop = [r for r, k in walked if k == "stops"]
    parts = [f"{len(stop)} stop there"]
    if stop:
        q = max(abs(v) for r in stop for g in GOALS for v in r.meta["junction"][g]["q"])
        parts[0] += f" (no value at their junction is further than {q:.2f} from 0)"
    parts.append(f"{counts['guesses']} guess")
    if counts["remembers"]:
        parts.append(f"{counts['remembers']} remember the goal at their end (their final "
                     "success averages earlier evaluations too)")
    parts.append(f"{len(carry)} turn by the goal for one goal only")
    if carry:
        weights = [_oracle_weight(r.meta["junction"]) * r.T for r in carry]
        parts[-1] += (f", with {_span([round(w) for w in weights]).replace('-', ' to ')} "
                      "times a uniform row's attention on the oracle")
    text = (f"Of the {_count(len(low), 'run', 'runs')} below 0.95 here, "
            f"{_count(len(walked), 'walks', 'walk')} the corridor to the junction; of those, "
            + ", ".join(parts[:-1]) + " and " + parts[-1] + ".")
    stuck = stop + [r for r, k in walked if k == "guesses"]
    if stuck:
        see = [r for r in stuck if _oracle_weight(r.meta["junction"]) * r.T >= SEES_ORACLE]
        others = len(stuck) - len(see)
        text += (f" Of the {len(stuck)} that stop or guess, "
                 f"{_count(len(see), 'looks', 'look') if see else 'none looks'} at the "
                 f"oracle from the junction with at least {SEES_ORACLE} times a uniform row's "
                 "attention" + (", and so sees the goal there" if see else "")
                 + (f"; the attention of the other {others} has not found the oracle"
                    if see and others else ": their attention has not found it"
                    if others else "") + ".")
    return "\n".join(lines) + "\n\n" + wrap(text, indent="")
