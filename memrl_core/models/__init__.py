"""Sequence models of the agents: embedders, LSTM and GPT encoders, the history encoder.

Every sequence model keeps one contract, :class:`~memrl_core.models.protocol.SeqEncoder`
(``forward``, ``initial_state``, ``step``, ``out_dim``); :data:`SEQ_ENCODERS` names them.
"""

from memrl_core.models.embedders import PixelEmbedder, VectorEmbedder
from memrl_core.models.gpt import GPTEncoder, sinusoidal_positions
from memrl_core.models.history import (
    ENCODERS,
    SEQ_ENCODERS,
    HistoryEncoder,
    ModelConfig,
    SeqEncoderFactory,
    action_dim,
)
from memrl_core.models.lstm import LSTMEncoder
from memrl_core.models.protocol import SeqEncoder

__all__ = [
    "ENCODERS",
    "GPTEncoder",
    "HistoryEncoder",
    "LSTMEncoder",
    "ModelConfig",
    "PixelEmbedder",
    "SEQ_ENCODERS",
    "SeqEncoder",
    "SeqEncoderFactory",
    "VectorEmbedder",
    "action_dim",
    "sinusoidal_positions",
]
