"""The junction probe: the optimal histories it plays, and the attention maps it reads."""

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest
import torch

import memrl_core.envs  # noqa: F401  (registers the T-Mazes)
from memrl_core.envs import tmaze
from memrl_core.envs.tmaze import DOWN, LEFT, RIGHT, UP, ActiveTMazeVectorEnv
from memrl_core.envs.tmaze_policies import MarkovianPolicy
from memrl_core.experiments import get_experiment
from memrl_core.experiments.junction import (
    credit_rows,
    credit_text,
    first_step_rows,
    first_step_text,
    goal_effect_and_rounding,
    junction_outcome,
    junction_readout,
    optimal_history,
    outcome_text,
    relearn,
    turn_explorations,
)
from memrl_core.experiments.results import ExperimentResults, RunResult
from memrl_core.experiments.specs import GPT_1_QK, GPT_2_QK, LSTM
from memrl_core.models import ModelConfig
from memrl_core.models.gpt import GPTEncoder
from memrl_core.train import TrainConfig, make_agent, play

torch.set_num_threads(1)
PASSIVE, ACTIVE = "memrl/PassiveTMaze-v0", "memrl/ActiveTMaze-v0"


@pytest.mark.parametrize("goal", [1.0, -1.0])
def test_optimal_history_of_the_passive_maze(goal):
    """Examples 1: the oracle is the start, the corridor is walked right T - 1 times, and the
    last observation is the junction's (1, 0); the goal bit is seen at step 1 only."""
    obs, acts = optimal_history(PASSIVE, 7, goal)
    assert obs.shape == (7, 2) and acts.tolist() == [RIGHT] * 6
    assert obs[0].tolist() == [0.0, goal]
    assert (obs[1:-1] == 0).all() and obs[-1].tolist() == [1.0, 0.0]


@pytest.mark.parametrize("goal", [1.0, -1.0])
def test_optimal_history_of_the_active_maze(goal):
    """Example 2: one step left to the oracle (seen at step 2), then right to the junction."""
    obs, acts = optimal_history(ACTIVE, 8, goal)
    assert acts.tolist() == [LEFT] + [RIGHT] * 6
    assert obs[1].tolist() == [0.0, goal] and obs[0, 1] == 0 and obs[-1].tolist() == [1.0, 0.0]


def test_attention_maps_are_causal_rows_that_rebuild_the_block():
    """Each map's rows sum to 1 and are zero above the diagonal, and the first block's output
    rebuilt from its map (weights @ values, projection, MLP) equals the encoder's own."""
    torch.manual_seed(0)
    enc = GPTEncoder(5, 16, num_layers=1, num_heads=1, dropout=0.0, max_len=12).eval()
    x = torch.randn(2, 9, 5)
    ((w, s),) = enc.attention(x)
    assert w.shape == (2, 1, 9, 9)
    assert torch.allclose(w.sum(-1), torch.ones(2, 1, 9), atol=1e-6)
    assert (w.triu(1) == 0).all()
    block = enc.blocks[0]
    with torch.no_grad():
        u = enc.inp(x) + enc.pe[:9]
        v = block.ln1(u) @ block.attn.qkv.weight[32:].T + block.attn.qkv.bias[32:]
        u = u + block.attn.proj(w[:, 0] @ v)
        u = u + block.mlp(block.ln2(u))
        assert torch.allclose(enc.ln_f(u), enc(x), atol=1e-5)
        # the logits are q.k / sqrt(d) of the same projections, and the weights their causal
        # softmax (no bound here)
        h = block.ln1(enc.inp(x) + enc.pe[:9])
        q = h @ block.attn.qkv.weight[:16].T + block.attn.qkv.bias[:16]
        k = h @ block.attn.qkv.weight[16:32].T + block.attn.qkv.bias[16:32]
        assert torch.allclose(s[:, 0], q @ k.transpose(1, 2) / 4.0, atol=1e-5)
        masked = s[:, 0].masked_fill(torch.ones(9, 9, dtype=torch.bool).triu(1), float("-inf"))
        assert torch.allclose(w[:, 0], masked.softmax(-1), atol=1e-6)


