"""Observation and action embedders (Ni et al. 2023, App. D.1, Tables 2 and 3).

The sequence model reads, at step ``t``, the observation ``o_t`` and the *previous* action
``a_{t-1}`` (zero for ``t = 1``: "the first action zero-padded"). Each is embedded separately and
the two embeddings are concatenated along the last dimension:

* vector observations: ``ReLU(Linear(o_t))``, 32 (LSTM) or 64 (GPT) wide;
* actions: ``ReLU(Linear(a_{t-1}))``, 16 (LSTM) or 64 (GPT) wide, where a discrete action is fed
  as a one-hot vector and a continuous one as is;
* pixel observations: a small CNN, channels (8, 16), kernel 2, stride 1, then ``Linear`` to 100,
  and no action embedding (embedding size 0).

Contract: ``embedder(obs [B, T, *obs_shape], prev_action [B, T, A]) -> [B, T, embedder.out_dim]``.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class VectorEmbedder(nn.Module):
    """``[ReLU(W_o o_t + b_o), ReLU(W_a a_{t-1} + b_a)]`` for vector observations.

    ``act_embed = 0`` drops the action input (the embedding is then the observation's alone).
    """

    def __init__(self, obs_dim: int, action_dim: int, obs_embed: int, act_embed: int) -> None:
        super().__init__()
        for name, value in (("obs_dim", obs_dim), ("obs_embed", obs_embed)):
            if value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        if act_embed < 0 or action_dim < 1:
            raise ValueError(f"act_embed must be >= 0 and action_dim >= 1, got "
                             f"act_embed={act_embed}, action_dim={action_dim}")
        self.obs = nn.Sequential(nn.Linear(obs_dim, obs_embed), nn.ReLU())
        self.act = nn.Sequential(nn.Linear(action_dim, act_embed), nn.ReLU()) if act_embed else None
        self.out_dim = obs_embed + act_embed

    def forward(self, obs: torch.Tensor, prev_action: torch.Tensor) -> torch.Tensor:
        e = self.obs(obs)
        return e if self.act is None else torch.cat([e, self.act(prev_action)], dim=-1)


class PixelEmbedder(nn.Module):
    """The paper's pixel embedder: ``Conv(C->8, k2, s1) ReLU Conv(8->16, k2, s1) ReLU`` then
    ``ReLU(Linear(flatten -> 100))``; no action embedding (Tables 2 and 3, "Act. embedding 0").

    Images are ``[..., C, H, W]`` floats (scale them before: the embedder does not).
    """

    def __init__(
        self,
        image_shape: tuple[int, int, int],
        channels: tuple[int, ...] = (8, 16),
        kernel_size: int = 2,
        stride: int = 1,
        embed: int = 100,
    ) -> None:
        super().__init__()
        if len(image_shape) != 3 or min(image_shape) < 1:
            raise ValueError(f"image_shape must be (C, H, W), positive, got {image_shape}")
        layers: list[nn.Module] = []
        c, h, w = image_shape
        for out in channels:
            layers += [nn.Conv2d(c, out, kernel_size, stride), nn.ReLU()]
            c = out
            h, w = (h - kernel_size) // stride + 1, (w - kernel_size) // stride + 1
            if h < 1 or w < 1:
                raise ValueError(f"image_shape {image_shape} is too small for the CNN "
                                 f"(channels={channels}, kernel_size={kernel_size})")
        self.image_shape = tuple(image_shape)
        self.cnn = nn.Sequential(*layers, nn.Flatten())
        self.fc = nn.Sequential(nn.Linear(c * h * w, embed), nn.ReLU())
        self.out_dim = embed

    def forward(self, obs: torch.Tensor, prev_action: torch.Tensor | None = None) -> torch.Tensor:
        lead = obs.shape[: obs.dim() - 3]
        y = self.fc(self.cnn(obs.reshape(math.prod(lead), *self.image_shape)))
        return y.reshape(*lead, self.out_dim)
