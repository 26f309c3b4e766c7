"""The history encoder ``f_phi``: embedders + a sequence model (Ni et al. 2023, App. D.1, Fig. 9).

A history ``h_t = (o_1, a_1, ..., a_{t-1}, o_t)`` is read as the sequence of inputs
``x_s = [emb_o(o_s), emb_a(a_{s-1})]`` (``a_0 = 0``), and ``z_t = f_phi(h_t)`` is the sequence
model's output at step ``t``. Actor and critic heads read ``z_t``; one encoder is shared by both.
The sequence model is chosen by name from :data:`SEQ_ENCODERS`; every one keeps the
:class:`~memrl_core.models.protocol.SeqEncoder` contract.

:class:`ModelConfig` holds the paper's defaults (Tables 2 and 3): embedding sizes 32/16 for the
LSTM, 64/64 for GPT, 100/0 for pixels; hidden size 128; GPT dropout 0.1.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import torch
import torch.nn.functional as F
from torch import nn

from memrl_core.checks import MAX_LAYERS, MAX_WIDTH, Range, check_fields
from memrl_core.models.embedders import PixelEmbedder, VectorEmbedder
from memrl_core.models.gpt import GPTEncoder
from memrl_core.models.lstm import LSTMEncoder
from memrl_core.models.protocol import SeqEncoder

SeqEncoderFactory = Callable[[int, "ModelConfig", int], SeqEncoder]
"""``factory(input_dim, cfg, max_len)``: a sequence model reading ``input_dim`` features per
step, sized by ``cfg``, for sequences of at most ``max_len`` steps (GPT's positional table; the
LSTM has no such limit)."""

SEQ_ENCODERS: dict[str, SeqEncoderFactory] = {
    "lstm": lambda input_dim, cfg, max_len: LSTMEncoder(input_dim, cfg.hidden_size, cfg.layers),
    "gpt": lambda input_dim, cfg, max_len: GPTEncoder(input_dim, cfg.hidden_size, cfg.layers,
                                                      cfg.heads, cfg.dropout, max_len,
                                                      cfg.attn_cap, cfg.qk_norm),
}
"""The sequence models by name: the LSTM of Table 2 and the GPT of Table 3."""
ENCODERS = tuple(SEQ_ENCODERS)
EMBEDDERS = ("auto", "vector", "pixel")
# (obs, act) embedding sizes of the paper's Tables 2 (LSTM) and 3 (Transformer)
PAPER_EMBED = {"lstm": (32, 16), "gpt": (64, 64)}


@dataclass
class ModelConfig:
    """The history encoder's hyperparameters; ``None`` means the paper's value for the encoder.
    Each number's allowed values are its ``metadata["range"]`` (checked by :meth:`validate`)."""

    encoder: str = field(default="lstm", metadata={
        "help": f"sequence model: {' | '.join(ENCODERS)}"})
    layers: int = field(default=1, metadata={"help": "LSTM/GPT layers (paper: 1, 2, 4)",
                                             "range": Range(1, MAX_LAYERS)})
    heads: int = field(default=1, metadata={"help": "GPT attention heads (paper: 1, 2, 4)",
                                            "range": Range(1, MAX_LAYERS)})
    hidden_size: int = field(default=128, metadata={"help": "sequence model width (paper: 128)",
                                                     "range": Range(1, MAX_WIDTH)})
    dropout: float = field(default=0.1, metadata={"help": "GPT dropout (paper: 0.1)",
                                                  "range": Range(0.0, 1.0, hi_open=True)})
    attn_cap: float = field(default=0.0, metadata={
        "help": "GPT attention logit soft cap, cap * tanh(s / cap); 0 = none (paper)",
        "range": Range(0.0, 100.0)})
    qk_norm: float = field(default=0.0, metadata={
        "help": "GPT attention logits qk_norm * cos(q, k) (QK normalisation); 0 = none (paper)",
        "range": Range(0.0, 100.0)})
    embedder: str = field(default="auto", metadata={
        "help": f"observation embedder: {' | '.join(EMBEDDERS)} (auto: pixel for (C, H, W) obs)"})
    obs_embed: int | None = field(default=None, metadata={
        "help": "observation embedding size (default: paper's, 32 LSTM / 64 GPT / 100 pixel)",
        "range": Range(1, MAX_WIDTH)})
    act_embed: int | None = field(default=None, metadata={
        "help": "action embedding size, 0 = none (default: paper's, 16 / 64 / 0 pixel)",
        "range": Range(0, MAX_WIDTH)})

    def validate(self) -> None:
        """Raise ``TypeError``/``ValueError`` naming the first option out of its range."""
        check_fields(self)
        if self.encoder not in ENCODERS:
            raise ValueError(f"encoder must be one of {ENCODERS}, got {self.encoder!r}")
        if self.embedder not in EMBEDDERS:
            raise ValueError(f"embedder must be one of {EMBEDDERS}, got {self.embedder!r}")
        if self.hidden_size % self.heads:
            raise ValueError(f"heads={self.heads} must divide hidden_size={self.hidden_size}")
        if self.attn_cap and self.qk_norm:
            raise ValueError(f"bound the attention logits one way: attn_cap={self.attn_cap} or "
                             f"qk_norm={self.qk_norm}, not both")

    def vector_embeds(self) -> tuple[int, int]:
        """The (observation, action) embedding sizes for vector observations: those set here,
        else the paper's for the encoder (:data:`PAPER_EMBED`)."""
        po, pa = PAPER_EMBED[self.encoder]
        return (po if self.obs_embed is None else self.obs_embed,
                pa if self.act_embed is None else self.act_embed)


