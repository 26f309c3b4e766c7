"""Memory-based RL agents on a shared history encoder: DDQN, SAC-Discrete, TD3.

Each agent is one file: a config dataclass (paper's defaults, help strings), its networks,
``act(obs_t, prev_act_t, state, greedy) -> (actions, state)`` and
``update(batch: SequenceBatch) -> dict of metrics``, whose names the class declares
(``metrics``). All are built as
``Agent(observation_space, action_space, model: ModelConfig, cfg, horizon, device)``, the one a
``TrainConfig`` names by :func:`memrl_core.train.make_agent`.
"""

from memrl_core.agents.common import NonFiniteError, RLConfig, SequenceAgent
from memrl_core.agents.ddqn import DDQN, DDQNConfig, epsilon_schedule
from memrl_core.agents.sac_discrete import SACDiscrete, SACDiscreteConfig
from memrl_core.agents.td3 import TD3, TD3Config
from memrl_core.agents.td3_context import ContextTD3, ContextTD3Config

ALGOS = {
    "ddqn": (DDQN, DDQNConfig),
    "sac_discrete": (SACDiscrete, SACDiscreteConfig),
    "td3": (TD3, TD3Config),
    "td3_context": (ContextTD3, ContextTD3Config),
}

__all__ = [
    "ALGOS",
    "ContextTD3",
    "ContextTD3Config",
    "DDQN",
    "TD3",
    "DDQNConfig",
    "NonFiniteError",
    "RLConfig",
    "SACDiscrete",
    "SACDiscreteConfig",
    "SequenceAgent",
    "TD3Config",
    "epsilon_schedule",
]
