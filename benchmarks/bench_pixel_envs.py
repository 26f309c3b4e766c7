"""Steps per second of the pixel tasks and the occlusion tasks, random actions, one core.

Run: ``.venv/bin/python benchmarks/bench_pixel_envs.py [--steps N]``. Reports the bare env
(``PassiveVisualMatch(...)``) and ``gymnasium.make`` (with its checker and order wrappers).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import memrl_core.envs  # noqa: F401  (registers the ids)
from memrl_core.envs.key_to_door import KeyToDoor
from memrl_core.envs.occlusion import occlusion_specs
from memrl_core.envs.visual_match import PassiveVisualMatch


def steps_per_second(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Random-action steps per second, resetting at episode ends (resets included)."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=50_000)
    args = parser.parse_args()
    rows = [
        ("PassiveVisualMatch (bare)", PassiveVisualMatch(60)),
        ("KeyToDoor (bare)", KeyToDoor(60)),
        ("memrl/PassiveVisualMatch-v0 (make)", gym.make("memrl/PassiveVisualMatch-v0")),
        ("memrl/KeyToDoor-v0 (make)", gym.make("memrl/KeyToDoor-v0")),
    ]
    rows += [(env_id, gym.make(env_id)) for env_id, _, part in occlusion_specs() if part == "P"]
    for name, env in rows:
        rate = steps_per_second(env, args.steps)
        print(f"{name:40s} {rate:10,.0f} steps/s")
    print(f"numpy {np.__version__}, gymnasium {gym.__version__}")


if __name__ == "__main__":
    main()
