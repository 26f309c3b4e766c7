"""Memory-based SAC-Discrete with a fixed entropy temperature (Christodoulou 2019; Ni et al.
2023, Sec. 5 and Table 4: temperature ``alpha = 0.1``), used on the pixel tasks.

Networks: one history encoder ``z_t = f_phi(h_t)`` (vector or CNN embedder + LSTM/GPT) shared by
an actor ``pi_nu(. | z_t)`` (softmax of an MLP) and twin critics ``Q_omega_i(z_t) in R^{|A|}``;
targets ``(phi_bar, omega_bar_i)`` by Polyak averaging. On the real steps ``t`` of a sequence:

    V_bar(h_{t+1}) = sum_a pi(a | z_{t+1}) [min_i Q_bar_i(h_{t+1}, a) - alpha log pi(a | z_{t+1})]
    L_Q      = mean_t sum_i (Q_i(h_t, a_t) - r_t - gamma (1 - d_t) V_bar(h_{t+1}))^2
    L_pi     = mean_t sum_a pi_nu(a | f_phi(h_t)) [alpha log pi_nu(a | f_phi(h_t))
                                                    - min_i Q_{omega_bar_i}(f_{phi_bar}(h_t), a)]

``L_pi`` is the paper's ``L_sha-ours`` (App. C): the critic ``(phi, omega)`` is frozen inside the
actor loss (its Q-values enter as constants) while the actor's own input ``f_phi(h_t)`` keeps its
gradient, so the shared encoder gets exactly the gradients of separate actor and critic
encoders. One Adam step on ``L_Q + L_pi`` updates ``phi, omega, nu`` together.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import gymnasium as gym
import torch
import torch.nn.functional as F
from torch import nn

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
class SACDiscreteConfig(RLConfig):
    """SAC-Discrete hyperparameters (paper's Table 4 defaults)."""

    alpha: float = field(default=0.1, metadata={
        "help": "fixed entropy temperature (paper: 0.1)"})

    def validate(self) -> None:
        super().validate()
        if self.alpha < 0:
            raise ValueError(f"alpha must be >= 0, got {self.alpha}")


class SACDiscrete(SequenceAgent):
    """SAC-Discrete on a shared history encoder (module docstring)."""

    metrics = ("critic_loss", "actor_loss", "entropy", "grad_norm")

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        model: ModelConfig,
        cfg: SACDiscreteConfig,
        horizon: int,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        if not isinstance(action_space, gym.spaces.Discrete):
            raise ValueError(f"SAC-Discrete needs a Discrete action space, got {action_space}")
        cfg.validate()
        self.cfg, self.device = cfg, torch.device(device)
        n = int(action_space.n)
        self.history = HistoryEncoder(observation_space, action_space, model, max_len=horizon + 1)
        d = self.history.out_dim
        self.actor = mlp(d, cfg.hidden, n)
        self.critics = nn.ModuleList([mlp(d, cfg.hidden, n), mlp(d, cfg.hidden, n)])
        self.target = nn.ModuleDict({"history": copy.deepcopy(self.history),
                                     "critics": copy.deepcopy(self.critics)}).requires_grad_(False)
        self.to(self.device)
        self.params = [*self.history.parameters(), *self.critics.parameters(),
                       *self.actor.parameters()]
        self.target_params = [*self.target["history"].parameters(),
                              *self.target["critics"].parameters()]
        self.online_params = [*self.history.parameters(), *self.critics.parameters()]
        self.optimiser = torch.optim.Adam(self.params, lr=cfg.lr, fused=True)

    def _act_from_latent(self, z_t: torch.Tensor, greedy: bool) -> torch.Tensor:
        logits = self.actor(z_t)
        if greedy:
            return logits.argmax(-1)
        return torch.multinomial(F.softmax(logits, -1), 1).squeeze(-1)

    def loss(self, batch: SequenceBatch) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(L_Q, L_pi, policy entropy)`` of the module docstring."""
        prev = self.prev_actions(batch)
        alpha, mask = self.cfg.alpha, batch.mask
        with autocast(self.cfg.bf16, self.device):
            z = self.history(batch.obs, prev)  # [B, K+1, D]
            logp = F.log_softmax(self.actor(z).float(), -1)
            q1, q2 = (c(z).float() for c in self.critics)
            with torch.no_grad():
                z_bar = self.target["history"](batch.obs, prev)[:, 1:]
                q_bar = torch.minimum(*(c(z_bar).float() for c in self.target["critics"]))
        pi = logp.exp()
        with torch.no_grad():
            v_next = (pi[:, 1:] * (q_bar - alpha * logp[:, 1:])).sum(-1)
            y = batch.rewards + self.cfg.gamma * (1.0 - batch.terminated) * v_next
        a = batch.actions.long().unsqueeze(-1)
        td = [(q[:, :-1].gather(-1, a).squeeze(-1) - y) ** 2 for q in (q1, q2)]
        critic_loss = masked_mean(td[0] + td[1], mask)
        q_frozen = torch.minimum(q1, q2)[:, :-1].detach()  # Q_{omega_bar}(f_{phi_bar}(h_t), .)
        p, lp = pi[:, :-1], logp[:, :-1]
        actor_loss = masked_mean((p * (alpha * lp - q_frozen)).sum(-1), mask)
        entropy = masked_mean(-(p * lp).sum(-1), mask).detach()
        return critic_loss, actor_loss, entropy

    def update(self, batch: SequenceBatch) -> dict[str, float]:
        self.train()
        critic_loss, actor_loss, entropy = self.loss(batch)
        norm = optimise(critic_loss + actor_loss, self.optimiser, self.params,
                        self.cfg.grad_clip, "SAC-Discrete")
        soft_update(self.target_params, self.online_params, self.cfg.tau)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(),
                "entropy": entropy.item(), "grad_norm": norm}
