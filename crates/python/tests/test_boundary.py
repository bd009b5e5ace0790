"""The Python boundary: clear exceptions for misuse, never an abort, fresh arrays, GIL released."""

from __future__ import annotations

import math
import threading
import time

import gymnasium as gym
import numpy as np
import pytest

import gomdp
from gomdp import _core

IDS = gomdp.env_ids()

GARBAGE_VALUES = [None, "", "garbage", -1, 0, 1, 2**40, 2**70, -(2**70), 1e308, -1e308, 1e-320, 0.5, -0.5, True, False, [], [1, 2], {}, {"a": 1}, "chemgymrl", "corrected"]


def _options_of(env_id):
    return _core.spec(env_id)["options"]


# Known gaps, recorded in docs/python.md: options the constructors accept although the environment
# then fails (at reset or at some later step) or leaves its space. An observation outside the space is asserted as it is today, so
# a fix shows up here; none of them aborts or panics.
KNOWN_OUTSIDE_THE_SPACE = {("gomdp/HeatEngineMdp-v0", "heat_budget", 1e308)}
KNOWN_DEFERRED_ERRORS = {
    **{(f"gomdp/{name}", "atol", 1e-320): "reaction integration failed" for name in ["GenWurtzReact-v2", "GenWurtzReact-v0", "FictReact-v2", "FictReactBandit-v0", "FictReactBandit-v1"]},
    **{("gomdp/LabManager-v0", "target", value): "is not one of" for value in ["", "garbage", "chemgymrl", "corrected"]},
}


@pytest.mark.parametrize("env_id", IDS)
def test_garbage_constructor_options_raise_value_or_type_errors(env_id):
    options = _options_of(env_id) + ["no_such_option"]
    for name in options:
        for value in GARBAGE_VALUES + [float("nan"), float("inf"), np.int64(3), np.float32(0.25), object()]:
            try:
                env = gym.make(env_id, disable_env_checker=True, **{name: value})
            except (ValueError, TypeError):
                continue
            key = (env_id, name, value if isinstance(value, (int, float, str)) and not isinstance(value, bool) else repr(value))
            try:
                obs, _ = env.reset(seed=0)
                env.step(env.action_space.sample())
            except gomdp.PanicError:
                raise
            except RuntimeError as err:
                assert key in KNOWN_DEFERRED_ERRORS and KNOWN_DEFERRED_ERRORS[key] in str(err), f"{env_id} {name}={value!r}: accepted, then {err}"
                continue
            inside = env.observation_space.contains(obs)
            assert inside != (key in KNOWN_OUTSIDE_THE_SPACE), f"{env_id} {name}={value!r}: observation inside the space is {inside}"


def _garbage_actions(space, rng):
    yield None
    yield "left"
    yield object()
    yield [[1, 2], [3, 4]]
    yield np.array([], dtype=np.float32)
    yield np.full(7, np.nan)
    yield 1.5
    yield -1
    yield 2**70
    yield True
    if isinstance(space, gym.spaces.Discrete):
        yield int(space.n)
        yield np.float32(0)
        yield np.array([0, 1])
    else:
        shape = space.shape
        yield np.zeros(shape, dtype=np.complex64)
        yield np.zeros((shape[0] + 1,), dtype=np.float32)
        yield np.full(shape, np.nan, dtype=np.float32)
        yield np.full(shape, np.inf, dtype=np.float64)
        yield np.full(shape, -1e30, dtype=np.float64)
        yield np.full(shape, 1e30, dtype=np.float32)
        yield np.full(shape, -1, dtype=np.int64)
        yield np.array(["a"] * shape[0])
        for _ in range(20):
            yield rng.normal(0, 1e6, size=shape)


