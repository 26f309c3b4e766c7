"""TD3 with a context-``k`` policy: it acts on its last ``k`` steps, as it was trained
(Ni et al. 2023, Sec. 2 "context-based policy", Sec. 5.3 and App. D.1: context length 64 on
the PyBullet occlusion tasks).

Trained on windows ``h_{s:s+k-1}`` of ``k`` steps sampled from the episodic buffer
(``TrainConfig.context = k``), the encoder only ever reads sequences of at most ``k + 1``
inputs, starting from a zero state (LSTM) or position 0 (GPT) at the window's first step. A
policy that kept reading the whole episode when acting would meet histories it was never
trained on: for GPT, positions past ``k`` and attention over more than ``k`` keys. So
:class:`ContextTD3` acts as the paper's context-based policy
``pi(a_t | h_{t-k+1:t})``, a member of ``Pi_k``: at every step it runs the encoder over the
last ``min(t, k)`` inputs ``x_s = [o_s, a_{s-1}]`` (the first one with its real previous
action, as the sampled windows carry it) and reads the output at the last of them. This is
the reference implementation's acting rule for its Transformer (a sliding window of the last
``k`` inputs); for the LSTM it replaces the recurrent state carried from the episode's start
by the same window, so that both encoders are compared as the same kind of policy.

Learning is TD3's (:class:`~memrl_core.agents.td3.TD3`, ``L_sha-ours``), unchanged, except that
float64 observations (Gymnasium's MuJoCo tasks) are cast to float32 before the encoder, as the
trainer already does when acting; acting costs one encoder pass over ``<= k`` steps per
environment step.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import torch

from memrl_core.agents.td3 import TD3, TD3Config
from memrl_core.replay import SequenceBatch

WindowState = tuple[torch.Tensor, torch.Tensor] | None
"""The last ``<= k`` observations ``[N, L, *obs]`` and previous-action features ``[N, L, A]``
(``None`` before the first step)."""


@dataclass
class ContextTD3Config(TD3Config):
    """TD3's hyperparameters and the policy context length ``k`` (paper: 64)."""

    context: int = field(default=64, metadata={
        "help": "policy context length k: act on the last k steps (set TrainConfig.context "
                "to the same k so that training windows match)"})

    def validate(self) -> None:
        super().validate()
        if self.context < 1:
            raise ValueError(f"context must be >= 1, got {self.context}")


class ContextTD3(TD3):
    """TD3 whose ``act`` reads only the last ``cfg.context`` steps (module docstring)."""

    cfg: ContextTD3Config

    def initial_state(self, batch_size: int) -> WindowState:
        return None

    def loss(
        self, batch: SequenceBatch, with_actor: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """TD3's losses on float32 observations (the networks' dtype)."""
        if batch.obs.dtype == torch.float64:
            batch = dataclasses.replace(batch, obs=batch.obs.float())
        return super().loss(batch, with_actor)

    @torch.no_grad()
    def act(
        self, obs_t: torch.Tensor, prev_act_t: torch.Tensor, state: WindowState, greedy: bool
    ) -> tuple[torch.Tensor, WindowState]:
        """``(a_t, window)`` from ``o_t`` [N, *obs] and ``a_{t-1}`` features [N, A]."""
        obs_t, prev_act_t = obs_t.unsqueeze(1), prev_act_t.unsqueeze(1)
        if state is None:
            obs_w, prev_w = obs_t, prev_act_t
        else:
            k = self.cfg.context
            obs_w = torch.cat([state[0], obs_t], dim=1)[:, -k:]
            prev_w = torch.cat([state[1], prev_act_t], dim=1)[:, -k:]
        was_training = self.training
        self.eval()
        z_t = self.history(obs_w, prev_w)[:, -1]
        actions = self._act_from_latent(z_t, greedy)
        self.train(was_training)
        return actions, (obs_w, prev_w)