def test_readout_of_an_untrained_gpt_agent():
    """Shapes and bounds of the probe, and ``remembers`` as its definition says."""
    cfg = TrainConfig(env=PASSIVE, T=6, model=ModelConfig(encoder="gpt", layers=2, heads=2),
                      num_episodes=1)
    env = gym.make(PASSIVE, T=6)
    torch.manual_seed(0)
    agent = make_agent(cfg, env.observation_space, env.action_space, 6, "cpu")
    out = junction_readout(agent, PASSIVE, 6)
    for goal in ("up", "down"):
        e = out[goal]
        assert len(e["q"]) == 4 and e["turn"] == int(np.argmax(e["q"]))
        assert len(e["attn_oracle"]) == len(e["attn_self"]) == len(e["logit_max"]) == 2
        assert all(o <= m for o, m in zip(e["logit_oracle"], e["logit_max"], strict=True))
        assert all(0.0 <= a <= 1.0 for a in e["attn_oracle"] + e["attn_self"])
    assert out["remembers"] == (out["up"]["turn"] == UP and out["down"]["turn"] == DOWN)


def test_relearn_teaches_a_fresh_agent_without_touching_it_or_the_global_rng():
    """A fresh GPT at T = 6 learns the one bit at the junction within the budget; the probe
    trains a copy (the agent's weights stay as they were), is deterministic, and leaves torch's
    global random state where it was."""
    cfg = TrainConfig(env=PASSIVE, T=6, model=ModelConfig(encoder="gpt"), num_episodes=1)
    env = gym.make(PASSIVE, T=6)
    torch.manual_seed(1)
    agent = make_agent(cfg, env.observation_space, env.action_space, 6, "cpu")
    before = {k: v.clone() for k, v in agent.state_dict().items()}
    assert not junction_readout(agent, PASSIVE, 6)["remembers"]
    state = torch.get_rng_state()
    n = relearn(agent, PASSIVE, 6, max_updates=400, check_every=20)
    assert torch.equal(torch.get_rng_state(), state)
    assert n is not None and 0 < n <= 400 and n % 20 == 0
    assert all(torch.equal(v, agent.state_dict()[k]) for k, v in before.items())
    assert relearn(agent, PASSIVE, 6, max_updates=400, check_every=20) == n


def test_the_goal_effect_is_the_readouts_difference_and_vanishes_without_the_goal():
    """The goal's effect at J is the largest gap between the two goals' Q-values there (as
    the float32 readout gives them); with the goal's input weights zeroed the two histories
    are one input, so it is exactly 0, while bfloat16 still rounds the Q-values."""
    cfg = TrainConfig(env=PASSIVE, T=8, model=ModelConfig(encoder="gpt", qk_norm=3.0),
                      num_episodes=1)
    env = gym.make(PASSIVE, T=8)
    torch.manual_seed(0)
    agent = make_agent(cfg, env.observation_space, env.action_space, 8, "cpu")
    out = junction_readout(agent, PASSIVE, 8)
    effect, rounding = goal_effect_and_rounding(agent, PASSIVE, 8)
    gap = max(abs(u - d) for u, d in zip(out["up"]["q"], out["down"]["q"], strict=True))
    assert effect == pytest.approx(gap, abs=1e-4) and effect > 0.0
    with torch.no_grad():
        agent.history.obs_embedder.obs[0].weight[:, 1] = 0.0  # o[1]: the goal's signal
    effect, rounding = goal_effect_and_rounding(agent, PASSIVE, 8)
    assert effect == 0.0 and rounding > 0.0


