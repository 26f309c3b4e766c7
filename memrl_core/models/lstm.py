"""LSTM sequence encoder (Ni et al. 2023, App. D.1, Table 2: hidden size 128, 1, 2 or 4 layers).

A :class:`~memrl_core.models.protocol.SeqEncoder` (shapes, ``step`` and ``mask`` there). The
state is ``(h, c)``, each ``[num_layers, B, hidden_size]``; ``step`` is one step of the same
``nn.LSTM``. Being causal, it needs ``mask`` only to zero the outputs of the padded steps.

Mixed precision: under a bfloat16 ``torch.autocast`` (the agents' ``bf16`` option) ``forward``
casts the weights and the input to bfloat16 itself and runs the LSTM with autocast off. On CPU,
autocast's own LSTM path runs the recurrence twice: measured here (batch 64, 22 steps, forward
and backward, one thread) this path took 2.3 times less time, and a whole DDQN update about 12%
less (``benchmarks/bench_agents.py --lstm-path``). It computes the same numbers as autocast's
path, bit for bit (tested), and it also runs on a CPU without native bfloat16, where oneDNN has
no bfloat16 LSTM and autocast's path fails. The weights stay float32; the casts are
differentiable, so their gradients arrive in float32.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.func import functional_call

LSTMState = tuple[torch.Tensor, torch.Tensor]


class LSTMEncoder(nn.Module):
    """``z_t = h_t`` of a stacked LSTM (Hochreiter and Schmidhuber 1997) over ``x_1 .. x_t``."""

    def __init__(self, input_dim: int, hidden_size: int = 128, num_layers: int = 1) -> None:
        super().__init__()
        if input_dim < 1 or hidden_size < 1 or num_layers < 1:
            raise ValueError(f"input_dim, hidden_size and num_layers must be >= 1, got "
                             f"{input_dim}, {hidden_size}, {num_layers}")
        self.lstm = nn.LSTM(input_dim, hidden_size, num_layers, batch_first=True)
        self.out_dim = hidden_size

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        device = x.device.type
        if torch.is_autocast_enabled(device) and \
                torch.get_autocast_dtype(device) == torch.bfloat16:
            with torch.autocast(device, enabled=False):
                weights = {n: p.to(torch.bfloat16) for n, p in self.lstm.named_parameters()}
                z, _ = functional_call(self.lstm, weights, (x.to(torch.bfloat16),))
        else:
            z, _ = self.lstm(x)
        return z if mask is None else z * mask.unsqueeze(-1).to(z.dtype)

    def initial_state(self, batch_size: int) -> LSTMState:
        """``(h_0, c_0)``, zeros of shape ``[num_layers, batch_size, hidden_size]``."""
        p = next(self.parameters())
        shape = (self.lstm.num_layers, batch_size, self.lstm.hidden_size)
        return torch.zeros(shape, device=p.device), torch.zeros(shape, device=p.device)

    def step(self, x_t: torch.Tensor, state: LSTMState) -> tuple[torch.Tensor, LSTMState]:
        z, state = self.lstm(x_t.unsqueeze(1), state)
        return z.squeeze(1), state
