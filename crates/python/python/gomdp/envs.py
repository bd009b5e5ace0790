"""Every gomdp environment as a :class:`gymnasium.Env`, stepped in Rust.

Each registered id has its own class here (``gomdp/GenWurtzReact-v2`` is
:class:`GenWurtzReactV2`), whose docstring lists its spaces, time limit and
options, so ``help(gomdp.envs.GenWurtzReactV2)`` documents the environment.
"""

from __future__ import annotations

import json
import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from gomdp import _core

__all__ = ["GomdpEnv", "ENV_CLASSES", "build_space", "class_name", "options_json"]


def build_space(data: dict[str, Any]) -> spaces.Space:
    """A :mod:`gymnasium.spaces` object from the plain data the Rust side exports."""
    kind = data["kind"]
    if kind == "discrete":
        return spaces.Discrete(int(data["n"]))
    if kind == "multi_discrete":
        return spaces.MultiDiscrete(np.asarray(data["nvec"], dtype=np.int64))
    if kind == "box":
        low = np.asarray(data["low"], dtype=np.float64).astype(np.float32)
        high = np.asarray(data["high"], dtype=np.float64).astype(np.float32)
        return spaces.Box(low=low, high=high, dtype=np.float32)
    raise ValueError(f"unknown space kind {kind!r}")


def class_name(env_id: str) -> str:
    """The Python class name of an id: ``gomdp/GenWurtzReact-v2`` -> ``GenWurtzReactV2``."""
    bare = env_id.split("/", 1)[-1]
    name, _, version = bare.rpartition("-v")
    return f"{name}V{version}".replace("-", "_")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"option value {value!r} of type {type(value).__name__} is not a number, string, bool, list or dict")


def options_json(env_id: str, options: dict[str, Any]) -> str:
    """Constructor keyword options as the JSON object the Rust registry's ``EnvOptions`` reads."""
    for key, value in options.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"option `{key}` of {env_id} must be finite, got {value}")
    try:
        return json.dumps(options, default=_json_default, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise TypeError(f"options of {env_id}: {err}") from err


def _seed_for_rust(seed: Any) -> int | None:
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an int or None, got {type(seed).__name__}")
    seed = int(seed)
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed must be in [0, 2**64), got {seed}")
    return seed


def _action_for_rust(space: spaces.Space, action: Any) -> Any:
    """Checks the type and shape of `action` and converts it to what the Rust core takes."""
    if isinstance(space, spaces.Discrete):
        if isinstance(action, np.ndarray):
            if action.shape not in ((), (1,)):
                raise ValueError(f"a {space} action must be a scalar, got an array of shape {action.shape}")
            action = action.reshape(())[()]
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
            raise TypeError(f"a {space} action must be an integer, got {type(action).__name__} {action!r}")
        value = int(action) - int(space.start)
        if not 0 <= value < int(space.n):
            raise ValueError(f"action {int(action)} is not in the action space {space}")
        return value
    array = np.asarray(action)
    if array.dtype == object or array.dtype.kind not in "iuf":
        raise TypeError(f"a {space} action must be a numeric array, got dtype {array.dtype}")
    if array.shape != space.shape:
        raise ValueError(f"a {space} action must have shape {space.shape}, got {array.shape}")
    if isinstance(space, spaces.MultiDiscrete):
        if array.dtype.kind == "f":
            raise TypeError(f"a {space} action must hold integers, got dtype {array.dtype}")
        return np.ascontiguousarray(array, dtype=np.int64)
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        bad = int(np.flatnonzero(~np.isfinite(array))[0])
        raise ValueError(f"action component {bad} is not finite ({array.flat[bad]})")
    return np.ascontiguousarray(array, dtype=np.float32)


class GomdpEnv(gymnasium.Env):
    """A gomdp environment stepped in Rust, behind Gymnasium 1.x's ``Env`` API.

    Made by ``gymnasium.make("gomdp/<Name>-v<N>", **options)``; the per-id
    subclasses in :mod:`gomdp.envs` document each environment.

    - ``reset(seed=...)`` seeds the Rust environment with the same integer the
      ``gomdp`` command line takes, so a seeded trajectory equals the CLI's bit
      for bit; ``seed=None`` continues the random stream.
    - Observations are fresh float32 arrays; rewards are floats; the info dict
      carries the Rust environment's info entries.
    - The time limit is Gymnasium's ``TimeLimit`` wrapper, added by
      ``gymnasium.make`` from the registry's ``max_episode_steps``; an
      environment built directly has none, like Gymnasium's own.
    - A wrong action type raises ``TypeError``; a wrong shape, NaN or an action
      outside the space raises ``ValueError``; stepping before ``reset`` or after
      the episode terminated raises ``gymnasium.error.ResetNeeded``.
    - No gomdp environment draws a picture yet, so ``render_modes`` is empty and
      ``render()`` returns ``None``.
    """

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": None}
    env_id: str = ""

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"{self.env_id} has no render modes, got render_mode={render_mode!r}")
        if not self.env_id:
            raise TypeError("GomdpEnv is abstract: use gymnasium.make('gomdp/<Name>-v<N>') or a class of gomdp.envs")
        self.render_mode = None
        self.options = dict(options)
        self._core = _core.RustEnv(self.env_id, options_json(self.env_id, self.options), None)
        self.observation_space = build_space(self._core.observation_space())
        self.action_space = build_space(self._core.action_space())

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        rust_seed = _seed_for_rust(seed)
        super().reset(seed=seed)
        if options:
            raise ValueError(f"{self.env_id} takes no reset options, got {sorted(options)}")
        return self._core.reset(rust_seed)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        rust_action = _action_for_rust(self.action_space, action)
        try:
            return self._core.step(rust_action)
        except _core.ResetNeeded as err:
            raise gymnasium.error.ResetNeeded(str(err)) from None

    def render(self) -> None:
        return None


