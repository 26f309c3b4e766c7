"""The pixel-task experiments: SAC-Discrete with the paper's CNN on Passive Visual Match and
Key-to-Door, their specs, a short real run through ``reproduce``, references and figures."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import matplotlib
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from memrl_core.envs.channels_first import ChannelsFirst, make_channels_first
from memrl_core.envs.scripted import visual_match_oracle
from memrl_core.envs.tmaze import PassiveTMaze
from memrl_core.envs.visual_match import PassiveVisualMatch
from memrl_core.experiments import EXPERIMENTS, get_experiment, load_results, reproduce
from memrl_core.experiments.pixel import scripted_references
from memrl_core.experiments.pixel_figures import (
    curves_figure,
    phase2_widget,
    phase_frames,
    summary_figure,
)
from memrl_core.experiments.specs import KEY_TO_DOOR, VISUAL_MATCH
from memrl_core.replay import EpisodicReplay
from memrl_core.train import play

matplotlib.use("Agg")
torch.set_num_threads(1)


# ------------------------------------------------------------------ channels-first wrapper
def test_channels_first_is_the_transposed_image_over_255():
    raw = PassiveVisualMatch(phase2_len=3, phase1_len=1, phase3_len=7)
    wrapped = make_channels_first("visual_match", phase2_len=3, phase1_len=1, phase3_len=7)
    assert wrapped.observation_space == gym.spaces.Box(0.0, 1.0, (3, 5, 5), np.float32)
    o_raw, _ = raw.reset(seed=4)
    o, _ = wrapped.reset(seed=4)
    for _ in range(5):
        assert o.dtype == np.float32 and o.shape == (3, 5, 5)
        for c in range(3):  # channel c of the wrapped image is colour c of every pixel
            assert np.array_equal(o[c] * 255.0, o_raw[:, :, c].astype(np.float32))
        o_raw, *_ = raw.step(1)
        o, *_ = wrapped.step(1)


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped version")
def test_channels_first_ids_pass_check_env_and_reject_bad_input():
    for env_id, task in ((VISUAL_MATCH, "visual_match"), (KEY_TO_DOOR, "key_to_door")):
        env = gym.make(env_id, phase2_len=4)
        assert env.observation_space.shape == (3, 5, 5) and env.unwrapped.phase2_len == 4
        check_env(make_channels_first(task, phase2_len=4), skip_render_check=True)
    with pytest.raises(ValueError, match="task must be one of"):
        make_channels_first("tmaze")
    with pytest.raises(ValueError, match="ChannelsFirst wraps"):
        ChannelsFirst(PassiveTMaze(5))


# ------------------------------------------------------------------ specs
def test_pixel_grid_is_the_phase2_length_between_fixed_phases_and_errors():
    """A run's episode lasts ``phase1_len + phase2_len + phase3_len`` actions; the phase-2
    length is the run's grid value and its id's ``p`` field."""
    spec = get_experiment("visual-match")
    b = dataclasses.replace(spec.full, grid=(5, 10), seeds=(0, 1))
    wide = dataclasses.replace(spec, full=b)
    runs = wide.runs("full")
    assert sorted({(r.value, r.T) for r in runs}) == [(5, 2 + 5 + 9), (10, 2 + 10 + 9)]
    assert {r.run_id for r in runs if r.value == 10 and r.seed == 1} == {
        "vm-p10-lstm-1l-s1", "vm-p10-gpt-1l1h-s1"}
    for bad, match in (({"grid": ()}, "at least one"), ({"seeds": (1, 1)}, "repeat"),
                       ({"eval_every": 0}, "eval_every must be >= 1")):
        with pytest.raises(ValueError, match=match):
            dataclasses.replace(spec, full=dataclasses.replace(b, **bad)).runs("full")
    with pytest.raises(ValueError, match="phase2_len must be >= 1"):
        dataclasses.replace(spec, full=dataclasses.replace(b, grid=(0,))).runs("full")


@pytest.mark.parametrize("name", ["visual-match", "key-to-door", "visual-match-temperature"])
def test_specs_are_reproduce_experiments_with_sac_discrete(name):
    spec = get_experiment(name)
    assert EXPERIMENTS[name] is spec and spec.sweep == "phase2_len"
    for budget in ("quick", "full"):
        b = spec.budget(budget)
        runs = spec.runs(budget)
        assert len(runs) == len(spec.arms) * len(b.grid) * len(b.seeds)
        assert len({r.run_id for r in runs}) == len(runs)
        assert len(b.seeds) >= 3 or budget == "quick"
        for r in runs:
            c = r.config()
            k = c.env_kwargs
            assert c.algo == "sac_discrete" and c.T is None
            assert k["phase1_len"] + k["phase2_len"] + k["phase3_len"] == r.T
            assert k["phase2_len"] == r.value and r.value in b.grid
    assert {a.encoder for a in spec.arms} == {"lstm", "gpt"}
    for r in spec.runs("quick"):  # builds the env and the agent: the spaces suit SAC-Discrete
        assert r.config().validate() == r.T
    with pytest.raises(ValueError, match="experiment must be one of"):
        get_experiment("visual-matc")


def test_temperature_ablation_differs_from_visual_match_only_in_alpha_and_its_run_ids():
    """The ablation's runs are Visual Match runs at the paper's temperature 0.1 (Table 4): the
    same config but ``alpha``, and ids of their own, so that both sweeps share ``runs/`` and
    ``reproduce`` accepts them in one call."""
    vm, ablation = get_experiment("visual-match"), get_experiment("visual-match-temperature")
    by_key = {(r.arm, r.value, r.seed): r for r in vm.runs("full")}
    for r in ablation.runs("full"):
        twin = by_key[r.arm, r.value, r.seed]
        a, b = dataclasses.asdict(r.config()), dataclasses.asdict(twin.config())
        assert a["agent"].pop("alpha") == 0.1 and b["agent"].pop("alpha") == 0.01
        assert a == b
        assert r.run_id == twin.run_id.replace("vm-", "vm-alpha0.1-", 1)
    for budget in ("quick", "full"):  # runs/<budget>/<run-id>: unique within a budget
        ids = [r.run_id for name in ("visual-match", "visual-match-temperature")
               for r in get_experiment(name).runs(budget)]
        assert len(ids) == len(set(ids))


def test_agent_is_the_papers_cnn_with_a_shared_encoder_and_frozen_critic():
    """Tables 2 and 3: Conv(3->8, k2, s1), Conv(8->16, k2, s1), Linear to 100, no action
    embedding. On a 5 x 5 view each convolution shrinks a side by 1: 5 -> 4 -> 3, so the
    linear layer reads 16 * 3 * 3 = 144 features. The actor loss (L_sha-ours, App. C) trains the
    shared CNN + sequence model and the actor, never the critic heads."""
    run_spec = get_experiment("visual-match").runs("quick")[-1]  # the GPT arm
    assert run_spec.arm.encoder == "gpt"
    agent = run_spec.build_agent()
    convs = [m for m in agent.history.obs_embedder.cnn if isinstance(m, torch.nn.Conv2d)]
    assert [(m.in_channels, m.out_channels, m.kernel_size, m.stride) for m in convs] == [
        (3, 8, (2, 2), (1, 1)), (8, 16, (2, 2), (1, 1))]
    fc = agent.history.obs_embedder.fc[0]
    assert (fc.in_features, fc.out_features) == (144, 100)
    assert agent.history.act_embedder is None
    # a batch of real episodes of the task, collected the trainer's way
    cfg = run_spec.config()
    envs = gym.make_vec(cfg.env, 3, **cfg.env_kwargs_full())
    episodes = play(agent, envs, seed=0, greedy=False)
    envs.close()
    replay = EpisodicReplay(10_000, (3, 5, 5), np.float32)
    for e in episodes:
        assert len(e["actions"]) == run_spec.T
        replay.add_episode(e["obs"], e["actions"], e["rewards"], e["terminated"])
    batch = replay.sample(4, np.random.default_rng(0))
    critic_loss, actor_loss, _ = agent.loss(batch)
    heads = [p for c in agent.critics for p in c.parameters()]
    grads = torch.autograd.grad(actor_loss, [convs[0].weight, *heads], allow_unused=True,
                                retain_graph=True)
    assert grads[0].abs().sum() > 0
    assert all(g is None or g.abs().sum() == 0 for g in grads[1:])
    (g,) = torch.autograd.grad(critic_loss, [convs[0].weight])
    assert g.abs().sum() > 0


# ------------------------------------------------------------------ a short real run
@pytest.fixture(scope="module")
def quick_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("pixel")
    failed = reproduce(["visual-match"], "quick", 1, results_root=root / "results",
                       work_root=root / "work", log=lambda s: None)
    assert failed == []
    return root


def test_quick_visual_match_runs_end_to_end_and_logs_success(quick_results):
    spec = get_experiment("visual-match")
    b = spec.quick
    phases = dict(b.env_kwargs)
    T = phases["phase1_len"] + b.grid[0] + phases["phase3_len"]
    res = load_results("visual-match", "quick", quick_results / "results")
    assert sorted(r.arm.encoder for r in res.runs) == ["gpt", "lstm"]
    assert res.grid == [b.grid[0]]
    for r in res.runs:
        log = r.log
        assert r.T == T
        assert list(log["episodes"]) == list(range(0, b.num_episodes + 1, b.eval_every))
        assert log["env_steps"][-1] == b.num_episodes * T  # every episode lasts T actions
        assert log["updates"][-1] == b.updates_per_step * b.num_episodes * T
        # success is the fraction of eval_episodes greedy episodes that chose the target
        k = log["eval_success"] * b.eval_episodes
        assert np.allclose(k, np.round(k)) and ((0 <= k) & (k <= b.eval_episodes)).all()
        # a success pays final_reward = 5, every other reward is an apple (1): the return of an
        # evaluation is (apples + 5 successes) / episodes, a multiple of 1 / eval_episodes
        ret = log["eval_return"] * b.eval_episodes
        assert np.allclose(ret, np.round(ret)) and (ret >= 5 * np.round(k) - 1e-9).all()
    again = reproduce(["visual-match"], "quick", 1, results_root=quick_results / "results",
                      work_root=quick_results / "work", log=lambda s: None)
    assert again == []  # nothing left to train: the same CSVs stay


def test_load_results_of_a_pixel_task_without_results_says_how_to_make_them(tmp_path):
    with pytest.raises(FileNotFoundError, match="reproduce key-to-door"):
        load_results("key-to-door", "full", tmp_path)
    with pytest.raises(ValueError, match="budget must be one of"):
        load_results("key-to-door", "medium", tmp_path)


# ------------------------------------------------------------------ references and figures
def test_scripted_references_differ_by_the_final_reward_only():
    """All scripted policies eat the same apples on a seed, so the oracle's return exceeds
    the memoryless (Visual Match) or greedy (Key-to-Door) one by 5 x (its extra successes)."""
    vm, ktd = get_experiment("visual-match"), get_experiment("key-to-door")
    mless, oracle = scripted_references(vm, phase2_len=5, episodes=30)
    assert oracle.success == 1.0 and oracle.apples == mless.apples
    assert oracle.episode_return - mless.episode_return == pytest.approx(
        5.0 * (1.0 - mless.success))
    assert abs(mless.success - 1 / 3) < 0.25  # 30 episodes: sd sqrt(2/9/30) = 0.086
    greedy, oracle = scripted_references(ktd, phase2_len=5, episodes=10)
    assert greedy.success == 0.0 and oracle.success == 1.0
    assert oracle.episode_return - greedy.episode_return == pytest.approx(5.0)
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        scripted_references(vm, 5, episodes=0)


def test_phase_frames_are_the_real_frames_of_each_phase():
    env = PassiveVisualMatch(phase2_len=6, phase1_len=2, phase3_len=9)
    scale = 4
    frames = phase_frames(env, visual_match_oracle, seed=3, scale=scale)
    assert [f.t for f in frames] == [0, 2, 5, 8, 17]
    assert [f.phase for f in frames] == [1, 2, 2, 3, 3]
    for f in frames:
        assert f.map_image.shape == (7 * scale, 11 * scale, 3)
        assert f.view_image.shape == (5 * scale, 5 * scale, 3)
    obs, _ = PassiveVisualMatch(phase2_len=6, phase1_len=2, phase3_len=9).reset(seed=3)
    assert np.array_equal(frames[0].view_image[::scale, ::scale], obs)
    with pytest.raises(TypeError, match="three-phase"):
        phase_frames(PassiveTMaze(5), visual_match_oracle, 0)


def test_figures_and_widget(quick_results):
    import ipywidgets as widgets
    import matplotlib.pyplot as plt

    res = load_results("visual-match", "quick", quick_results / "results")
    refs = {5: scripted_references(res.spec, 5, episodes=3, budget="quick")}
    fig = summary_figure(res, refs)
    assert len(fig.axes) == 2
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert "LSTM (1 seed)" in labels and res.spec.reference_label in labels
    fig = curves_figure(res, 5, refs[5])
    assert [ax.get_ylabel() for ax in fig.axes] == ["greedy success rate", "greedy return"]
    with pytest.raises(ValueError, match="phase2_len=7"):
        curves_figure(res, 7)
    plt.close("all")
    box = phase2_widget({10: b"\x89PNG-b", 5: b"\x89PNG-a"})
    slider, stack = box.children
    assert isinstance(stack, widgets.Stack) and slider.options == ("5", "10")
    assert [im.value for im in stack.children] == [b"\x89PNG-a", b"\x89PNG-b"]
    with pytest.raises(ValueError, match="at least one"):
        phase2_widget({})
