"""What the three agents share: the paper's RL hyperparameters, MLP heads, Polyak averaging,
and one guarded optimisation step (gradient-norm clipping and a NaN/Inf stop).

Hyperparameters (Ni et al. 2023, App. D.1, Table 4): MLP hidden sizes (256, 256), discount
``gamma = 0.99``, target update rate ``tau = 0.005``, learning rate 3e-4, batch of 64 sequences.
Target networks follow ``theta_bar <- (1 - tau) theta_bar + tau theta`` after each update.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import ClassVar

import torch
from torch import nn


class NonFiniteError(FloatingPointError):
    """A loss or gradient became NaN/Inf; the update was not applied."""


@dataclass
class RLConfig:
    """Hyperparameters common to DDQN, SAC-Discrete and TD3 (paper's Table 4 defaults)."""

    hidden: tuple[int, ...] = field(default=(256, 256), metadata={
        "help": "hidden sizes of the MLP heads (paper: 256,256)"})
    gamma: float = field(default=0.99, metadata={"help": "discount factor (paper: 0.99)"})
    tau: float = field(default=0.005, metadata={"help": "target update rate (paper: 0.005)"})
    lr: float = field(default=3e-4, metadata={"help": "Adam learning rate (paper: 3e-4)"})
    batch_size: int = field(default=64, metadata={"help": "sequences per update (paper: 64)"})
    grad_clip: float = field(default=1.0, metadata={
        "help": "max global gradient norm, 0 = no clipping"})
    bf16: bool = field(default=False, metadata={
        "help": "bfloat16 autocast for the update's forward passes (CPU AMX / CUDA; a CPU "
                "without AMX or AVX-512-BF16 emulates it, an order of magnitude slower)"})

    def validate(self) -> None:
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden must be a non-empty tuple of sizes >= 1, got {self.hidden}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if not 0.0 < self.tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {self.tau}")
        if self.lr <= 0 or self.batch_size < 1 or self.grad_clip < 0:
            raise ValueError(f"lr must be > 0, batch_size >= 1, grad_clip >= 0; got lr={self.lr}, "
                             f"batch_size={self.batch_size}, grad_clip={self.grad_clip}")


def mlp(in_dim: int, hidden: Iterable[int], out_dim: int) -> nn.Sequential:
    """``Linear-ReLU`` for each hidden size, then a final ``Linear`` to ``out_dim``."""
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(in_dim, h), nn.ReLU()]
        in_dim = h
    return nn.Sequential(*layers, nn.Linear(in_dim, out_dim))


