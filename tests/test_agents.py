"""Agents: the DDQN loss from its definition, epsilon schedule, targets, NaN guard, the
Appendix C shared-encoder gradients (L_sep vs L_sha vs L_sha-ours), SAC/TD3 learning."""

import copy
import shutil

import gymnasium as gym
import numpy as np
import pytest
import tiny_tasks  # noqa: F401  (registers tiny/RecallBit-v0, tiny/RecallValue-v0)
import torch

from memrl_core.agents import (
    ALGOS,
    DDQN,
    TD3,
    DDQNConfig,
    NonFiniteError,
    SACDiscrete,
    SACDiscreteConfig,
    TD3Config,
    epsilon_schedule,
)
from memrl_core.agents.ddqn import n_step_targets
from memrl_core.models import ModelConfig
from memrl_core.replay import SequenceBatch
from memrl_core.train import TrainConfig, train

torch.set_num_threads(1)
OBS = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def random_batch(B=4, K=5, actions=None, seed=0):
    g = torch.Generator().manual_seed(seed)
    mask = torch.ones(B, K, dtype=torch.bool)
    mask[0, 3:] = False  # one shorter, padded sequence
    term = torch.zeros(B, K)
    term[1:, K - 1] = 1.0
    term[0, 2] = 1.0
    acts = torch.randint(0, 4, (B, K), generator=g) if actions is None else actions
    return SequenceBatch(
        obs=torch.randn(B, K + 1, 2, generator=g), actions=acts,
        rewards=torch.randn(B, K, generator=g) * mask, terminated=term, mask=mask,
        prev_action=torch.zeros_like(acts[:, 0]), has_prev=torch.zeros(B, dtype=torch.bool))


def test_epsilon_schedule_paper():
    T = 50
    assert epsilon_schedule(0.0, 1.0, 1 / T, 0.1) == 1.0
    assert epsilon_schedule(0.05, 1.0, 1 / T, 0.1) == pytest.approx((1.0 + 1 / T) / 2)
    assert epsilon_schedule(0.1, 1.0, 1 / T, 0.1) == pytest.approx(1 / T)
    assert epsilon_schedule(0.7, 1.0, 1 / T, 0.1) == pytest.approx(1 / T)
    agent = DDQN(OBS, gym.spaces.Discrete(4), ModelConfig(), DDQNConfig(), horizon=T)
    agent.set_progress(1.0)
    assert agent.epsilon == pytest.approx(1 / T)


def test_ddqn_loss_matches_stepwise_definition():
    """Q(h_t, .) from the encoder run step by step; y_t = r_t + gamma (1 - d_t)
    Q_bar(h_{t+1}, argmax_a Q(h_{t+1}, a)); L = mean over real steps of (Q(h_t, a_t) - y_t)^2."""
    torch.manual_seed(0)
    agent = DDQN(OBS, gym.spaces.Discrete(4), ModelConfig(encoder="lstm"), DDQNConfig(),
                 horizon=10)
    with torch.no_grad():  # make the target differ from the online network
        for p in agent.target.parameters():
            p.add_(0.05 * torch.randn_like(p))
    batch = random_batch()
    B, K = batch.actions.shape
    total, count = 0.0, 0
    with torch.no_grad():
        for i in range(B):
            s, s_bar = agent.history.initial_state(1), agent.target["history"].initial_state(1)
            q, q_bar, prev = [], [], torch.zeros(1, 4)
            for t in range(K + 1):
                z, s = agent.history.step(batch.obs[i:i + 1, t], prev, s)
                zb, s_bar = agent.target["history"].step(batch.obs[i:i + 1, t], prev, s_bar)
                q.append(agent.q(z)[0])
                q_bar.append(agent.target["q"](zb)[0])
                if t < K:
                    prev = torch.nn.functional.one_hot(batch.actions[i:i + 1, t], 4).float()
            for t in range(K):
                if not batch.mask[i, t]:
                    continue
                a_star = int(q[t + 1].argmax())
                y = batch.rewards[i, t] + 0.99 * (1 - batch.terminated[i, t]) * q_bar[t + 1][a_star]
                total += float((q[t][batch.actions[i, t]] - y) ** 2)
                count += 1
    loss, _ = agent.loss(batch)
    assert count == 4 * 5 - 2
    assert loss.item() == pytest.approx(total / count, rel=1e-5)