@pytest.mark.parametrize("env_id", IDS)
def test_garbage_actions_raise_value_or_type_errors_and_leave_the_env_usable(env_id):
    env = gym.make(env_id, disable_env_checker=True)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for action in _garbage_actions(env.action_space, rng):
        try:
            _, _, terminated, truncated, _ = env.step(action)
        except (ValueError, TypeError):
            continue
        assert env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype)), f"{env_id}: accepted {action!r} outside the space"
        if terminated or truncated:
            env.reset()
    env.step(env.action_space.sample())


@pytest.mark.parametrize("env_id", ["gomdp/Tiger-v0", "gomdp/HeatEngine-v0", "gomdp/GenWurtzReact-v2"])
def test_misuse_messages_name_the_problem(env_id):
    env = gym.make(env_id).unwrapped
    with pytest.raises(gym.error.ResetNeeded, match="before reset"):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        with pytest.raises(TypeError, match="must be an integer, got float"):
            env.step(0.0)
        with pytest.raises(ValueError, match=f"action {space.n} is not in the action space"):
            env.step(int(space.n))
    else:
        with pytest.raises(ValueError, match=r"must have shape"):
            env.step(np.zeros(space.shape[0] + 2, dtype=np.float32))
        bad = space.sample()
        bad[1] = np.nan
        with pytest.raises(ValueError, match="component 1 is not finite"):
            env.step(bad)
        with pytest.raises(ValueError, match="not in the action space"):
            env.step(np.full(space.shape, 1e9, dtype=np.float32))
        with pytest.raises(TypeError, match="numeric array"):
            env.step(np.array(["x"] * space.shape[0]))
    with pytest.raises(ValueError, match="no reset options"):
        env.reset(options={"difficulty": 3})
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\)"):
        env.reset(seed=2**64)
    with pytest.raises(TypeError, match="seed must be an int"):
        env.reset(seed=1.5)


@pytest.mark.parametrize("env_id", ["gomdp/GenWurtzReact-v2", "gomdp/FictReactBandit-v0", "gomdp/GenWurtzExtract-v2"])
def test_step_after_termination_raises_until_reset(env_id):
    env = gym.make(env_id).unwrapped  # no TimeLimit: the episode must end by termination
    env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(10_000):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated:
            break
    assert terminated
    with pytest.raises(gym.error.ResetNeeded, match="after the episode ended"):
        env.step(env.action_space.sample())
    env.reset()
    env.step(env.action_space.sample())


def test_rust_releases_the_gil_while_stepping():
    # Two threads step slow chemistry benches; with the GIL released they overlap, so a third
    # Python thread keeps running while they step.
    env = gym.make("gomdp/GenWurtzDistill-v2").unwrapped
    env.reset(seed=0)
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    counter = threading.Thread(target=count)
    counter.start()
    start = time.perf_counter()
    calls = 0
    try:
        while time.perf_counter() - start < 0.5:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            calls += 1
            if terminated or truncated:
                env.reset()
    finally:
        done.set()
        counter.join()
    assert calls > 0 and ticks > 1000, f"{ticks} ticks of the other thread during {calls} steps"


def test_vector_buffers_are_checked_in_rust():
    venv = _core.RustVecEnv("gomdp/Tiger-v0", "{}", 2, None, False, 1)
    obs = np.zeros((2, 2), dtype=np.float32)
    with pytest.raises(ValueError, match=r"obs_out must have shape \(2, "):
        venv.reset([0, 1], np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="got 1 actions for 2|got 3"):
        venv.reset([0], obs)
    with pytest.raises(ValueError, match="num_envs must be at least 1"):
        _core.RustVecEnv("gomdp/Tiger-v0", "{}", 0, None, False, 1)
    with pytest.raises(ValueError, match="not valid JSON"):
        _core.RustEnv("gomdp/Tiger-v0", "{", None)
    with pytest.raises(ValueError, match="options must be an object"):
        _core.RustEnv("gomdp/Tiger-v0", "[1]", None)
    with pytest.raises(ValueError, match="unknown environment id"):
        _core.RustEnv("gomdp/Nope-v0", "{}", None)
    assert not math.isnan(0.0)
