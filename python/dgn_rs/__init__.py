"""dgn-rs from Python: robosuite 1.4.1's Lift, PickPlaceCan, NutAssemblySquare and ToolHang,
re-implemented in Rust over MuJoCo, as gymnasium environments; the scripted-expert demo
generators; and Data-Guided Noise training with its baselines.

    import dgn_rs
    env = dgn_rs.make("Lift", seed=0)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from . import _core, demos
from ._env import FLAT_KEYS, TASKS, DgnEnv, DgnVectorEnv, _register, make, make_vec
from ._policy import Policy, PolicyState
from ._train import train

__all__ = [
    "TASKS",
    "FLAT_KEYS",
    "DgnEnv",
    "DgnVectorEnv",
    "Policy",
    "PolicyState",
    "demos",
    "make",
    "make_vec",
    "train",
]

_register()