@pytest.mark.parametrize("n", [1, 2, 3, 8])
def test_ddqn_n_step_targets_match_a_stepwise_walk(n):
    """y_t of n-step DDQN, walked step by step: add gamma^k r_{t+k} until the episode ends
    (no bootstrap), n rewards are summed or the sequence's real steps run out (then bootstrap
    from gamma^k Q_bar(h_{t+k}, argmax Q(h_{t+k})))."""
    batch = random_batch(B=3, K=6, seed=n)
    g = torch.Generator().manual_seed(10 + n)
    boot = torch.randn(3, 6, generator=g)  # boot[:, j]: the value of h_{j+1}
    batch.terminated[2, 5] = 0.0  # a window cut by the context, not by the episode's end
    gamma = 0.9
    y = n_step_targets(batch.rewards, batch.terminated, batch.mask, boot, gamma, n)
    for i in range(3):
        steps = int(batch.mask[i].sum())
        for t in range(steps):
            want, k = 0.0, 0
            while True:
                want += gamma ** k * float(batch.rewards[i, t + k])
                if batch.terminated[i, t + k]:
                    break
                k += 1
                if k == n or t + k == steps:
                    want += gamma ** k * float(boot[i, t + k - 1])
                    break
            assert float(y[i, t]) == pytest.approx(want, rel=1e-5, abs=1e-6)
    if n == 1:  # the one-step target of the paper, exactly
        one = batch.rewards + gamma * (1.0 - batch.terminated) * boot
        assert torch.equal(y[batch.mask], one[batch.mask])


@pytest.mark.parametrize("bad", [0, -1, 2.0, True])
def test_ddqn_rejects_an_n_step_below_one(bad):
    with pytest.raises(ValueError, match="n_step must be an integer >= 1"):
        DDQNConfig(n_step=bad).validate()


def test_ddqn_update_soft_target_and_nan_guard():
    torch.manual_seed(0)
    agent = DDQN(OBS, gym.spaces.Discrete(4), ModelConfig(encoder="gpt"), DDQNConfig(),
                 horizon=10)
    target_before = [p.clone() for p in agent.target.parameters()]
    agent.update(random_batch())
    online = list(agent.history.parameters()) + list(agent.q.parameters())
    for tb, ta, p in zip(target_before, agent.target.parameters(), online, strict=True):
        assert torch.allclose(ta, 0.995 * tb + 0.005 * p, atol=1e-6)
    params = [p.clone() for p in agent.parameters()]
    bad = random_batch()
    bad.rewards[0, 0] = float("nan")
    with pytest.raises(NonFiniteError, match="non-finite"):
        agent.update(bad)
    assert all(torch.equal(a, b) for a, b in zip(params, agent.parameters(), strict=True))


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_updates_return_the_metrics_the_agent_declares(algo):
    """The trainer logs the columns an agent class declares: the keys of its updates (TD3 leaves
    out its actor loss on the updates between two delayed policy updates)."""
    agent_cls, cfg_cls = ALGOS[algo]
    torch.manual_seed(0)
    if issubclass(agent_cls, TD3):
        act_space, actions = gym.spaces.Box(-2.0, 2.0, (1,), np.float32), torch.rand(4, 5, 1)
    else:
        act_space, actions = gym.spaces.Discrete(4), None
    agent = agent_cls(OBS, act_space, ModelConfig(hidden_size=16), cfg_cls(hidden=(16,)),
                      horizon=10)
    first, second = (set(agent.update(random_batch(actions=actions))) for _ in range(2))
    assert first == set(agent_cls.metrics) and second <= first