@pytest.mark.parametrize("encoder", ["gpt", "lstm"])
def test_the_first_step_readout_is_the_action_the_agent_plays(encoder):
    """The first step's Q-values come from the whole optimal history at once; the agent acting
    step by step (its KV cache or LSTM state, as in training) takes the same greedy action at
    t = 1 in every episode: the Active T-Maze's first observation shows no goal."""
    T = 8
    cfg = TrainConfig(env=ACTIVE, T=T, model=ModelConfig(encoder=encoder, layers=2, heads=2),
                      num_episodes=1)
    envs = gym.make_vec(ACTIVE, 4, T=T)
    clear = 0
    for seed in range(4):
        torch.manual_seed(seed)
        agent = make_agent(cfg, envs.single_observation_space, envs.single_action_space, T,
                           "cpu")
        out = junction_readout(agent, ACTIVE, T)
        q = out["up"]["first_q"]  # rounded to 4 decimals
        assert q == out["down"]["first_q"] and q[out["up"]["first_action"]] >= max(q) - 1e-4
        (played,) = {int(e["actions"][0]) for e in play(agent, envs, seed, greedy=True)}
        assert q[played] >= max(q) - 1e-4
        if sorted(q)[-2] < max(q) - 2e-4:  # no near tie: the same action
            clear += 1
            assert played == out["up"]["first_action"]
    assert clear >= 2


@pytest.mark.parametrize("env_id", [PASSIVE, ACTIVE])
def test_where_the_greedy_walk_leaves_the_optimal_one_is_where_the_agent_does(env_id):
    """``leaves`` comes from the optimal history of each goal read at once; the agent playing
    step by step leaves the optimal walk at that same step in every episode of that goal (up
    to there its history is the optimal one), or never, and then ends at J."""
    T = 8
    envs = gym.make_vec(env_id, 8, T=T)
    later = 0
    for encoder in ("lstm", "gpt"):
        cfg = TrainConfig(env=env_id, T=T, model=ModelConfig(encoder=encoder), num_episodes=1)
        for seed in range(6):
            torch.manual_seed(seed)
            agent = make_agent(cfg, envs.single_observation_space, envs.single_action_space,
                               T, "cpu")
            out = junction_readout(agent, env_id, T)
            for e in play(agent, envs, seed, greedy=True):
                goal = "up" if e["obs"][1 if env_id == ACTIVE else 0][1] > 0 else "down"
                walk = optimal_history(env_id, T, 1.0 if goal == "up" else -1.0)[1]
                off = np.flatnonzero(np.asarray(e["actions"][:-1]) != walk)
                assert out[goal]["leaves"] == (int(off[0]) + 1 if off.size else None)
                later += out[goal]["leaves"] is None or out[goal]["leaves"] > 1
    assert later > 0  # not only agents that leave at the first step


def _run(arm, T, seed, success, remembers, relearned, first):
    turn = {"up": UP, "down": DOWN} if remembers else {"up": UP, "down": UP}
    junction = {g: {"turn": turn[g], "first_action": first} for g in ("up", "down")}
    junction |= {"remembers": remembers, "relearn": relearned}
    meta = {"config": {"env": ACTIVE}, "final_success": success, "junction": junction}
    return RunResult(f"{arm.key}-{T}-{seed}", arm, T, T, seed, {}, meta)


