"""The occlusion experiment (Sec. 5.3): context-64 TD3, its spec, results and the memory check."""

from __future__ import annotations

import dataclasses
import json
import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import memrl_core.envs  # noqa: F401  (registers the memrl/ ids)
from memrl_core.agents import ALGOS
from memrl_core.agents.td3_context import ContextTD3, ContextTD3Config
from memrl_core.experiments import (
    EXPERIMENTS,
    ExperimentResults,
    RunResult,
    load_results,
    reproduce,
)
from memrl_core.experiments.occlusion import (
    encoder_gap,
    learning_curves,
    occlusion_figure,
    random_policy_return,
    summary_table,
)
from memrl_core.experiments.runner import training_order
from memrl_core.experiments.specs import GPT_1 as GPT
from memrl_core.experiments.specs import LSTM, OCCLUSION
from memrl_core.lengths.occlusion import hidden_recovery, r2_scores, window_features
from memrl_core.models.history import ModelConfig
from memrl_core.train import TrainConfig, train

torch.set_num_threads(1)
PENDULUM_P = "memrl/Pendulum-P-v0"


# -- the agent: a context-k policy -----------------------------------------------------------

def _agent(encoder: str, k: int) -> ContextTD3:
    env = gym.make(PENDULUM_P)
    torch.manual_seed(0)
    return ContextTD3(env.observation_space, env.action_space, ModelConfig(encoder=encoder),
                      ContextTD3Config(context=k), horizon=200)


@pytest.mark.parametrize("encoder", ["lstm", "gpt"])
def test_context_td3_acts_on_exactly_the_last_k_steps(encoder):
    """pi(a_t | h_{t-k+1:t}) (paper, Sec. 2): a_t is the actor on the encoder's output over the
    window of the last k inputs, and an input older than the window cannot change it."""
    k, n, N = 3, 7, 4
    agent = _agent(encoder, k)
    g = torch.Generator().manual_seed(1)
    obs = torch.randn(N, n, 2, generator=g)
    prev = torch.rand(N, n, 1, generator=g) * 2 - 1

    def rollout(o: torch.Tensor) -> list[torch.Tensor]:
        state, out = agent.initial_state(N), []
        for t in range(n):
            a, state = agent.act(o[:, t], prev[:, t], state, greedy=True)
            out.append(a)
        return out

    acts = rollout(obs)
    agent.eval()
    with torch.no_grad():
        for t in range(n):
            lo = max(0, t - k + 1)
            z = agent.history(obs[:, lo:t + 1], prev[:, lo:t + 1])[:, -1]
            expected = -2.0 + (agent.actor(z) + 1.0) * 0.5 * 4.0  # Pendulum torque in [-2, 2]
            torch.testing.assert_close(acts[t], expected, rtol=1e-5, atol=1e-5)
    changed = obs.clone()
    changed[:, 0] += 5.0  # o_1 leaves the window at t = k + 1 (index k)
    acts2 = rollout(changed)
    assert not torch.allclose(acts2[k - 1], acts[k - 1])  # o_1 still in the window
    for t in range(k, n):
        torch.testing.assert_close(acts2[t], acts[t])


def test_context_td3_is_known_to_the_trainer():
    assert ALGOS["td3_context"] == (ContextTD3, ContextTD3Config)
    cfg = TrainConfig(env=PENDULUM_P, algo="td3_context", model=ModelConfig(encoder="gpt"),
                      horizon=200,
                      context=64, agent={"context": 64}, env_steps=200, num_episodes=0)
    assert cfg.validate() == 200
    assert cfg.agent_config().context == 64
    with pytest.raises(ValueError, match="context must be >= 1"):
        ContextTD3Config(context=0).validate()


# -- the spec --------------------------------------------------------------------------------