def test_sac_discrete_with_pixel_embedder_on_random_images():
    torch.manual_seed(0)
    obs_space = gym.spaces.Box(0.0, 1.0, (3, 6, 6), np.float32)
    agent = SACDiscrete(obs_space, gym.spaces.Discrete(3), ModelConfig(encoder="gpt"),
                        SACDiscreteConfig(), horizon=8)
    assert agent.history.pixel and agent.cfg.alpha == 0.1
    state = agent.initial_state(5)
    a, state = agent.act(torch.rand(5, 3, 6, 6), torch.zeros(5, 3), state, greedy=False)
    assert a.shape == (5,) and ((0 <= a) & (a < 3)).all()
    batch = SequenceBatch(obs=torch.rand(4, 7, 3, 6, 6), actions=torch.randint(0, 3, (4, 6)),
                          rewards=torch.randn(4, 6), terminated=torch.zeros(4, 6),
                          mask=torch.ones(4, 6, dtype=torch.bool),
                          prev_action=torch.zeros(4, dtype=torch.long),
                          has_prev=torch.zeros(4, dtype=torch.bool))
    critic_loss, actor_loss, _ = agent.loss(batch)
    cnn = agent.history.obs_embedder.cnn[0].weight
    for loss in (critic_loss, actor_loss):  # both losses train the shared CNN + GPT
        (g,) = torch.autograd.grad(loss, cnn, retain_graph=True)
        assert g.abs().sum() > 0
    before = cnn.clone()
    out = agent.update(batch)
    assert np.isfinite(list(out.values())).all() and not torch.equal(before, cnn)