@torch.no_grad()
def soft_update(target: list[torch.Tensor], online: list[torch.Tensor], tau: float) -> None:
    """Polyak averaging ``theta_bar <- theta_bar + tau (theta - theta_bar)``, fused over lists."""
    torch._foreach_lerp_(target, online, tau)


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of ``x`` over the real steps (``mask`` True)."""
    m = mask.to(x.dtype)
    return (x * m).sum() / m.sum().clamp(min=1.0)


def autocast(enabled: bool, device: torch.device) -> contextlib.AbstractContextManager:
    """bfloat16 autocast on ``device`` when enabled (parameters and optimiser stay float32)."""
    if not enabled:
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16)


def cpu_has_native_bf16() -> bool:
    """Whether this CPU computes in bfloat16 natively (AMX or AVX-512-BF16), as PyTorch's CPU
    kernels detect it. Where it does not (AVX2 only, as most laptops), bfloat16 is emulated and
    ``bf16`` autocast makes an update an order of magnitude slower instead of faster
    (``benchmarks/bench_agents.py --only update --bf16 0 1`` measures both)."""
    cpu = torch.cpu
    return bool(cpu._is_amx_tile_supported() or cpu._is_avx512_bf16_supported())


def emulated_bf16_note() -> str:
    """A one-line note for runs about to train in ``bf16`` on this machine when its CPU
    emulates bfloat16 and it has no CUDA; ``""`` when bfloat16 is native here."""
    if torch.cuda.is_available() or cpu_has_native_bf16():
        return ""
    return (f"note: these runs use bf16 autocast, which this CPU "
            f"({torch.backends.cpu.get_cpu_capability()}, no AMX or AVX-512-BF16) emulates: "
            "they train an order of magnitude slower than in float32 and than the wall times "
            "in results/")


def optimise(
    loss: torch.Tensor, optimiser: torch.optim.Optimizer, params: list[nn.Parameter],
    grad_clip: float, what: str,
) -> float:
    """``backward``, clip the global gradient norm to ``grad_clip``, step; return the norm.

    Raises :class:`NonFiniteError` (before any parameter changes) if the loss or the gradient
    norm is NaN/Inf: the paper reports NaN gradients for LSTMs at ``T = 1000``.
    """
    optimiser.zero_grad(set_to_none=True)
    loss.backward()
    max_norm = grad_clip if grad_clip > 0 else float("inf")
    norm = torch.nn.utils.clip_grad_norm_(params, max_norm, foreach=True)
    if not (torch.isfinite(loss) and torch.isfinite(norm)):
        raise NonFiniteError(f"{what}: non-finite loss ({loss.item()}) or gradient norm "
                             f"({norm.item()}); update not applied")
    optimiser.step()
    return float(norm)


class SequenceAgent(nn.Module):
    """Base of the agents: a history encoder ``f_phi`` shared by all heads, acting step by step.

    Subclasses define ``history`` (a :class:`~memrl_core.models.HistoryEncoder`), ``optimiser``,
    ``_act_from_latent(z_t, greedy) -> actions``, ``update(batch) -> dict of metrics`` and
    ``metrics``, the names of those metrics (the columns they get in the trainer's log).
    ``act(obs_t, prev_act_t, state, greedy)`` runs the encoder's incremental form in ``eval()``
    mode (no dropout) without gradients.
    """

    metrics: ClassVar[tuple[str, ...]]
    """The keys of ``update``'s dict; an update may leave some out (TD3's delayed actor loss)."""
    device: torch.device
    optimiser: torch.optim.Optimizer

    def initial_state(self, batch_size: int):
        return self.history.initial_state(batch_size)

    def action_features(self, actions: torch.Tensor) -> torch.Tensor:
        """Input features ``[.., A]`` of actions as the environment takes them."""
        return self.history.action_features(actions)

    @torch.no_grad()
    def act(self, obs_t: torch.Tensor, prev_act_t: torch.Tensor, state, greedy: bool):
        """``(a_t, state)`` from ``o_t`` [N, *obs], ``a_{t-1}`` features [N, A] (zeros at t=1)."""
        was_training = self.training
        self.eval()
        z_t, state = self.history.step(obs_t, prev_act_t, state)
        actions = self._act_from_latent(z_t, greedy)
        self.train(was_training)
        return actions, state

    def train(self, mode: bool = True) -> SequenceAgent:
        """Train/eval mode for the online networks; the target networks stay in ``eval()``
        (no dropout in the bootstrap targets)."""
        super().train(mode)
        if hasattr(self, "target"):
            self.target.eval()
        return self

    def set_progress(self, fraction: float) -> None:
        """Training progress in [0, 1] (episodes or steps done / budget); used by schedules."""

    def prev_actions(self, batch) -> torch.Tensor:
        """``a_{j-1}`` features for every input step ``j = 0 .. K`` of a batch: the action before
        the window (zeros at an episode's start), then the window's own actions."""
        first = self.action_features(batch.prev_action) * batch.has_prev.unsqueeze(-1)
        return torch.cat([first.unsqueeze(1), self.action_features(batch.actions)], dim=1)

    def full_state_dict(self) -> dict:
        return {"model": self.state_dict(), "optimiser": self.optimiser.state_dict()}

    def load_full_state_dict(self, state: dict) -> None:
        self.load_state_dict(state["model"])
        self.optimiser.load_state_dict(state["optimiser"])