def _describe_space(space: spaces.Space) -> str:
    if not isinstance(space, spaces.Box):
        return str(space)
    rows, start = [], 0
    low, high = space.low.ravel(), space.high.ravel()
    for i in range(1, len(low) + 1):
        if i == len(low) or low[i] != low[start] or high[i] != high[start]:
            index = f"{start}" if i - 1 == start else f"{start}-{i - 1}"
            rows.append(f"    {index:>9}  [{low[start]:.6g}, {high[start]:.6g}]")
            start = i
    shown = rows if len(rows) <= 40 else rows[:20] + [f"    ... ({len(rows) - 40} more ranges)"] + rows[-20:]
    return f"Box(shape={space.shape}, dtype=float32); components and bounds:\n" + "\n".join(shown)


def _docstring(env_id: str, spec: dict[str, Any], obs_space: spaces.Space | None, act_space: spaces.Space | None) -> str:
    limit = spec["max_episode_steps"]
    options = ", ".join(f"``{o}``" for o in spec["options"]) or "none"
    lines = [
        f"{env_id}: {spec['description']}.",
        "",
        f"Made with ``gymnasium.make({env_id!r}, **options)`` (after ``import gomdp``) or",
        f"``gymnasium.make('gomdp:{env_id}')``; ``gymnasium.make_vec({env_id!r}, num_envs=N)``",
        "gives gomdp's native vector env (:class:`gomdp.vector.GomdpVectorEnv`).",
        "",
        "Action space: " + (_describe_space(act_space) if act_space is not None else "(depends on the options)"),
        "",
        "Observation space: " + (_describe_space(obs_space) if obs_space is not None else "(depends on the options)"),
        "",
        "Rewards, starting state and episode end: as in the Rust environment of the same id",
        "(see the gomdp docs for this environment and ``gomdp envs list``).",
        "",
        "Episode end: the environment terminates its own episodes;"
        + (f" truncation after {limit} steps (``max_episode_steps``)." if limit is not None else " no time limit is registered."),
        "",
        f"Options (constructor keyword arguments): {options}. Shown spaces are for the defaults.",
    ]
    return "\n".join(lines) + "\n\n" + (GomdpEnv.__doc__ or "")


def _make_class(env_id: str) -> type[GomdpEnv]:
    spec = _core.spec(env_id)
    try:
        probe = _core.RustEnv(env_id, "{}", None)
        obs_space, act_space = build_space(probe.observation_space()), build_space(probe.action_space())
    except (ValueError, RuntimeError):
        obs_space = act_space = None
    cls = type(class_name(env_id), (GomdpEnv,), {"env_id": env_id, "__module__": __name__, "max_episode_steps": spec["max_episode_steps"]})
    cls.__doc__ = _docstring(env_id, spec, obs_space, act_space)
    return cls


ENV_CLASSES: dict[str, type[GomdpEnv]] = {env_id: _make_class(env_id) for env_id in _core.registry_ids()}
"""The environment class of every registered id."""

globals().update({cls.__name__: cls for cls in ENV_CLASSES.values()})
__all__ += [cls.__name__ for cls in ENV_CLASSES.values()]