def test_shared_encoder_gradients_appendix_c():
    """grad L_sep(phi, phi) - grad L_sha = the extra gradient terms; L_sha-ours (the TD3 agent's
    loss) has exactly the gradients of L_sep."""
    torch.manual_seed(0)
    act_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    cfg = TD3Config(policy_noise=0.0)  # a deterministic target y
    agent = TD3(OBS, act_space, ModelConfig(encoder="lstm"), cfg, horizon=10)
    batch = random_batch(actions=torch.rand(4, 5, 2) * 2 - 1)
    mask, prev, a = batch.mask, agent.prev_actions(batch), batch.actions

    def mean(x):
        return (x.squeeze(-1) * mask).sum() / mask.sum()

    with torch.no_grad():
        z_bar = agent.target["history"](batch.obs, prev)[:, 1:]
        za = torch.cat([z_bar, agent.target["actor"](z_bar)], -1)
        q_next = torch.minimum(*(c(za) for c in agent.target["critics"])).squeeze(-1)
        y = batch.rewards + 0.99 * (1 - batch.terminated) * q_next

    phi = list(agent.history.parameters())
    omega = list(agent.critics.parameters())
    omega1 = list(agent.critics[0].parameters())
    nu = list(agent.actor.parameters())

    def L_Q(history):
        z = history(batch.obs, prev)[:, :-1]
        return mean(sum((c(torch.cat([z, a], -1)).squeeze(-1) - y) ** 2 for c in agent.critics))

    def grads(loss, params):
        return torch.autograd.grad(loss, params, allow_unused=True, retain_graph=True)

    # L_sep(phi_pi, phi_Q, omega, nu) at phi_pi = phi_Q = phi: the critic loss is differentiated
    # in (phi_Q, omega), the actor loss -Q_omega(f_phiQ(h), pi_nu(f_phipi(h))) in (phi_pi, nu).
    hist_q, hist_pi = copy.deepcopy(agent.history), copy.deepcopy(agent.history)
    g_phiQ = grads(L_Q(hist_q), list(hist_q.parameters()))
    g_omega_sep = grads(L_Q(hist_q), omega)
    z_q = hist_q(batch.obs, prev)[:, :-1]
    z_pi = hist_pi(batch.obs, prev)[:, :-1]
    L_pi = -mean(agent.critics[0](torch.cat([z_q, agent.actor(z_pi)], -1)))
    g_phipi = grads(L_pi, list(hist_pi.parameters()))
    g_nu_sep = grads(L_pi, nu)
    g_phi_sep = [gq + gp for gq, gp in zip(g_phiQ, g_phipi, strict=True)]

    # L_sha(phi, omega, nu) = L_Q(phi, omega) - Q_omega(f_phi(h), pi_nu(f_phi(h))), all of it
    z = agent.history(batch.obs, prev)[:, :-1]
    a_pi = agent.actor(z)
    L_sha = L_Q(agent.history) - mean(agent.critics[0](torch.cat([z, a_pi], -1)))
    g_phi_sha, g_omega_sha, g_nu_sha = grads(L_sha, phi), grads(L_sha, omega), grads(L_sha, nu)

    # the extra gradient terms: grad_z Q(f(h), pi(f(h))) grad_phi f(h) (action held fixed) and
    # grad_omega Q(f(h), pi(f(h)))
    extra_phi = grads(mean(agent.critics[0](torch.cat([z, a_pi.detach()], -1))), phi)
    extra_omega1 = grads(mean(agent.critics[0](torch.cat([z, a_pi], -1))), omega1)

    for gs, gh, e in zip(g_phi_sep, g_phi_sha, extra_phi, strict=True):
        assert torch.allclose(gs - gh, e, atol=1e-6)
        assert e.abs().max() > 1e-4  # the terms are really there
    for gs, gh, e in zip(g_omega_sep[: len(omega1)], g_omega_sha, extra_omega1, strict=False):
        assert torch.allclose(gs - gh, e, atol=1e-6)
    for gs, gh in zip(g_omega_sep[len(omega1):], g_omega_sha[len(omega1):], strict=True):
        assert torch.allclose(gs, gh, atol=1e-6)  # the second critic is not in the actor loss
    for gs, gh in zip(g_nu_sep, g_nu_sha, strict=True):
        assert torch.allclose(gs, gh, atol=1e-6)

    # L_sha-ours, as the agent computes it, removes them: its gradients are those of L_sep
    critic_loss, actor_loss = agent.loss(batch, with_actor=True)
    ours = critic_loss + actor_loss
    for got, want in ((grads(ours, phi), g_phi_sep), (grads(ours, omega), g_omega_sep),
                      (grads(ours, nu), g_nu_sep)):
        for g, w in zip(got, want, strict=True):
            assert torch.allclose(g, w, atol=1e-6)


@pytest.mark.slow
def test_sac_discrete_learns_recall_bit(tmp_path):
    """Memoryless play gets 0.5 (the bit is shown only at the first step); the agent gets 1."""
    cfg = TrainConfig(env="tiny/RecallBit-v0", T=3, algo="sac_discrete",
                      model=ModelConfig(encoder="lstm"), num_episodes=300, eval_every=100,
                      eval_episodes=50, horizon=3,
                      device="cpu")
    log = train(cfg, tmp_path / "run", progress=False).log
    assert log[0]["eval_return"] < 0.8
    assert log[-1]["eval_return"] == 1.0 and log[-1]["eval_success"] == 1.0
    shutil.rmtree(tmp_path / "run")


@pytest.mark.slow
def test_td3_learns_recall_value(tmp_path):
    """The best memoryless action gets -1/3; recalling c gets 0."""
    cfg = TrainConfig(env="tiny/RecallValue-v0", T=2, algo="td3",
                      model=ModelConfig(encoder="lstm"), num_episodes=400, eval_every=100,
                      eval_episodes=50, horizon=2,
                      updates_per_step=1.0, device="cpu")
    log = train(cfg, tmp_path / "run", progress=False).log
    assert log[-1]["eval_return"] > -0.1 > -1 / 3