def test_credit_rows_and_text_count_what_the_runs_lack():
    """Six hand-made readouts: two solved runs that step left, three below 0.9 that step
    right (one remembers the goal at J, one relearns it in 100 updates, one never does) and
    one below 0.9 that steps left, in two sweeps that share one of them; a passive run and a
    readout of an older probe are left out."""
    runs = [_run(LSTM, 20, 0, 1.0, True, 0, LEFT), _run(GPT_2_QK, 20, 0, 0.96, True, 0, LEFT),
            _run(LSTM, 20, 1, 0.5, True, 0, RIGHT), _run(LSTM, 30, 0, 0.4, False, 100, RIGHT),
            _run(GPT_2_QK, 20, 1, 0.6, False, None, RIGHT),
            _run(GPT_2_QK, 30, 0, 0.7, False, 50, LEFT)]
    old = _run(LSTM, 30, 1, 0.5, True, 0, RIGHT)
    del old.meta["junction"]["up"]["first_action"]
    passive = _run(LSTM, 30, 2, 0.5, True, 0, RIGHT)
    passive.meta["config"]["env"] = PASSIVE
    spec = get_experiment("active-long")
    results = ExperimentResults(spec, "full", runs[:4] + [old, passive], {})
    shared = ExperimentResults(spec, "full", runs[3:], {})  # one run in both
    rows = credit_rows(results, None, shared)
    assert [r["run_id"] for r in rows] == [
        r.run_id for r in sorted(runs, key=lambda r: (r.arm.key, r.T, r.seed))]
    assert [r["steps_left"] for r in rows] == [True, False, True, True, False, False]
    text = credit_text(rows)
    table, words = text.split("\n\n")
    assert table.splitlines()[1:] == [
        GPT_2_QK.label,
        "  T = 20      2   0.78         1        -     1",
        "  T = 30      1   0.70         0       50     1",
        LSTM.label,
        "  T = 20      2   0.75         2              1",
        "  T = 30      1   0.40         0      100     0"]
    words = " ".join(words.split())
    assert "Of the 4 runs that end below a final success of 0.9, 3 do not step left" in words
    assert "Of those, 1 remembers the goal at the junction when led there along the optimal " \
        "path, and 1 more relearns it within 100 supervised updates." in words
    assert "Their networks can carry" not in words  # one never relearns it
    assert words.endswith("Of the 2 runs at or above 0.9, 2 step left first.")
    one = " ".join(credit_text(rows[:2]).split("\n\n")[1].split())  # one of each
    assert one.startswith("Of the 1 run that ends below a final success of 0.9, 1 does not")
    assert one.endswith("Of the 1 run at or above 0.9, 1 steps left first.")


def test_walk_text_counts_the_runs_whose_memory_turns_them_early():
    """Three hand-made readouts at T = 100: one remembers and walks both goals to J, one
    remembers but turns early when the goal is up, one does not remember; a readout of an
    older probe (no ``leaves``) is left out."""
    from memrl_core.experiments.junction import walk_text

    def run(arm, seed, remembers, leaves, relearned=0):
        j = {g: {"turn": UP if g == "up" or not remembers else DOWN} for g in ("up", "down")}
        for g, t in zip(("up", "down"), leaves or (), strict=False):
            j[g]["leaves"] = t
        j |= {"remembers": remembers, "relearn": relearned}
        meta = {"config": {"env": PASSIVE}, "final_success": 1.0 if leaves == (None, None)
                else 0.5, "junction": j}
        return RunResult(f"passive-x-T100-{arm.key}-s{seed}", arm, 100, 100, seed, {}, meta)

    res = ExperimentResults(get_experiment("passive-long"), "full", [
        run(LSTM, 0, True, (None, None)), run(LSTM, 1, True, (94, None)),
        run(GPT_2_QK, 0, False, (None, None), relearned=550), run(LSTM, 2, True, None)], {})
    text = walk_text(res)
    lines = text.splitlines()
    assert len([ln for ln in lines if ln.startswith("x-T100")]) == 3
    assert any(ln.startswith("x-T100-lstm-1l-s1") and ln.endswith("94, -") for ln in lines)
    assert any("550" in ln for ln in lines if ln.startswith("x-T100-gpt"))
    assert "still leave the walk before it for a goal: 1 of 3." in " ".join(lines)