def test_occlusion_spec_follows_the_paper():
    """Sec. 5.3 and App. D.1: TD3, single-layer LSTM and GPT, context 64, shared encoder,
    Table 4's RL hyperparameters; >= 3 seeds, the -P and -V Pendulum and a MuJoCo body."""
    assert EXPERIMENTS["occlusion"] is OCCLUSION
    assert OCCLUSION.arms == (LSTM, GPT) and LSTM.layers == GPT.layers == GPT.heads == 1
    full = OCCLUSION.budget("full")
    envs = list(full.grid)
    assert {PENDULUM_P, "memrl/Pendulum-V-v0"} <= set(envs)
    assert any("HalfCheetah" in env for env in envs)
    assert len(full.seeds) >= 3
    for budget in ("quick", "full"):
        runs = OCCLUSION.runs(budget)
        b = OCCLUSION.budget(budget)
        assert len(runs) == len(b.grid) * 2 * len(b.seeds)
        assert len({r.run_id for r in runs}) == len(runs)
        for r in runs:
            c = r.config()
            agent = c.agent_config()
            assert (c.algo, c.context, agent.context, c.model.layers) == ("td3_context", 64, 64,
                                                                         1)
            assert (agent.gamma, agent.tau, agent.hidden) == (0.99, 0.005, (256, 256))
            assert (agent.exploration_noise, agent.policy_noise, agent.noise_clip,
                    agent.policy_delay) == (0.1, 0.2, 0.5, 2)
            assert c.horizon == r.T == (200 if "Pendulum" in r.env else 1000)
            assert r.value == r.env and r.run_id.startswith(r.env.split("/")[1][:-3].lower())
            assert (c.env_steps, c.num_episodes, c.updates_per_step, c.learning_starts) == (
                20000 if budget == "full" and "Pendulum" in r.env else c.env_steps, 0,
                0.5 if budget == "full" else 0.125, c.num_envs)  # quick: the wiring only
    cheetah = next(r for r in OCCLUSION.runs("full") if "HalfCheetah" in r.env).config()
    assert (cheetah.env_steps, cheetah.num_envs, cheetah.eval_every) == (6000, 1, 1)
    # the training order: the 200-step Pendulum tasks before the 1000-step cheetah, seed by
    # seed, so that a sweep cut short has both encoders of both Pendulum tasks on its first seeds
    order = [(r.T, r.seed) for r in training_order(OCCLUSION.runs("full"))]
    assert order == sorted(order)
    first = training_order(OCCLUSION.runs("full"))[:4]
    assert {(r.env, r.arm) for r in first} == {(e, a) for e in envs[:2] for a in (LSTM, GPT)}


@pytest.mark.parametrize("change, match", [
    (dict(grid=()), "at least one grid value"),
    (dict(grid=(PENDULUM_P, PENDULUM_P)), "must not repeat"),
    (dict(grid=("memrl/Nope-P-v0",), per_value=(("memrl/Nope-P-v0", (("env_steps", 9),)),)),
     "env must be one of"),
    (dict(per_value=((PENDULUM_P, (("env_steps", 0),)),)), "num_episodes or env_steps"),
    (dict(per_value=((PENDULUM_P, (("eval_every", 0),)),)), "eval_every must be >= 1"),
    (dict(updates_per_step=0.0), "updates_per_step or updates_per_episode must be > 0"),
    (dict(per_value=(("memrl/Pendulum-V-v0", ()),)), "not in the grid"),
    (dict(per_value=((PENDULUM_P, (("seeds", ()),)),)), "seeds must be at least one"),
    (dict(per_value=((PENDULUM_P, (("seeds", (1, 1)),)),)), "seeds must be at least one"),
])
def test_bad_budgets_raise(change, match):
    spec = dataclasses.replace(OCCLUSION, quick=dataclasses.replace(OCCLUSION.quick, **change))
    with pytest.raises(ValueError, match=match):
        spec.runs("quick")


# -- end to end through the trainer and reproduce --------------------------------------------

