"""gomdp's native :class:`gymnasium.vector.VectorEnv`: N environments stepped in Rust.

``gymnasium.make_vec("gomdp/<Name>-v<N>", num_envs=N)`` picks
:class:`GomdpVectorEnv` (it is registered as each id's ``vector_entry_point``).

Buffers (leading dimension ``num_envs``; row ``i`` is written only by
environment ``i``): ``observations`` float32 ``(num_envs, obs_dim)``,
``rewards`` float64 ``(num_envs,)``, ``terminations`` and ``truncations``
bool ``(num_envs,)``. Rust steps every environment (in parallel, on rayon's
threads, with the GIL released) and writes straight into these preallocated
numpy arrays; ``step`` returns copies of them unless ``copy=False``. Infos
are merged in Rust into Gymnasium's vector form (``info[key]`` an array over
the environments, ``info["_" + key]`` the mask of those that reported it).

Autoreset is next-step (``metadata["autoreset_mode"]``), as Gymnasium's
``SyncVectorEnv`` and RLlib assume:

=====================  ======================================================
call                   what environment ``i`` returns
=====================  ======================================================
``step(a)``, episode   its last observation, reward, ``terminated`` or
ends                   ``truncated`` set
next ``step(a)``       the reset observation, reward 0, both flags clear; the
                       action of this row is ignored
=====================  ======================================================

Seeding follows ``SyncVectorEnv``: ``reset(seed=s)`` seeds environment ``i``
with ``s + i``; a list of seeds gives each its own; ``seed=None`` continues
every stream. So trajectories equal ``SyncVectorEnv``'s over the single
environment bit for bit.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from gomdp import _core
from gomdp.envs import build_space, options_json

__all__ = ["GomdpVectorEnv", "vector_seeds"]


def vector_seeds(seed: int | Sequence[int | None] | None, num_envs: int) -> list[int | None]:
    """Per-environment seeds as ``SyncVectorEnv`` derives them: ``seed + i`` from an int."""
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        seeds = [int(seed) + i for i in range(num_envs)]
    else:
        seeds = [None if s is None else s for s in seed]
        if len(seeds) != num_envs:
            raise ValueError(f"got {len(seeds)} seeds for {num_envs} environments")
    for s in seeds:
        if s is None:
            continue
        if isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, np.integer)):
            raise TypeError(f"seeds must be ints or None, got {type(s).__name__}")
        if not 0 <= int(s) < 2**64:
            raise ValueError(f"seeds must be in [0, 2**64), got {int(s)}")
    return [None if s is None else int(s) for s in seeds]


class GomdpVectorEnv(VectorEnv):
    """``num_envs`` copies of one gomdp environment, stepped together in Rust.

    Args:
        env_id: a registered id, e.g. ``"gomdp/GenWurtzReact-v2"`` (``gomdp/`` may be left out).
        num_envs: number of sub-environments.
        max_episode_steps: truncation limit per episode; ``gymnasium.make_vec``
            passes the registry's.
        copy: return copies of the output buffers (default) or the buffers
            themselves, which the next ``step`` overwrites.
        min_envs_per_task: fewest sub-environments one Rust thread steps; set it
            to ``num_envs`` for microsecond-scale environments, where waking
            threads costs more than the step.
        **options: the environment's constructor options, as for ``gymnasium.make``.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        env_id: str,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        copy: bool = True,
        min_envs_per_task: int = 1,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"{env_id} has no render modes, got render_mode={render_mode!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if max_episode_steps is not None and (not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be a positive int or None, got {max_episode_steps!r}")
        if not isinstance(min_envs_per_task, (int, np.integer)) or min_envs_per_task < 1:
            raise ValueError(f"min_envs_per_task must be a positive int, got {min_envs_per_task!r}")
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.copy = copy
        self._core = _core.RustVecEnv(
            env_id,
            options_json(env_id, options),
            self.num_envs,
            None if max_episode_steps is None else int(max_episode_steps),
            False,
            int(min_envs_per_task),
        )
        self.env_id = self._core.id
        self.single_observation_space = build_space(self._core.observation_space())
        self.single_action_space = build_space(self._core.action_space())
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        dim = int(np.prod(self.single_observation_space.shape))
        self._observations = np.zeros((self.num_envs, dim), dtype=np.float32)
        self._rewards = np.zeros(self.num_envs, dtype=np.float64)
        self._terminations = np.zeros(self.num_envs, dtype=np.bool_)
        self._truncations = np.zeros(self.num_envs, dtype=np.bool_)
        self._was_reset = False

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if options:
            raise ValueError(f"{self.env_id} takes no reset options, got {sorted(options)}")
        seeds = vector_seeds(seed, self.num_envs)
        if seed is not None:
            self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(seeds[0])
        infos = self._core.reset(seeds, self._observations, merged=True)
        self._was_reset = True
        return self._out(self._observations), infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._was_reset:
            raise gymnasium.error.ResetNeeded("step called before reset")
        rust_actions = self._actions_for_rust(actions)
        try:
            infos = self._core.step(rust_actions, self._observations, self._rewards, self._terminations, self._truncations, None, True)
        except _core.ResetNeeded as err:
            raise gymnasium.error.ResetNeeded(str(err)) from None
        return (
            self._out(self._observations),
            self._out(self._rewards),
            self._out(self._terminations),
            self._out(self._truncations),
            infos,
        )

    def render(self) -> None:
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self._core = None

    def _out(self, array: np.ndarray) -> np.ndarray:
        return array.copy() if self.copy else array

    def _actions_for_rust(self, actions: Any) -> np.ndarray:
        space = self.single_action_space
        array = np.asarray(actions)
        if array.dtype == object or array.dtype.kind not in "iuf":
            raise TypeError(f"actions must be a numeric array, got dtype {array.dtype}")
        if isinstance(space, spaces.Box):
            want = (self.num_envs, *space.shape)
            if array.shape != want:
                raise ValueError(f"actions must have shape {want}, got {array.shape}")
            return np.ascontiguousarray(array.reshape(self.num_envs, -1), dtype=np.float32)
        if array.dtype.kind == "f":
            raise TypeError(f"actions of {space} must be integers, got dtype {array.dtype}")
        want = (self.num_envs,) if isinstance(space, spaces.Discrete) else (self.num_envs, *space.shape)
        if array.shape != want:
            raise ValueError(f"actions must have shape {want}, got {array.shape}")
        return np.ascontiguousarray(array, dtype=np.int64)
