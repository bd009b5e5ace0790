"""gomdp: goal-oriented MDP environments stepped in Rust, as Gymnasium environments.

``import gomdp`` registers every environment of gomdp's Rust registry with
Gymnasium under its ``gomdp/`` id::

    import gymnasium as gym
    import gomdp

    env = gym.make("gomdp/GenWurtzReact-v2")
    obs, info = env.reset(seed=0)          # the same seed the gomdp CLI takes
    envs = gym.make_vec("gomdp/GenWurtzReact-v2", num_envs=64)   # native, stepped in Rust

``gym.make("gomdp:gomdp/GenWurtzReact-v2")`` imports gomdp itself.
Each id's class in :mod:`gomdp.envs` documents its spaces and options;
:mod:`gomdp.vector` is the native vector env and :mod:`gomdp.sb3` the
Stable-Baselines3 adapter.
"""

from __future__ import annotations

import functools

import gymnasium

from gomdp import _core
from gomdp._core import PanicError, ResetNeeded
from gomdp.envs import ENV_CLASSES, GomdpEnv
from gomdp.vector import GomdpVectorEnv

__all__ = ["ENV_CLASSES", "GomdpEnv", "GomdpVectorEnv", "PanicError", "ResetNeeded", "env_ids", "register_envs"]
__version__ = "0.1.0"


def env_ids() -> list[str]:
    """Every registered gomdp id, in the Rust registry's order."""
    return list(ENV_CLASSES)


def register_envs() -> None:
    """Registers every gomdp id with Gymnasium (done on import; calling it again is harmless)."""
    for env_id, cls in ENV_CLASSES.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=cls,
            vector_entry_point=functools.partial(GomdpVectorEnv, env_id),
            max_episode_steps=cls.max_episode_steps,
        )


register_envs()
