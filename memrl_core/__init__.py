"""memrl_core: memory and credit-assignment lengths in RL, and the agents that test them.

Importing the package registers its Gymnasium environments (``memrl/PassiveTMaze-v0``, ...).
"""

from memrl_core import envs  # noqa: F401  (registers the environments)

__version__ = "0.1.0"
