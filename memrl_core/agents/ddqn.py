"""Memory-based Double DQN with epsilon-greedy exploration (Ni et al. 2023, Sec. 5, App. D.1).

Network (the paper's Fig. 9, left): ``z_t = f_phi(h_t)`` (embedders + LSTM/GPT), then an MLP
``Q_omega(z_t) in R^{|A|}``. A target copy ``(phi_bar, omega_bar)`` tracks it by Polyak averaging.

Loss on a batch of sequences (whole episodes on the T-Mazes), over the real steps ``t``:

    y_t = r_t + gamma (1 - d_t) Q_bar(h_{t+1}, argmax_a Q(h_{t+1}, a))      (van Hasselt et al.)
    L(phi, omega) = mean_t (Q(h_t, a_t) - y_t)^2

One encoder pass over the ``K + 1`` inputs of a sequence gives both ``Q(h_t, .)`` and
``Q(h_{t+1}, .)``; the target network makes one more pass, without gradients.

``n_step = n > 1`` replaces the one-step target by the uncorrected ``n``-step return (as in
Rainbow and R2D2; the paper uses ``n = 1``). With ``m = min(n, steps left in the sequence)``:

    y_t = sum_{i < m} gamma^i r_{t+i}
          + gamma^m (1 - d_{t+m-1}) Q_bar(h_{t+m}, argmax_a Q(h_{t+m}, a))

A step's reward then reaches the value ``n`` steps before it in one update instead of ``n``
(the final reward of a T-Maze crosses its corridor in ``T / n`` lags of the target network);
the price is a bias towards the epsilon-greedy behaviour of the ``m - 1`` steps after ``t``.

Exploration: epsilon decays linearly from 1.0 to ``1/T`` over the first 10% of the episodes
(Table 4: ``linear(1.0, 1/T, 0.1 * num_episodes)``). With ``epsilon = 1/T`` the chance that a
whole episode of ``T`` steps is played without a random action is ``(1 - 1/T)^T -> 1/e ~ 0.368``
as ``T -> infinity``: a constant fraction of the episodes shows the greedy policy end to end,
whatever ``T``, which the T-Mazes need since they reward only deterministic behaviour.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import gymnasium as gym
import torch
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
class DDQNConfig(RLConfig):
    """DDQN hyperparameters (paper's Table 4 defaults)."""

    epsilon_start: float = field(default=1.0, metadata={"help": "initial epsilon (paper: 1.0)"})
    epsilon_end: float | None = field(default=None, metadata={
        "help": "final epsilon (default: 1/T, the paper's choice)"})
    epsilon_fraction: float = field(default=0.1, metadata={
        "help": "fraction of the budget over which epsilon decays (paper: 0.1)"})
    n_step: int = field(default=1, metadata={
        "help": "steps of reward in the TD target before it bootstraps (paper: 1)"})

    def validate(self) -> None:
        super().validate()
        if isinstance(self.n_step, bool) or not isinstance(self.n_step, int) or self.n_step < 1:
            raise ValueError(f"n_step must be an integer >= 1, got {self.n_step!r}")
        for name in ("epsilon_start", "epsilon_end", "epsilon_fraction"):
            v = getattr(self, name)
            if v is not None and not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")


def n_step_targets(rewards: torch.Tensor, terminated: torch.Tensor, mask: torch.Tensor,
                   bootstrap: torch.Tensor, gamma: float, n: int) -> torch.Tensor:
    """``y_t`` of the module docstring for every step of ``B`` padded sequences of ``K`` steps.

    ``bootstrap[:, j]`` is ``Q_bar(h_{j+1}, argmax_a Q(h_{j+1}, a))``; ``d`` can be 1 only at a
    sequence's last real step (an episode ends there), so the window of ``m`` steps holds no
    earlier end. Padded steps get a value that the loss masks out."""
    K = rewards.shape[1]
    r = rewards * mask
    padded = torch.nn.functional.pad(r, (0, n - 1))
    returns = sum(gamma ** i * padded[:, i:i + K] for i in range(n))  # zeros past the end
    t = torch.arange(K, device=rewards.device)
    m = (mask.sum(1, keepdim=True) - t).clamp(1, n)  # [B, K]: steps summed before bootstrapping
    last = t + m - 1  # the window's last step; the bootstrap is the value after it
    discount = torch.pow(torch.tensor(gamma, dtype=bootstrap.dtype), m)
    return returns + discount * (1.0 - terminated.gather(1, last)) * bootstrap.gather(1, last)


def epsilon_schedule(fraction: float, start: float, end: float, decay_fraction: float) -> float:
    """``linear(start, end, decay_fraction)`` at training progress ``fraction`` in [0, 1]."""
    if decay_fraction <= 0:
        return end
    return start + (end - start) * min(1.0, fraction / decay_fraction)


class DDQN(SequenceAgent):
    """Double DQN on a shared history encoder (module docstring)."""

    metrics = ("critic_loss", "q_mean", "grad_norm")

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        model: ModelConfig,
        cfg: DDQNConfig,
        horizon: int,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        if not isinstance(action_space, gym.spaces.Discrete):
            raise ValueError(f"DDQN needs a Discrete action space, got {action_space}")
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        cfg.validate()
        self.cfg, self.device = cfg, torch.device(device)
        self.num_actions = int(action_space.n)
        self.history = HistoryEncoder(observation_space, action_space, model, max_len=horizon + 1)
        self.q = mlp(self.history.out_dim, cfg.hidden, self.num_actions)
        self.target = nn.ModuleDict({"history": copy.deepcopy(self.history),
                                     "q": copy.deepcopy(self.q)}).requires_grad_(False)
        self.epsilon_end = 1.0 / horizon if cfg.epsilon_end is None else cfg.epsilon_end
        self.epsilon = cfg.epsilon_start
        self.to(self.device)
        self.params = list(self.history.parameters()) + list(self.q.parameters())
        self.target_params = list(self.target["history"].parameters()) + list(
            self.target["q"].parameters())
        self.optimiser = torch.optim.Adam(self.params, lr=cfg.lr, fused=True)

    def set_progress(self, fraction: float) -> None:
        self.epsilon = epsilon_schedule(fraction, self.cfg.epsilon_start, self.epsilon_end,
                                        self.cfg.epsilon_fraction)

    def _act_from_latent(self, z_t: torch.Tensor, greedy: bool) -> torch.Tensor:
        a = self.q(z_t).argmax(-1)
        if greedy:
            return a
        explore = torch.rand(a.shape, device=a.device) < self.epsilon
        return torch.where(explore, torch.randint_like(a, self.num_actions), a)

    def loss(self, batch: SequenceBatch) -> tuple[torch.Tensor, torch.Tensor]:
        """``(L, mean Q(h_t, a_t))`` of the module docstring."""
        prev = self.prev_actions(batch)
        with autocast(self.cfg.bf16, self.device):
            q_all = self.q(self.history(batch.obs, prev)).float()  # [B, K+1, |A|]
            with torch.no_grad():
                q_bar = self.target["q"](self.target["history"](batch.obs, prev)).float()
        a_star = q_all[:, 1:].detach().argmax(-1, keepdim=True)
        bootstrap = q_bar[:, 1:].gather(-1, a_star).squeeze(-1)
        y = n_step_targets(batch.rewards, batch.terminated, batch.mask, bootstrap,
                           self.cfg.gamma, self.cfg.n_step)
        q_sa = q_all[:, :-1].gather(-1, batch.actions.long().unsqueeze(-1)).squeeze(-1)
        return masked_mean((q_sa - y) ** 2, batch.mask), masked_mean(q_sa.detach(), batch.mask)

    def update(self, batch: SequenceBatch) -> dict[str, float]:
        self.train()
        loss, q_mean = self.loss(batch)
        norm = optimise(loss, self.optimiser, self.params, self.cfg.grad_clip, "DDQN critic")
        soft_update(self.target_params, self.params, self.cfg.tau)
        return {"critic_loss": loss.item(), "q_mean": q_mean.item(), "grad_norm": norm}
