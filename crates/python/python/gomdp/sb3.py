"""Stable-Baselines3 adapter: a gomdp environment batch as an SB3 ``VecEnv``.

SB3's vector envs reset an ended episode within the same step and keep its
last observation in ``infos[i]["terminal_observation"]``; this adapter runs
gomdp's Rust ``VecEnv`` in that same-step mode, so SB3 algorithms train on it
unchanged::

    from stable_baselines3 import PPO
    from gomdp.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("gomdp/GenWurtzReact-v2", n_envs=8, seed=0)
    PPO("MlpPolicy", venv).learn(10_000)

This module imports without stable-baselines3; :func:`make_sb3_vec_env`
imports it when called. Seeding is SB3's: ``seed(s)`` (or ``seed=s`` here)
gives environment ``i`` the seed ``s + i`` at the next ``reset``.
"""

from __future__ import annotations

from typing import Any, Iterable

import gymnasium
import numpy as np

from gomdp import _core
from gomdp.envs import build_space, options_json

__all__ = ["make_sb3_vec_env"]

_CLASS: type | None = None


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, min_envs_per_task: int = 1, **options: Any):
    """``n_envs`` copies of ``env_id`` as a Stable-Baselines3 ``VecEnv``, stepped in Rust.

    The registry's ``max_episode_steps`` applies (truncations are reported as
    SB3's ``TimeLimit.truncated``); ``options`` are the environment's
    constructor options.
    """
    cls = _sb3_class()
    venv = cls(env_id, n_envs, min_envs_per_task, options)
    if seed is not None:
        venv.seed(seed)
    return venv


def _sb3_class() -> type:
    global _CLASS
    if _CLASS is not None:
        return _CLASS
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError as err:  # pragma: no cover - exercised only without SB3
        raise ImportError("gomdp.sb3 needs stable-baselines3: pip install stable-baselines3") from err

    class GomdpSb3VecEnv(VecEnv):
        """A gomdp environment batch as an SB3 ``VecEnv`` (same-step autoreset, in Rust)."""

        def __init__(self, env_id: str, n_envs: int, min_envs_per_task: int, options: dict[str, Any]) -> None:
            spec = _core.spec(env_id)
            self.env_id = spec["id"]
            self.render_mode = None
            self._core = _core.RustVecEnv(self.env_id, options_json(self.env_id, options), int(n_envs), spec["max_episode_steps"], True, int(min_envs_per_task))
            observation_space = build_space(self._core.observation_space())
            action_space = build_space(self._core.action_space())
            dim = int(np.prod(observation_space.shape))
            self._obs = np.zeros((n_envs, dim), dtype=np.float32)
            self._final = np.zeros((n_envs, dim), dtype=np.float32)
            self._rewards = np.zeros(n_envs, dtype=np.float64)
            self._terminated = np.zeros(n_envs, dtype=np.bool_)
            self._truncated = np.zeros(n_envs, dtype=np.bool_)
            self._pending_seeds: list[int | None] = [None] * n_envs
            self._actions: np.ndarray | None = None
            super().__init__(n_envs, observation_space, action_space)

        def seed(self, seed: int | None = None) -> list[int | None]:
            if seed is None:
                seed = int(np.random.randint(0, 2**31 - 1))
            self._pending_seeds = [int(seed) + i for i in range(self.num_envs)]
            return list(self._pending_seeds)

        def reset(self) -> np.ndarray:
            infos = self._core.reset(self._pending_seeds, self._obs)
            self._pending_seeds = [None] * self.num_envs
            self.reset_infos = [{} for _ in range(self.num_envs)]
            for index, info in infos:
                self.reset_infos[index] = info
            return self._obs.copy()

        def step_async(self, actions: np.ndarray) -> None:
            array = np.asarray(actions)
            if isinstance(self.action_space, gymnasium.spaces.Box):
                self._actions = np.ascontiguousarray(array.reshape(self.num_envs, -1), dtype=np.float32)
            else:
                if array.dtype.kind not in "iu":
                    raise TypeError(f"actions of {self.action_space} must be integers, got dtype {array.dtype}")
                shape = (self.num_envs,) if isinstance(self.action_space, gymnasium.spaces.Discrete) else (self.num_envs, -1)
                self._actions = np.ascontiguousarray(array.reshape(shape), dtype=np.int64)

        def step_wait(self):
            if self._actions is None:
                raise RuntimeError("step_wait called without step_async")
            actions, self._actions = self._actions, None
            try:
                step_infos = dict(self._core.step(actions, self._obs, self._rewards, self._terminated, self._truncated, self._final))
            except _core.ResetNeeded as err:
                raise gymnasium.error.ResetNeeded(str(err)) from None
            dones = self._terminated | self._truncated
            infos: list[dict[str, Any]] = []
            for i in range(self.num_envs):
                info = dict(step_infos.get(i, {}))
                if dones[i]:
                    info["terminal_observation"] = self._final[i].copy()
                    info["TimeLimit.truncated"] = bool(self._truncated[i] and not self._terminated[i])
                infos.append(info)
            return self._obs.copy(), self._rewards.astype(np.float32), dones.copy(), infos

        def close(self) -> None:
            self._core = None

        def _indices(self, indices: Any) -> Iterable[int]:
            if indices is None:
                return range(self.num_envs)
            if isinstance(indices, int):
                return [indices]
            return indices

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            value = getattr(self, attr_name)
            return [value for _ in self._indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            setattr(self, attr_name, value)

        def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
            raise AttributeError(f"gomdp's SB3 VecEnv steps {self.env_id} in Rust and has no per-env method {method_name!r}")

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False for _ in self._indices(indices)]

    _CLASS = GomdpSb3VecEnv
    return _CLASS
