"""Gymnasium environments of the paper, registered under the ``memrl/`` namespace."""

import gymnasium as gym

from memrl_core.envs.key_to_door import KeyToDoor
from memrl_core.envs.occlusion import ObservationOcclusion, make_occluded, occlusion_specs
from memrl_core.envs.tmaze import (
    ActiveTMaze,
    ActiveTMazeVectorEnv,
    PassiveTMaze,
    PassiveTMazeVectorEnv,
    TMaze,
    TMazeVectorEnv,
)
from memrl_core.envs.visual_match import PassiveVisualMatch

__all__ = [
    "ActiveTMaze",
    "ActiveTMazeVectorEnv",
    "KeyToDoor",
    "ObservationOcclusion",
    "PassiveTMaze",
    "PassiveTMazeVectorEnv",
    "PassiveVisualMatch",
    "TMaze",
    "TMazeVectorEnv",
    "make_occluded",
]

gym.register(
    id="memrl/PassiveTMaze-v0",
    entry_point="memrl_core.envs.tmaze:PassiveTMaze",
    vector_entry_point="memrl_core.envs.tmaze:PassiveTMazeVectorEnv",
    kwargs={"T": 10},
)
gym.register(
    id="memrl/ActiveTMaze-v0",
    entry_point="memrl_core.envs.tmaze:ActiveTMaze",
    vector_entry_point="memrl_core.envs.tmaze:ActiveTMazeVectorEnv",
    kwargs={"T": 10},
)

# --- Pixel tasks (Passive Visual Match, Key-to-Door) and -P / -V occlusion tasks ---
gym.register(
    id="memrl/PassiveVisualMatch-v0",
    entry_point="memrl_core.envs.visual_match:PassiveVisualMatch",
    kwargs={"phase2_len": 60},
)
gym.register(
    id="memrl/KeyToDoor-v0",
    entry_point="memrl_core.envs.key_to_door:KeyToDoor",
    kwargs={"phase2_len": 60},
)
for _id, _task, _part in occlusion_specs():
    gym.register(
        id=_id,
        entry_point="memrl_core.envs.occlusion:make_occluded",
        kwargs={"task": _task, "part": _part},
    )

# --- Pixel tasks channels first, in [0, 1], as the agents' CNN embedder reads them ---
gym.register(
    id="memrl/PassiveVisualMatch-CHW-v0",
    entry_point="memrl_core.envs.channels_first:make_channels_first",
    kwargs={"task": "visual_match", "phase2_len": 60},
)
gym.register(
    id="memrl/KeyToDoor-CHW-v0",
    entry_point="memrl_core.envs.channels_first:make_channels_first",
    kwargs={"task": "key_to_door", "phase2_len": 60},
)
