"""gomdp's native vector env: picked by make_vec, next-step autoreset, equal to SyncVectorEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import gomdp
from gomdp.vector import GomdpVectorEnv


def test_make_vec_picks_the_native_vector_env():
    envs = gym.make_vec("gomdp/Tiger-v0", num_envs=4)
    assert isinstance(envs.unwrapped, GomdpVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.num_envs == 4
    assert envs.single_action_space == gym.spaces.Discrete(3)
    assert envs.action_space == gym.spaces.MultiDiscrete([3, 3, 3, 3])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (4, *envs.single_observation_space.shape) and obs.dtype == np.float32
    sync = gym.make_vec("gomdp/Tiger-v0", num_envs=4, vectorization_mode="sync")
    assert isinstance(sync, SyncVectorEnv)


def _assert_same_infos(native, sync, where):
    assert native.keys() == sync.keys(), f"{where}: info keys {sorted(native)} against {sorted(sync)}"
    for key, value in sync.items():
        assert native[key].dtype == value.dtype, f"{where}: info {key} dtype {native[key].dtype} against {value.dtype}"
        assert native[key].shape == value.shape and np.array_equal(native[key], value), f"{where}: info {key} differs"


def _compare_with_sync(env_id, num_envs, n_steps, seed, **options):
    native = gym.make_vec(env_id, num_envs=num_envs, **options)
    sync = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", **options)
    assert native.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs_n, info_n = native.reset(seed=seed)
    obs_s, info_s = sync.reset(seed=seed)
    assert obs_n.tobytes() == obs_s.tobytes()
    _assert_same_infos(info_n, info_s, f"{env_id} reset")
    sampler = gym.vector.utils.batch_space(native.single_action_space, num_envs)
    sampler.seed(seed)
    n_ended = 0
    for step in range(n_steps):
        actions = sampler.sample()
        obs_n, rew_n, term_n, trunc_n, info_n = native.step(actions)
        obs_s, rew_s, term_s, trunc_s, info_s = sync.step(actions)
        assert obs_n.dtype == obs_s.dtype and rew_n.dtype == rew_s.dtype
        assert obs_n.tobytes() == obs_s.tobytes(), f"{env_id}: observations differ at step {step}"
        assert rew_n.tobytes() == rew_s.tobytes(), f"{env_id}: rewards differ at step {step}"
        assert np.array_equal(term_n, term_s) and np.array_equal(trunc_n, trunc_s), f"{env_id}: flags differ at step {step}"
        _assert_same_infos(info_n, info_s, f"{env_id} step {step}")
        n_ended += int(np.sum(term_n | trunc_n))
    native.close()
    sync.close()
    return n_ended


@pytest.mark.parametrize(
    ("env_id", "num_envs", "n_steps"),
    [("gomdp/Tiger-v0", 4, 10_000), ("gomdp/HeatEngineMdp-v0", 3, 10_000), ("gomdp/NauticalNav-v1", 2, 10_000), ("gomdp/GenWurtzReact-v2", 2, 300), ("gomdp/GenWurtzExtract-v2", 2, 300)],
)
def test_native_trajectories_equal_sync_vector_env_bit_for_bit(env_id, num_envs, n_steps):
    n_ended = _compare_with_sync(env_id, num_envs, n_steps, seed=2024)
    assert n_ended > 0, f"no episode of {env_id} ended: the autoreset path was not compared"


def test_seed_lists_and_reseeding_match_sync_vector_env():
    native = gym.make_vec("gomdp/Tiger-v0", num_envs=3)
    sync = gym.make_vec("gomdp/Tiger-v0", num_envs=3, vectorization_mode="sync")
    for seed in [[5, None, 9], 17, None]:
        a, _ = native.reset(seed=seed)
        b, _ = sync.reset(seed=seed)
        assert a.tobytes() == b.tobytes()
        for _ in range(50):
            actions = np.array([0, 1, 2])
            assert native.step(actions)[1].tobytes() == sync.step(actions)[1].tobytes()


def test_options_and_time_limits_reach_every_sub_environment():
    envs = gym.make_vec("gomdp/Tiger-v0", num_envs=2, observation="belief")
    obs, _ = envs.reset(seed=0)
    np.testing.assert_allclose(obs, [[0.5, 0.5], [0.5, 0.5]])
    envs = GomdpVectorEnv("Tiger-v0", num_envs=2, max_episode_steps=3)
    envs.reset(seed=0)
    listen = np.zeros(2, dtype=np.int64)
    truncs = [envs.step(listen)[3].copy() for _ in range(3)]
    # Listening never ends a Tiger episode, so the 3-step limit truncates both at step 3.
    assert [t.tolist() for t in truncs] == [[False, False], [False, False], [True, True]]


def test_bad_batches_are_clear_errors():
    envs = GomdpVectorEnv("gomdp/GenWurtzReact-v2", num_envs=2)
    with pytest.raises(gym.error.ResetNeeded):
        envs.step(envs.action_space.sample())
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 5\)"):
        envs.step(np.zeros((3, 5), dtype=np.float32))
    bad = envs.action_space.sample()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        envs.step(bad)
    with pytest.raises(TypeError, match="numeric array"):
        envs.step(np.full((2, 5), "x"))
    tiger = GomdpVectorEnv("gomdp/Tiger-v0", num_envs=2)
    tiger.reset(seed=0)
    with pytest.raises(TypeError, match="must be integers"):
        tiger.step(np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="not in the action space"):
        tiger.step(np.array([0, 3]))
    with pytest.raises(ValueError, match="non-negative"):
        tiger.step(np.array([0, -1]))
    with pytest.raises(ValueError, match="num_envs must be a positive int"):
        GomdpVectorEnv("gomdp/Tiger-v0", num_envs=0)


def test_copy_false_returns_the_preallocated_buffers():
    envs = GomdpVectorEnv("gomdp/Tiger-v0", num_envs=2, copy=False)
    obs0, _ = envs.reset(seed=0)
    obs1 = envs.step(np.zeros(2, dtype=np.int64))[0]
    assert obs0 is obs1
    fresh = GomdpVectorEnv("gomdp/Tiger-v0", num_envs=2)
    a, _ = fresh.reset(seed=0)
    b = fresh.step(np.zeros(2, dtype=np.int64))[0]
    assert not np.shares_memory(a, b)
