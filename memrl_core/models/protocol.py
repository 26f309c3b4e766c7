"""The contract of the sequence models, written once: :class:`SeqEncoder`.

The history encoder (:mod:`memrl_core.models.history`) turns a history into the sequence of its
embedded inputs ``x_1 .. x_L`` and hands it to a sequence model, which returns one latent
``z_t = f(x_1, ..., x_t)`` per step. Training reads whole sequences at once (``forward``);
acting reads one step at a time and carries a state between steps (``initial_state``, ``step``).
Both must compute the same map: ``step`` fed ``x_1 .. x_L`` returns the ``z_t`` of ``forward``.

The LSTM (:mod:`memrl_core.models.lstm`) and GPT (:mod:`memrl_core.models.gpt`) encoders keep
this contract; the history encoder picks one by name from its registry
(:data:`memrl_core.models.history.SEQ_ENCODERS`), and the tests check every registered encoder
against it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import torch


@runtime_checkable
class SeqEncoder(Protocol):
    """A causal sequence model ``z_t = f(x_1, ..., x_t)``, batch first.

    Shapes: ``B`` sequences, ``L`` steps, ``F`` input features, ``D = out_dim`` output features.
    Padding is always on the right (every sequence starts at its first step), so a causal model
    never lets a padded step change a real one.

    The state is opaque: whatever ``initial_state`` returns, read and returned only by ``step``
    (the LSTM's ``(h, c)``, GPT's position and key/value caches).
    """

    out_dim: int
    """``D``, the width of every ``z_t``."""

    def __call__(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """``forward`` (as every ``torch.nn.Module`` is called)."""
        ...

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """``x [B, L, F]``, ``mask [B, L]`` bool or ``None`` -> ``z [B, L, D]``.

        ``z[:, t]`` depends on ``x[:, :t + 1]`` only; outputs where ``mask`` is False are zero.
        """
        ...

    def initial_state(self, batch_size: int) -> Any:
        """The state before the first step of ``batch_size`` sequences."""
        ...

    def step(self, x_t: torch.Tensor, state: Any) -> tuple[torch.Tensor, Any]:
        """``x_t [B, F]``, the state after steps ``1 .. t-1`` -> ``(z_t [B, D], the state after
        step t)``; equal to ``forward``'s ``z[:, t]`` to 1e-5 in ``eval()`` mode."""
        ...
