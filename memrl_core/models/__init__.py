"""Sequence models of the agents: embedders, LSTM and GPT encoders, the history encoder.

Every sequence model follows one ``SeqEncoder`` contract (see :mod:`memrl_core.models.lstm`):
``forward(x [B, T, F], mask [B, T] bool | None) -> [B, T, D]``,
``step(x_t [B, F], state) -> (y_t [B, D], state)`` and ``initial_state(batch_size)``.
"""

from memrl_core.models.embedders import PixelEmbedder, VectorEmbedder
from memrl_core.models.gpt import GPTEncoder, sinusoidal_positions
from memrl_core.models.history import ENCODERS, HistoryEncoder, ModelConfig, action_dim
from memrl_core.models.lstm import LSTMEncoder

__all__ = [
    "ENCODERS",
    "GPTEncoder",
    "HistoryEncoder",
    "LSTMEncoder",
    "ModelConfig",
    "PixelEmbedder",
    "VectorEmbedder",
    "action_dim",
    "sinusoidal_positions",
]
