"""Writes reference.txt: Gymnasium's CartPole-v1 and Pendulum-v1 trajectories for tests/gymnasium.rs.

Not run by CI; the output is committed.
Regenerate with a virtual environment holding numpy and gymnasium:

    python3 -m venv /tmp/npvenv && /tmp/npvenv/bin/pip install numpy gymnasium
    /tmp/npvenv/bin/python crates/envs/classic/tests/data/make_reference.py > crates/envs/classic/tests/data/reference.txt

Every float is printed with `repr`, which round-trips exactly, so the Rust test compares bit for bit.
Line format (fields separated by single spaces, groups by ` | `):

    env ID
    reset SEED-or-none | STATE... | OBS...
    step ACTION | REWARD TERMINATED TRUNCATED | STATE... | OBS...

STATE is the environment's float64 state (`env.unwrapped.state`), OBS the float32 observation
printed as the float64 it equals; TERMINATED and TRUNCATED are 0 or 1.
"""

import math
import sys

import gymnasium as gym
import numpy as np


def fmt(values):
    return " ".join(repr(float(v)) for v in values)


def lcg_actions(seed):
    """A fixed pseudo-random stream in [0, 1), independent of numpy's, for reproducible actions."""
    state = seed
    while True:
        state = (state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        yield (state >> 11) / float(1 << 53)


def record(env_id, seed, n_steps, choose_action, out):
    """Seeded reset, then `n_steps` steps; after an episode ends, `reset()` without a seed continues."""
    env = gym.make(env_id)
    out.write(f"env {env_id}\n")
    obs, _ = env.reset(seed=seed)
    out.write(f"reset {seed} | {fmt(env.unwrapped.state)} | {fmt(obs)}\n")
    for t in range(n_steps):
        action = choose_action(obs, t)
        obs, reward, terminated, truncated, _ = env.step(action)
        shown = action if isinstance(action, int) else repr(float(action[0]))
        out.write(
            f"step {shown} | {float(reward)!r} {int(terminated)} {int(truncated)} | "
            f"{fmt(env.unwrapped.state)} | {fmt(obs)}\n"
        )
        if terminated or truncated:
            obs, _ = env.reset()
            out.write(f"reset none | {fmt(env.unwrapped.state)} | {fmt(obs)}\n")
    env.close()


def balance(obs, _t):
    """A linear controller that keeps the pole up for the whole 500 steps."""
    x, x_dot, theta, theta_dot = (float(v) for v in obs)
    return int(theta + 0.5 * theta_dot + 0.05 * x + 0.1 * x_dot > 0)


def main():
    out = sys.stdout
    out.write(f"# gymnasium {gym.__version__}, numpy {np.__version__}; written by make_reference.py\n")
    # CartPole: one balanced episode that reaches the 500-step truncation, then a restart.
    record("CartPole-v1", 0, 505, balance, out)
    # CartPole: pseudo-random pushes, so episodes terminate at the thresholds and restart unseeded.
    for seed in (42, 2024):
        stream = lcg_actions(seed)
        record("CartPole-v1", seed, 220, lambda _o, _t, s=stream: int(next(s) < 0.5), out)
    # Pendulum: a torque sweep over [-2, 2] with both bounds hit, through the 200-step truncation.
    for seed in (0, 7, 31337):
        stream = lcg_actions(seed)

        def torque(_o, t, s=stream):
            if t % 50 == 10:
                value = 2.0
            elif t % 50 == 20:
                value = -2.0
            else:
                value = 4.0 * next(s) - 2.0
            return np.array([value], dtype=np.float32)

        record("Pendulum-v1", seed, 230, torque, out)


if __name__ == "__main__":
    main()