def action_dim(action_space: gym.Space) -> int:
    """Width of an action's input feature: ``n`` (one-hot) for ``Discrete(n)``, else its size."""
    if isinstance(action_space, gym.spaces.Discrete):
        return int(action_space.n)
    if isinstance(action_space, gym.spaces.Box):
        return math.prod(action_space.shape)
    raise TypeError(f"unsupported action space {action_space}")


class HistoryEncoder(nn.Module):
    """``z = f_phi(h)``: embed ``(o_t, a_{t-1})`` then run the sequence model (a
    :class:`~memrl_core.models.protocol.SeqEncoder`, whose state ``step`` carries).

    ``forward(obs [B, L, *obs], prev_act [B, L, A], mask) -> z [B, L, D]``;
    ``step(obs_t [B, *obs], prev_act_t [B, A], state) -> (z_t [B, D], state)``;
    ``initial_state(B)``; ``action_features(a)`` turns actions into the ``[.., A]`` inputs.
    """

    def __init__(
        self, observation_space: gym.Space, action_space: gym.Space, cfg: ModelConfig,
        max_len: int = 4096,
    ) -> None:
        super().__init__()
        cfg.validate()
        obs_shape = tuple(observation_space.shape)
        self.discrete = isinstance(action_space, gym.spaces.Discrete)
        self.action_dim = action_dim(action_space)
        pixel = cfg.embedder == "pixel" or (cfg.embedder == "auto" and len(obs_shape) == 3)
        if pixel:
            if len(obs_shape) != 3:
                raise ValueError(f"the pixel embedder needs (C, H, W) observations, got "
                                 f"{obs_shape}")
            embed_o = 100 if cfg.obs_embed is None else cfg.obs_embed
            embed_a = 0 if cfg.act_embed is None else cfg.act_embed
            self.obs_embedder: nn.Module = PixelEmbedder(obs_shape, embed=embed_o)
            self.act_embedder = (nn.Sequential(nn.Linear(self.action_dim, embed_a), nn.ReLU())
                                 if embed_a else None)
            width = embed_o + embed_a
        else:
            embed_o, embed_a = cfg.vector_embeds()
            self.obs_embedder = VectorEmbedder(math.prod(obs_shape), self.action_dim, embed_o,
                                               embed_a)
            self.act_embedder = None
            width = self.obs_embedder.out_dim
        self.pixel = pixel
        self.seq: SeqEncoder = SEQ_ENCODERS[cfg.encoder](width, cfg, max_len)
        self.out_dim = cfg.hidden_size

    def action_features(self, actions: torch.Tensor) -> torch.Tensor:
        """One-hot floats ``[.., n]`` for discrete actions (integer tensor), else floats."""
        if self.discrete:
            return F.one_hot(actions.long(), self.action_dim).float()
        return actions.float().reshape(*actions.shape[: actions.dim() - 1], self.action_dim)

    def embed(self, obs: torch.Tensor, prev_act: torch.Tensor) -> torch.Tensor:
        """``[emb_o(o_t), emb_a(a_{t-1})]``; integer observations (e.g. uint8 images) are cast
        to float as they are (scale them in the environment if needed)."""
        if not obs.is_floating_point():
            obs = obs.float()
        if self.pixel:
            e = self.obs_embedder(obs)
            return e if self.act_embedder is None else torch.cat([e, self.act_embedder(prev_act)],
                                                                 -1)
        return self.obs_embedder(obs.flatten(prev_act.dim() - 1), prev_act)

    def forward(
        self, obs: torch.Tensor, prev_act: torch.Tensor, mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        return self.seq(self.embed(obs, prev_act), mask)

    def initial_state(self, batch_size: int) -> Any:
        return self.seq.initial_state(batch_size)

    def step(self, obs_t: torch.Tensor, prev_act_t: torch.Tensor, state: Any):
        return self.seq.step(self.embed(obs_t, prev_act_t), state)