def test_first_step_values_are_set_beside_gamma_to_the_T_minus_1():
    """At T = 20 and gamma = 0.99 no first-step value can exceed 0.99^19 = 0.826 (every reward
    is at most 0 but the last, at most 1). Of three readouts 1.5 lies above it (1.8 times), 0.5
    and 0.8 do not: 0.5 lies nearest the memoryless walk's 0.413, 0.8 nearest the bound; a
    passive run and a readout without the first step are left out. At the
    protocol's tau = 0.005 and 8 updates per episode the last reward needs (20 - 1) / (0.005 *
    8) = 475 episodes to reach the first step: the run of 400 episodes trained fewer."""
    config = dataclasses.asdict(get_experiment("active-long").run("full", GPT_2_QK, 20, 0)
                                .config())

    def run(arm, seed, q1, env=ACTIVE, episodes=2000):
        junction = {g: {"first_q": [q1 - 1, q1, q1 - 2, q1 - 0.5]} for g in ("up", "down")}
        meta = {"config": {**config, "env": env, "num_episodes": episodes},
                "final_success": 0.5, "junction": junction}
        return RunResult(f"{arm.key}-20-{seed}", arm, 20, 20, seed, {}, meta)

    old = run(LSTM, 2, 9.0)
    del old.meta["junction"]["up"]["first_q"]
    runs = [run(GPT_2_QK, 0, 1.5), run(GPT_2_QK, 1, 0.5, episodes=400), run(LSTM, 0, 0.8),
            run(LSTM, 1, 9.0, env=PASSIVE), old]
    rows = first_step_rows(ExperimentResults(get_experiment("active-long"), "full", runs, {}))
    assert [(r["run_id"], r["q1"]) for r in rows] == [
        ("gpt-2l2h-qk3-20-0", 1.5), ("gpt-2l2h-qk3-20-1", 0.5), ("lstm-1l-20-0", 0.8)]
    assert rows[0]["bound"] == pytest.approx(0.826, abs=5e-4)
    table, words = first_step_text(rows).split("\n\n")
    assert rows[1]["travel"] == pytest.approx(475)
    assert table.splitlines()[1:] == [
        GPT_2_QK.label,
        "  T = 20       2   0.83   0.41       0.50 to 1.50      1 400-2000     475",
        LSTM.label,
        "  T = 20       1   0.83   0.41       0.80 to 0.80      0     2000     475"]
    assert " ".join(words.split()) == (
        "1 of 3 runs value the first step above the most any policy earns from it, at most "
        "1.8 times that bound. Of the 2 under it, 0 lie nearest 0 (no credit has arrived), 1 "
        "nearest the value of the memoryless walk that guesses at the junction (the credit of "
        "that walk) and 1 nearest the bound (the credit of the step left). 1 trained fewer "
        "episodes than the last reward takes to reach the first step, one step back per lag "
        "of the target network: their largest Q(h_1, a) lies between 0.50 and 0.50, against "
        "0.80 to 1.50 in the 2 others.")


@pytest.mark.parametrize("T", [4, 20, 100])
def test_the_guess_beside_the_bound_is_the_discounted_return_of_the_memoryless_walk(T):
    """Rolled out on the Active T-Maze, the best memoryless policy (right, then up at J) earns
    from the first step, discounted by the protocol's gamma and averaged over the two goals,
    the value ``first_step_rows`` sets beside the bound."""
    config = get_experiment("active-long").run("full", LSTM, 100, 0).config()
    gamma = config.agent_config().gamma
    env, policy = ActiveTMazeVectorEnv(num_envs=64, T=T), MarkovianPolicy()
    obs, info = env.reset(seed=0)
    policy.reset(env.num_envs)
    value = np.zeros(env.num_envs)
    for t in range(T):
        obs, reward, _, _, _ = env.step(policy(obs))
        value += gamma ** t * reward
    per_goal = [value[info["goal"] == g].mean() for g in (0, 1)]
    meta = {"config": {**dataclasses.asdict(config), "env": ACTIVE}, "final_success": 0.5,
            "junction": {g: {"first_q": [0.0] * 4} for g in ("up", "down")}}
    runs = [RunResult(f"lstm-{T}-0", LSTM, T, T, 0, {}, meta)]
    rows = first_step_rows(ExperimentResults(get_experiment("active-long"), "full", runs, {}))
    assert rows[0]["guess"] == pytest.approx(np.mean(per_goal), rel=1e-12)


def _readout(up: int, down: int, leaves: tuple[int | None, int | None] = (None, None)) -> dict:
    return {"up": {"turn": up, "leaves": leaves[0]}, "down": {"turn": down, "leaves": leaves[1]}}