def test_quick_budget_reproduces_end_to_end(tmp_path):
    """The quick grid (Pendulum-P, LSTM and GPT, one seed) trains through the trainer, is
    exported as results, loads back, and a second call trains nothing."""
    logs: list[str] = []
    assert reproduce(["occlusion"], "quick", workers=1, results_root=tmp_path / "res",
                     work_root=tmp_path / "work", log=logs.append) == []
    res = load_results("occlusion", "quick", root=tmp_path / "res")
    t = OCCLUSION.quick.train(PENDULUM_P)
    round_steps = t["num_envs"] * 200  # episodes played together, 200 steps each
    expected_rows = list(range(0, math.ceil(t["env_steps"] / round_steps) * round_steps + 1,
                               t["eval_every"] * 200))
    for arm in (LSTM, GPT):
        (run,) = res.select(arm, PENDULUM_P)
        np.testing.assert_array_equal(run.log["env_steps"], expected_rows)
        assert run.log["updates"][-1] == t["updates_per_step"] * expected_rows[-1]
        assert np.isfinite(run.log["eval_return"]).all()
        assert np.all(run.log["eval_return"] <= 0.0)  # Pendulum's rewards are <= 0
    meta = json.loads((tmp_path / "res" / "occlusion" / "runs.json").read_text())
    assert set(meta["runs"]) == {"pendulum-p-lstm-1l-s0", "pendulum-p-gpt-1l1h-s0"}
    rows = summary_table(res)
    assert [(r["task"], r["seeds"]) for r in rows] == [("Pendulum-P", 1), ("Pendulum-P", 1)]
    logs.clear()
    reproduce(["occlusion"], "quick", workers=1, results_root=tmp_path / "res",
              work_root=tmp_path / "work", log=logs.append)
    assert "2 finished, 0 to train" in logs[0]


def test_halfcheetah_p_trains_through_the_trainer(tmp_path):
    """A MuJoCo body end to end (float64 observations): the full budget's HalfCheetah-P config
    with episodes cut to 100 steps, one episode and a few updates."""
    run = next(r for r in OCCLUSION.runs("full") if r.env == "memrl/HalfCheetah-P-v0")
    cfg = dataclasses.replace(run.config(), env_kwargs={"max_episode_steps": 100}, horizon=100,
                              env_steps=100, eval_episodes=1, updates_per_step=0.05)
    result = train(cfg, tmp_path / "cheetah", progress=False)
    assert [r["env_steps"] for r in result.log] == [0.0, 100.0]
    assert result.final["updates"] == 5.0
    assert math.isfinite(result.final["eval_return"]) and math.isfinite(
        result.final["critic_loss"])


# -- results helpers -------------------------------------------------------------------------

def _result(env: str, arm, seed: int, log: dict[str, np.ndarray]) -> RunResult:
    return RunResult(f"{env}{arm.key}{seed}", arm, env, 200, seed, log, {})


def _run(seed: int, steps: list[float], returns: list[float]) -> RunResult:
    log = {"env_steps": np.array(steps), "eval_return": np.array(returns)}
    return _result(PENDULUM_P, LSTM, seed, log)


def _results(runs: list[RunResult]) -> ExperimentResults:
    return ExperimentResults(OCCLUSION, "full", runs, {})


def test_learning_curves_align_seeds():
    a = _run(0, [0, 100, 200], [-10, -5, 0])
    b = _run(1, [0, 50, 150, 250], [0, 5, 15, 25])  # ends later, other grid
    steps, curves = learning_curves([a, b])
    np.testing.assert_array_equal(steps, [0, 100, 200])
    np.testing.assert_allclose(curves, [[-10, -5, 0], [0, 10, 20]])  # b is 0.1 * step
    with pytest.raises(ValueError, match="no runs"):
        learning_curves([])


