"""The pixel tasks as the paper's CNN reads them: channels first, intensities in ``[0, 1]``.

:class:`~memrl_core.envs.visual_match.PassiveVisualMatch` and
:class:`~memrl_core.envs.key_to_door.KeyToDoor` observe an ``(H, W, C) = (5, 5, 3)`` uint8 RGB
image, the way images are stored and drawn. The CNN embedder of the paper's Tables 2 and 3
(:class:`~memrl_core.models.embedders.PixelEmbedder`: channels (8, 16), kernel 2, stride 1,
then ``Linear`` to 100) convolves ``(C, H, W)`` floats and does not scale them. This wrapper
turns each observation ``o`` into ``o.transpose(2, 0, 1) / 255`` as float32, so that the agents
and the trainer see the pixel tasks as ``Box(0, 1, (3, 5, 5), float32)`` and need no special
case. Everything else (rewards, ``info``, rendering) passes through unchanged.

Registered ids (see the end of :mod:`memrl_core.envs`): ``memrl/PassiveVisualMatch-CHW-v0``
and ``memrl/KeyToDoor-CHW-v0``, taking the same keyword arguments as the tasks themselves.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from memrl_core.envs.key_to_door import KeyToDoor
from memrl_core.envs.visual_match import PassiveVisualMatch

PIXEL_TASKS: dict[str, type[PassiveVisualMatch] | type[KeyToDoor]] = {
    "visual_match": PassiveVisualMatch,
    "key_to_door": KeyToDoor,
}


class ChannelsFirst(gym.ObservationWrapper):
    """``(H, W, C)`` uint8 images -> ``(C, H, W)`` float32 in ``[0, 1]`` (module docstring)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        if not (isinstance(space, spaces.Box) and space.dtype == np.uint8
                and len(space.shape) == 3):
            raise ValueError(f"ChannelsFirst wraps an env with (H, W, C) uint8 images, got "
                             f"observation_space={space}")
        h, w, c = space.shape
        self.observation_space = spaces.Box(0.0, 1.0, (c, h, w), np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(observation.transpose(2, 0, 1), dtype=np.float32) / 255.0


def make_channels_first(task: str, **kwargs: Any) -> ChannelsFirst:
    """``ChannelsFirst(task(**kwargs))`` for ``task`` in :data:`PIXEL_TASKS`
    (``"visual_match"`` or ``"key_to_door"``); ``kwargs`` go to the task (phase lengths, ...)."""
    if task not in PIXEL_TASKS:
        raise ValueError(f"task must be one of {tuple(PIXEL_TASKS)}, got {task!r}")
    return ChannelsFirst(PIXEL_TASKS[task](**kwargs))