@pytest.mark.parametrize(("up", "down", "leaves", "outcome"), [
    (UP, DOWN, (None, None), "remembers"),
    (UP, RIGHT, (None, None), "one goal"),  # the down goal's turn not found
    (LEFT, DOWN, (None, None), "one goal"),
    (UP, UP, (None, None), "guesses"),
    (DOWN, DOWN, (None, None), "guesses"),
    (RIGHT, RIGHT, (None, None), "stops"),
    (RIGHT, LEFT, (None, None), "stops"),
    (DOWN, UP, (None, None), "other"),  # turns away from each goal: success 0
    (RIGHT, UP, (None, None), "other"),
    (UP, DOWN, (None, 12), "leaves the walk"),  # J is off the greedy path for one goal
])
def test_junction_outcome_names_what_each_pair_of_turns_does(up, down, leaves, outcome):
    """Turning up reaches G1 and down G2 (Example 1); a pair of turns that ends on both goals
    remembers, on one goal only with differing turns carries the goal, on either goal with
    the same turn guesses; left and right at J end on no goal."""
    assert junction_outcome(_readout(up, down, leaves)) == outcome


def test_turn_explorations_match_epsilon_greedy_walks_in_the_maze():
    """Simulated: a greedy policy that steps right everywhere (so it walks the corridor and
    stays at J), under the epsilon schedule of the config round by round, in the real maze. An
    episode ends on the goal exactly when exploration drew the goal's turn at J, so the number
    of successes is twice the expected explorations of one turn with one goal."""
    T, n, rounds = 5, 4000, 10
    config = TrainConfig(env=PASSIVE, T=T, num_episodes=n * rounds, num_envs=n,
                         agent={"epsilon_end": 0.3, "epsilon_fraction": 0.5})
    envs, rng = tmaze.PassiveTMazeVectorEnv(n, T=T), np.random.default_rng(0)
    successes = 0
    for r in range(rounds):
        eps = 1.0 + (0.3 - 1.0) * min(1.0, (r / rounds) / 0.5)
        envs.reset(seed=r * n)
        for _ in range(T):
            explore = rng.random(n) < eps
            actions = np.where(explore, rng.integers(0, 4, n), RIGHT)
            _, reward, terminated, _, _ = envs.step(actions)
        assert terminated.all()
        successes += int((reward == 1.0).sum())
    expected = 2 * turn_explorations(config)
    assert 300 < expected < 2000
    assert abs(successes - expected) < 5 * np.sqrt(expected)


def test_turn_explorations_fall_as_one_over_T_at_the_papers_final_epsilon():
    """With epsilon at 1/T from the first episode, each episode explores a given turn with a
    given goal with probability (1 - 3 / (4T))^(T - 1) / (8T), which tends to e^(-3/4) / (8T)."""
    for T in (50, 200):
        config = TrainConfig(env=PASSIVE, T=T, num_episodes=1000, num_envs=10,
                             agent={"epsilon_fraction": 0.0})
        per_episode = turn_explorations(config) / 1000
        assert per_episode == pytest.approx((1 - 0.75 / T) ** (T - 1) / (8 * T), rel=1e-12)
        assert per_episode * 8 * T == pytest.approx(np.exp(-0.75), rel=0.01)
    with pytest.raises(ValueError, match="Passive T-Maze"):
        turn_explorations(TrainConfig(env=ACTIVE, T=10, num_episodes=100))


def test_a_continuation_explores_at_the_final_epsilon_after_its_sources_schedule():
    """A run continued from 2000 to 3000 episodes (the schedule over the first 2000) explores
    what its source did, plus 1000 episodes at epsilon = 1/T of the closed form above."""
    T = 100
    source = TrainConfig(env=PASSIVE, T=T, num_episodes=2000, num_envs=10)
    longer = dataclasses.replace(source, num_episodes=3000)
    more = 1000 * (1 - 0.75 / T) ** (T - 1) / (8 * T)
    assert turn_explorations(longer, 2000) == pytest.approx(turn_explorations(source) + more,
                                                            rel=1e-12)
    # decaying over 300 episodes instead: more episodes at a high epsilon, whose walks die
    assert turn_explorations(longer) < turn_explorations(longer, 2000)
    for bad in (0, 3001):
        with pytest.raises(ValueError, match=r"schedule_episodes must be in \[1, 3000\]"):
            turn_explorations(longer, bad)