def test_summary_table_final_and_area(tmp_path):
    runs = [_run(0, list(range(0, 2001, 100)), [-1000 + 10 * i for i in range(21)]),
            _run(1, list(range(0, 2001, 100)), [-1000 + 30 * i for i in range(21)])]
    (row,) = summary_table(_results(runs))
    # final: evaluations at env_steps >= 0.95 * 2000 = 1900, i.e. the last two
    finals = [np.mean([-1000 + 10 * 19, -1000 + 10 * 20]),
              np.mean([-1000 + 30 * 19, -1000 + 30 * 20])]
    assert row["final_mean"] == pytest.approx(np.mean(finals))
    # area / length of a straight line = its midpoint value
    assert row["auc_mean"] == pytest.approx(np.mean([-1000 + 100, -1000 + 300]))
    assert row["final_ci95"] == pytest.approx(1.96 * np.std(finals, ddof=1) / np.sqrt(2))


def test_random_policy_return_is_the_mean_of_random_episodes():
    mean, half = random_policy_return(PENDULUM_P, episodes=2, seed=3)
    env = gym.make(PENDULUM_P)
    env.action_space.seed(3)
    totals = []
    for i in range(2):
        env.reset(seed=3 + i)
        totals.append(sum(env.step(env.action_space.sample())[1] for _ in range(200)))
    assert mean == pytest.approx(np.mean(totals))
    assert half == pytest.approx(1.96 * np.std(totals, ddof=1) / np.sqrt(2))
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        random_policy_return(PENDULUM_P, episodes=0)


# -- the memory check: how many past observations recover the hidden half --------------------

