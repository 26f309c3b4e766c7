"""Memory-based TD3 for continuous actions (Fujimoto et al. 2018; Ni et al. 2023, Sec. 5, App. C,
Fig. 9 right), used on the PyBullet occlusion tasks.

Networks: one history encoder ``z_t = f_phi(h_t)`` shared by a deterministic actor
``pi_nu(z_t) = tanh(MLP(z_t)) in [-1, 1]^m`` (scaled to the action box for the environment) and
twin critics ``Q_omega_i(z_t, a)``; targets ``(phi_bar, nu_bar, omega_bar_i)``. On real steps:

    a'_{t+1} = clip(pi_nu_bar(z_bar_{t+1}) + clip(N(0, sigma_pol), -c, c), -1, 1)
    y_t      = r_t + gamma (1 - d_t) min_i Q_bar_i(z_bar_{t+1}, a'_{t+1})
    L_Q(phi, omega)          = mean_t sum_i (Q_omega_i(f_phi(h_t), a_t) - y_t)^2
    L_sha-ours(phi, omega, nu) = L_Q(phi, omega) - mean_t Q_{omega_bar_1}(f_{phi_bar}(h_t),
                                                                   pi_nu(f_phi(h_t)))

The actor term is the paper's ``L_sha-ours`` (App. C): the critic's encoder output and weights
enter the actor loss frozen (``phi_bar``, ``omega_bar``: the *current* values, without gradient,
not the target network), so the "extra gradient terms" of a naively shared encoder,
``grad_z Q(f_phi(h), pi(f_phi(h))) grad_phi f_phi(h)`` and ``grad_omega Q(f_phi(h), pi(...))``,
vanish and the gradients equal those of separate actor and critic encoders (tested). The actor
term, and the target update, come every ``policy_delay`` updates (TD3's delayed policy updates).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.func import functional_call

from memrl_core.agents.common import (
    RLConfig,
    SequenceAgent,
    autocast,
    masked_mean,
    mlp,
    optimise,
    soft_update,
)
from memrl_core.models.history import HistoryEncoder, ModelConfig
from memrl_core.replay import SequenceBatch


@dataclass
class TD3Config(RLConfig):
    """TD3 hyperparameters (Fujimoto et al. 2018, with the paper's Table 4 defaults)."""

    exploration_noise: float = field(default=0.1, metadata={
        "help": "std of the Gaussian acting noise, in units of half the action range"})
    policy_noise: float = field(default=0.2, metadata={
        "help": "std of the target policy smoothing noise"})
    noise_clip: float = field(default=0.5, metadata={"help": "clip of the smoothing noise"})
    policy_delay: int = field(default=2, metadata={
        "help": "critic updates per actor (and target) update"})

    def validate(self) -> None:
        super().validate()
        if min(self.exploration_noise, self.policy_noise, self.noise_clip) < 0:
            raise ValueError("exploration_noise, policy_noise and noise_clip must be >= 0")
        if self.policy_delay < 1:
            raise ValueError(f"policy_delay must be >= 1, got {self.policy_delay}")


class TD3(SequenceAgent):
    """TD3 on a shared history encoder with ``L_sha-ours`` (module docstring)."""

    metrics = ("critic_loss", "actor_loss", "grad_norm")  # actor_loss every policy_delay updates

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        model: ModelConfig,
        cfg: TD3Config,
        horizon: int,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        if not isinstance(action_space, gym.spaces.Box) or not np.isfinite(
                action_space.low).all() or not np.isfinite(action_space.high).all():
            raise ValueError(f"TD3 needs a bounded Box action space, got {action_space}")
        cfg.validate()
        self.cfg, self.device = cfg, torch.device(device)
        m = int(np.prod(action_space.shape))
        self.action_shape = tuple(action_space.shape)
        self.history = HistoryEncoder(observation_space, action_space, model, max_len=horizon + 1)
        d = self.history.out_dim
        self.actor = nn.Sequential(mlp(d, cfg.hidden, m), nn.Tanh())
        self.critics = nn.ModuleList([mlp(d + m, cfg.hidden, 1), mlp(d + m, cfg.hidden, 1)])
        self.target = nn.ModuleDict({
            "history": copy.deepcopy(self.history), "actor": copy.deepcopy(self.actor),
            "critics": copy.deepcopy(self.critics)}).requires_grad_(False)
        self.register_buffer("low", torch.as_tensor(action_space.low, dtype=torch.float32))
        self.register_buffer("high", torch.as_tensor(action_space.high, dtype=torch.float32))
        self.register_buffer("updates", torch.zeros((), dtype=torch.long))
        self.to(self.device)
        self.params = [*self.history.parameters(), *self.critics.parameters(),
                       *self.actor.parameters()]
        self.online_params = [*self.history.parameters(), *self.actor.parameters(),
                              *self.critics.parameters()]
        self.target_params = [*self.target["history"].parameters(),
                              *self.target["actor"].parameters(),
                              *self.target["critics"].parameters()]
        self.optimiser = torch.optim.Adam(self.params, lr=cfg.lr, fused=True)

    def normalise(self, a_env: torch.Tensor) -> torch.Tensor:
        """Environment actions in ``[low, high]`` -> ``[-1, 1]`` (flattened to ``[.., m]``)."""
        a = a_env.float().reshape(*a_env.shape[: a_env.dim() - len(self.action_shape)], -1)
        return 2.0 * (a - self.low.flatten()) / (self.high - self.low).flatten() - 1.0

    def action_features(self, actions: torch.Tensor) -> torch.Tensor:
        return self.normalise(actions)

    def _act_from_latent(self, z_t: torch.Tensor, greedy: bool) -> torch.Tensor:
        a = self.actor(z_t)
        if not greedy:
            a = (a + self.cfg.exploration_noise * torch.randn_like(a)).clamp(-1.0, 1.0)
        a_env = self.low.flatten() + (a + 1.0) * 0.5 * (self.high - self.low).flatten()
        return a_env.reshape(-1, *self.action_shape)

    def loss(
        self, batch: SequenceBatch, with_actor: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``(L_Q, actor term)`` of the module docstring (actor term 0 if not ``with_actor``)."""
        prev = self.prev_actions(batch)
        a = self.normalise(batch.actions)
        with autocast(self.cfg.bf16, self.device):
            z = self.history(batch.obs, prev)  # [B, K+1, D]
            za = torch.cat([z[:, :-1], a.to(z.dtype)], -1)
            q1, q2 = (c(za).float().squeeze(-1) for c in self.critics)
            with torch.no_grad():
                z_bar = self.target["history"](batch.obs, prev)[:, 1:]
                a_bar = self.target["actor"](z_bar).float()
                noise = (self.cfg.policy_noise * torch.randn_like(a_bar)).clamp(
                    -self.cfg.noise_clip, self.cfg.noise_clip)
                a_next = (a_bar + noise).clamp(-1.0, 1.0)
                za_next = torch.cat([z_bar, a_next.to(z_bar.dtype)], -1)
                q_next = torch.minimum(*(c(za_next).float().squeeze(-1)
                                         for c in self.target["critics"]))
        y = batch.rewards + self.cfg.gamma * (1.0 - batch.terminated) * q_next
        critic_loss = masked_mean((q1 - y) ** 2 + (q2 - y) ** 2, batch.mask)
        if not with_actor:
            return critic_loss, torch.zeros((), device=z.device)
        with autocast(self.cfg.bf16, self.device):
            a_pi = self.actor(z[:, :-1])
            frozen = {k: v.detach() for k, v in self.critics[0].named_parameters()}
            q_pi = functional_call(self.critics[0], frozen,
                                   (torch.cat([z[:, :-1].detach(), a_pi], -1),))
        return critic_loss, -masked_mean(q_pi.float().squeeze(-1), batch.mask)

    def update(self, batch: SequenceBatch) -> dict[str, float]:
        self.train()
        with_actor = int(self.updates) % self.cfg.policy_delay == 0
        critic_loss, actor_loss = self.loss(batch, with_actor)
        norm = optimise(critic_loss + actor_loss, self.optimiser, self.params,
                        self.cfg.grad_clip, "TD3")
        if with_actor:
            soft_update(self.target_params, self.online_params, self.cfg.tau)
        self.updates += 1
        out = {"critic_loss": critic_loss.item(), "grad_norm": norm}
        if with_actor:
            out["actor_loss"] = actor_loss.item()
        return out
