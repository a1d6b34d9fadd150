"""utree: U-Tree state abstraction for reinforcement learning.

A U-Tree learns a decision tree over an environment's observation
features; each leaf is an abstract state with its own Q-values, split only
where the data says the distinction matters (the SANDS and SMGR criteria,
unbiased sampling). It learns on any Gymnasium environment with a
``Discrete`` action space::

    import gymnasium as gym
    import utree

    env = gym.make("CartPole-v1")
    agent = utree.UTree(env.observation_space, env.action_space, bounds=utree.conversions.CARTPOLE_BOUNDS)
    agent.learn(env, 2000)
    action, _ = agent.predict(env.reset(seed=0)[0])
    agent.freeze().save("cartpole.json")   # loads in Rust and in the `utree` command

Flat SARSA (``utree.Sarsa``) is the baseline; ``utree.compare`` measures
both over seeds.
"""

from . import conversions
from ._spaces import UnsupportedSpaceError
from ._utree import SpecMismatchError, __version__
from .agent import Sarsa, UTree
from .benchmark import Comparison, compare
from .policy import Policy, load, loads

__all__ = [
    "UTree",
    "Sarsa",
    "Policy",
    "load",
    "loads",
    "compare",
    "Comparison",
    "conversions",
    "SpecMismatchError",
    "UnsupportedSpaceError",
    "__version__",
]
