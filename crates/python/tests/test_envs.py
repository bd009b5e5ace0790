"""Every registered gomdp id as a Gymnasium environment: registration, conformance, seeding."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gomdp
from gomdp import _core

IDS = gomdp.env_ids()
CHEMGYMRL_IDS = ["GenWurtzReact-v2", "GenWurtzReact-v0", "FictReact-v2", "FictReactBandit-v0", "FictReactBandit-v1", "GenWurtzExtract-v2", "WaterOilExtract-v0", "GenWurtzDistill-v2"]


def test_every_rust_id_is_registered_with_gymnasium():
    assert IDS == _core.registry_ids()
    assert len(IDS) >= 14
    for bare in CHEMGYMRL_IDS + ["HeatEngine-v0", "NauticalNav-v1", "Tiger-v0"]:
        assert f"gomdp/{bare}" in IDS
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == _core.spec(env_id)["max_episode_steps"]
        assert spec.vector_entry_point is not None


def test_the_module_prefix_imports_gomdp_itself():
    code = "import sys, gymnasium as gym; env = gym.make('gomdp:gomdp/GenWurtzReact-v2'); obs, _ = env.reset(seed=1); print(type(env.unwrapped).__name__, obs.dtype, 'gomdp' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["GenWurtzReactV2", "float32", "True"]


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_passes(env_id):
    env = gym.make(env_id, disable_env_checker=True)
    check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_spaces_are_gymnasium_spaces_with_the_rust_bounds(env_id):
    env = gym.make(env_id).unwrapped
    data = env._core.observation_space()
    assert isinstance(env.observation_space, gym.spaces.Box)
    assert env.observation_space.dtype == np.float32
    np.testing.assert_array_equal(env.observation_space.low, np.asarray(data["low"]).astype(np.float32))
    np.testing.assert_array_equal(env.observation_space.high, np.asarray(data["high"]).astype(np.float32))
    act = env._core.action_space()
    space = env.action_space
    if act["kind"] == "discrete":
        assert isinstance(space, gym.spaces.Discrete) and space.n == act["n"]
    elif act["kind"] == "multi_discrete":
        assert isinstance(space, gym.spaces.MultiDiscrete) and list(space.nvec) == list(act["nvec"])
    else:
        assert isinstance(space, gym.spaces.Box) and space.dtype == np.float32


@pytest.mark.parametrize("env_id", IDS)
def test_observations_are_fresh_arrays_and_seeds_reproduce(env_id):
    def run(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        seen = [obs]
        trace = [obs.copy()]
        for _ in range(30):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            assert all(not np.shares_memory(obs, old) for old in seen)
            seen.append(obs)
            trace.append(np.append(obs, np.float32(reward)))
            if terminated or truncated:
                break
        return np.concatenate(trace)

    a, b = run(11), run(11)
    assert a.tobytes() == b.tobytes()


def test_docstrings_show_spaces_and_options():
    doc = gomdp.envs.GenWurtzReactV2.__doc__
    assert "gomdp/GenWurtzReact-v2" in doc and "Action space: Box" in doc and "Observation space: Box" in doc
    assert "``data``" in doc and "``target``" in doc
    assert "Tiger POMDP" in gomdp.envs.TigerV0.__doc__ and "Discrete(3)" in gomdp.envs.TigerV0.__doc__
    assert "truncation after 100 steps" in gomdp.envs.TigerV0.__doc__


def test_constructor_options_map_to_the_rust_options():
    plain = gym.make("gomdp/Tiger-v0")
    belief = gym.make("gomdp/Tiger-v0", observation="belief")
    obs_plain, _ = plain.reset(seed=0)
    obs_belief, _ = belief.reset(seed=0)
    # The belief starts uniform over the two tiger positions.
    np.testing.assert_allclose(obs_belief, [0.5, 0.5])
    # One-hot mode shows no observation before the first step.
    np.testing.assert_array_equal(obs_plain, [0.0, 0.0])
    with pytest.raises(ValueError, match="unknown option `observaton`"):
        gym.make("gomdp/Tiger-v0", observaton="belief")
    with pytest.raises(ValueError, match="`observation` must be"):
        gym.make("gomdp/Tiger-v0", observation="pictures")


def _replay(gomdp_bin, tmp_path, env_id, seed, actions):
    path = tmp_path / "actions.json"
    path.write_text(json.dumps(actions))
    out = subprocess.run([str(gomdp_bin), "chem", "replay", "--env", env_id, "--seed", str(seed), "--actions", str(path)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("seed", [0, 3, 12345])
def test_a_seeded_extraction_episode_equals_the_cli_replay(gomdp_bin, tmp_path, seed):
    env = gym.make("gomdp/GenWurtzExtract-v2")
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions, rewards = [], []
    terminated = truncated = False
    while not (terminated or truncated):
        action = int(env.action_space.sample()) if len(actions) < 30 else int(env.action_space.n) - 1
        _, reward, terminated, truncated, _ = env.step(action)
        actions.append(action)
        rewards.append(reward)
    record = _replay(gomdp_bin, tmp_path, "GenWurtzExtract-v2", seed, actions)
    assert [step["reward"] for step in record["steps"]] == rewards
    assert record["episodic_return"] == pytest.approx(sum(rewards), abs=0, rel=1e-15)


def test_a_seeded_reaction_episode_equals_the_cli_replay(gomdp_bin, tmp_path):
    env = gym.make("gomdp/GenWurtzReact-v2")
    obs, _ = env.reset(seed=7)
    env.action_space.seed(7)
    actions, total = [], 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        action = env.action_space.sample()
        _, reward, terminated, truncated, _ = env.step(action)
        actions.append([float(x) for x in action])
        total += reward
    record = _replay(gomdp_bin, tmp_path, "gomdp/GenWurtzReact-v2", 7, actions)
    assert record["episodic_return"] == total