def test_outcome_text_counts_the_gpt_runs_at_long_T_and_what_those_below_solving_do():
    """Hand-made readouts at T = 200 of a half-width sweep: GPT runs that remember (below 0.95
    all the same), carry the goal for one goal (attention 0.3 on the oracle: 60 times a uniform
    row's 1/200), stop (attention 0.01: twice a uniform row's), guess (0.05: ten times, the
    least that sees the goal) and one that leaves the walk; a run at T = 30 is not counted."""
    spec = get_experiment("passive-long-half")

    def run(arm, T, seed, up, down, success, leaves=(None, None), oracle=0.01, spec=spec):
        j = _readout(up, down, leaves)
        for g in j:
            j[g] |= {"attn_oracle": [oracle], "q": [0.01, -0.03 * seed, 0.02, 0.0]}
        config = spec.run("full", arm, T, 0).config()
        meta = {"config": json.loads(json.dumps(dataclasses.asdict(config))),
                "final_success": success, "junction": j}
        return RunResult(f"r-{arm.key}-{T}-{seed}", arm, T, T, seed, {}, meta)

    runs = [run(GPT_1_QK, 200, 0, UP, DOWN, 0.9), run(GPT_1_QK, 200, 1, UP, RIGHT, 0.5,
                                                         oracle=0.3),
            run(GPT_1_QK, 200, 2, RIGHT, RIGHT, 0.0),
            run(GPT_1_QK, 200, 3, DOWN, DOWN, 0.5, oracle=0.05),
            run(GPT_1_QK, 200, 4, UP, DOWN, 0.0, leaves=(1, None)),
            run(GPT_1_QK, 30, 0, RIGHT, RIGHT, 0.0)]
    text = outcome_text([ExperimentResults(spec, "full", runs, {})])
    table, words = text.split("\n\n")
    row = table.splitlines()[1].split()
    assert row[:2] == ["passive-long-half", "200"] and row[2:8] == ["1", "1", "1", "1", "1", "0"]
    explored = turn_explorations(spec.run("full", GPT_1_QK, 200, 0).config())
    assert float(row[8]) == pytest.approx(explored, abs=0.005)
    assert len(table.splitlines()) == 2  # T = 30 lies below min_T
    assert words.replace("\n", " ") == (
        "Of the 5 runs below 0.95 here, 4 walk the corridor to the junction; of those, 1 stop "
        "there (no value at their junction is further than 0.06 from 0), 1 guess, 1 remember "
        "the goal at their end (their final success averages earlier evaluations too) and 1 "
        "turn by the goal for one goal only, with 60 times a uniform row's attention on the "
        "oracle. Of the 2 that stop or guess, 1 looks at the oracle from the junction with at "
        "least 10 times a uniform row's attention, and so sees the goal there; the attention "
        "of the other 1 has not found the oracle.")
    # a sweep that continues another: the source's schedule, then 2000 episodes at 1/T; its
    # long name beside the source's, the columns still in line
    cont = get_experiment("passive-long-half-continued")
    guess = run(GPT_1_QK, 200, 0, UP, UP, 0.5, spec=cont)
    table = outcome_text([ExperimentResults(spec, "full", runs[:1], {}),
                          ExperimentResults(cont, "full", [guess], {})]).split("\n\n")[0]
    more = 2000 * (1 - 0.75 / 200) ** 199 / (8 * 200)
    lines = table.splitlines()
    assert float(lines[-1].split()[-1]) == pytest.approx(explored + more, abs=0.005)
    # 27 characters of name and 51 of cells do not fit in 76: each name above its cells
    assert lines[1::2] == [spec.name, cont.name]
    assert len({len(line) for line in lines[::2]}) == 1
    assert max(map(len, lines)) <= 76
