"""Stable-Baselines3 works unchanged on gomdp (marked ``sb3``; skipped without stable-baselines3)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gomdp
from gomdp.sb3 import make_sb3_vec_env

pytestmark = pytest.mark.sb3


def test_sb3_check_env_passes_for_every_registered_env():
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    for env_id in gomdp.env_ids():
        env_checker.check_env(gym.make(env_id).unwrapped, warn=True)


def test_the_sb3_adapter_resets_in_the_same_step_and_keeps_the_last_observation():
    pytest.importorskip("stable_baselines3")
    venv = make_sb3_vec_env("gomdp/Tiger-v0", n_envs=3, seed=4)
    single = [gym.make("gomdp/Tiger-v0") for _ in range(3)]
    obs = venv.reset()
    for i, env in enumerate(single):
        assert env.reset(seed=4 + i)[0].tobytes() == obs[i].tobytes()
    rng = np.random.default_rng(0)
    n_done = 0
    for _ in range(500):
        actions = rng.integers(0, 3, size=3)
        obs, rewards, dones, infos = venv.step(actions)
        for i, env in enumerate(single):
            o, r, term, trunc, _ = env.step(int(actions[i]))
            assert np.float32(r) == rewards[i] and dones[i] == (term or trunc)
            if term or trunc:
                n_done += 1
                assert infos[i]["terminal_observation"].tobytes() == o.tobytes()
                assert infos[i]["TimeLimit.truncated"] == (trunc and not term)
                o, _ = env.reset()
            assert o.tobytes() == obs[i].tobytes()
    assert n_done > 0


def test_a_short_sb3_ppo_training_runs():
    sb3 = pytest.importorskip("stable_baselines3")
    venv = make_sb3_vec_env("gomdp/GenWurtzReact-v2", n_envs=4, seed=0)
    model = sb3.PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=512)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 5)