def test_window_features_layout():
    obs = np.arange(8, dtype=float).reshape(4, 2)  # o_1..o_4, 2-d
    acts = np.array([[10.0], [20.0], [30.0]])
    f = window_features(obs, acts, k=2, degree=1)
    # rows t = 2, 3, 4: [1, o_{t-1}, o_t, a_{t-1}]
    np.testing.assert_array_equal(f, [[1, 0, 1, 2, 3, 10], [1, 2, 3, 4, 5, 20],
                                      [1, 4, 5, 6, 7, 30]])
    x = 5  # linear entries at k = 2 with 2-d observations and 1-d actions
    assert window_features(obs, acts, 2, 2).shape == (3, 1 + x + x * (x + 1) // 2)
    with pytest.raises(ValueError, match="k must be >= 1"):
        window_features(obs, acts, 0, 1)
    y = np.array([[1.0], [2.0], [3.0]])
    assert r2_scores(y, y)[0] == 1.0 and r2_scores(y, np.full_like(y, 2.0))[0] == 0.0


def test_pendulum_p_needs_two_observations():
    """Pendulum-v1: th_{t+1} = th_t + dt thdot_{t+1}, so thdot_t = asin(sin th_t cos th_{t-1}
    - cos th_t sin th_{t-1}) / dt: nearly a degree-2 function of the last two -P observations
    (|dt thdot| <= 0.4), while one observation (an angle) carries almost no speed."""
    rec = hidden_recovery("Pendulum", "P", ks=(1, 2, 3), episodes=8, seed=0)
    assert rec.hidden == (2,)
    assert rec.r2[0, 0] < 0.2
    assert rec.r2[1, 0] > 0.99 and rec.r2[2, 0] > 0.99
    assert rec.memory_length() == 2


def test_pendulum_v_recovers_sin_but_not_cos():
    """Pendulum-V: thdot_t - thdot_{t-1} = dt (3g/(2l) sin th_{t-1} + 3 a_{t-1}/(m l^2)) gives
    sin th from two velocities and the action; the sign of cos th is not in a short window."""
    rec = hidden_recovery("Pendulum", "V", ks=(1, 2, 3), episodes=20, seed=0)
    assert rec.hidden == (0, 1)  # cos th, sin th
    assert rec.r2[0, 1] < 0.3 < 0.95 < rec.r2[1, 1]
    assert rec.r2[2, 0] < 0.7


@pytest.mark.parametrize("kwargs, match", [
    (dict(task="Pong", part="P"), "task must be one of"),
    (dict(task="Pendulum", part="X"), "part must be"),
    (dict(task="Pendulum", part="P", ks=(0,)), "ks must be"),
    (dict(task="Pendulum", part="P", episodes=1), "episodes must be >= 2"),
])
def test_hidden_recovery_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        hidden_recovery(**kwargs)


def test_replay_samples_context_64_windows_of_an_episode():
    """The buffer gives the trainer length-64 windows (``TrainConfig.context = 64``): 64
    consecutive steps of one stored 200-step episode, the action before the window with it."""
    from memrl_core.replay import EpisodicReplay

    n = 200
    rb = EpisodicReplay(10_000, (2,), np.float32, (1,), np.float32)
    obs = np.stack([np.arange(n + 1), -np.arange(n + 1)], axis=1).astype(np.float32)
    acts = np.arange(n, dtype=np.float32)[:, None] + 0.5
    rb.add_episode(obs, acts, np.zeros(n), np.zeros(n, bool))
    b = rb.sample(32, np.random.default_rng(0), context=64)
    assert b.actions.shape == (32, 64, 1) and b.obs.shape == (32, 65, 2) and bool(b.mask.all())
    start = b.obs[:, 0, 0].long()
    assert int(start.max()) <= n - 64
    torch.testing.assert_close(b.obs[:, :, 0], (start[:, None] + torch.arange(65)).float())
    torch.testing.assert_close(b.actions[:, :, 0], b.obs[:, :-1, 0] + 0.5)
    assert torch.equal(b.has_prev, start > 0)
    torch.testing.assert_close(b.prev_action[b.has_prev, 0], start[b.has_prev] - 0.5)


def test_occlusion_figure_draws_one_panel_per_task():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [0.0, 400.0, 800.0]
    runs = [_result(e, a, s, {"env_steps": np.array(steps),
                              "eval_return": np.array([-3.0, -2, -1])})
            for e in (PENDULUM_P, "memrl/Pendulum-V-v0") for a in (LSTM, GPT) for s in (0, 1)]
    fig = occlusion_figure(_results(runs), {PENDULUM_P: -1.5})
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["Pendulum-P", "Pendulum-V"]
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert labels == ["LSTM (2 seeds)", "GPT (1 layer, 1 head) (2 seeds)", "random policy"]
    np.testing.assert_array_equal(axes[0].get_lines()[0].get_ydata(), [-3.0, -2, -1])
    assert len(axes[1].get_lines()) == 2  # no reference given for -V
    plt.close(fig)
    with pytest.raises(ValueError, match="no runs"):
        occlusion_figure(_results([]))


def test_encoder_gap_is_lstm_minus_gpt_with_a_joint_interval():
    steps = [0.0, 100.0]

    def run(env, arm, seed, level):
        log = {"env_steps": np.array(steps), "eval_return": np.array([level, level])}
        return _result(env, arm, seed, log)

    runs = [run(PENDULUM_P, LSTM, 0, -100.0), run(PENDULUM_P, LSTM, 1, -120.0),
            run(PENDULUM_P, GPT, 0, -300.0), run(PENDULUM_P, GPT, 1, -290.0),
            run("memrl/Pendulum-V-v0", LSTM, 0, -5.0)]  # no GPT run: no row
    (row,) = encoder_gap(_results(runs))
    h_l = 1.96 * np.std([-100, -120], ddof=1) / np.sqrt(2)  # normal 95% half-widths
    h_g = 1.96 * np.std([-300, -290], ddof=1) / np.sqrt(2)
    assert row["gap"] == pytest.approx(-110.0 - (-295.0))
    assert row["ci95"] == pytest.approx(np.sqrt(h_l**2 + h_g**2))
    assert (row["task"], row["seeds"], row["verdict"]) == ("Pendulum-P", 2, "LSTM ahead")
    (one,) = encoder_gap(_results(runs[::2]))  # 1 seed each
    assert one["verdict"] == "too few seeds"
