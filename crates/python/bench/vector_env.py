"""Steps/s of gomdp's native vector env, Gymnasium's SyncVectorEnv and the Rust VecEnv alone.

Not a test: run it by hand after ``scripts/test-python.sh`` has built the package,

    target/python-venv/bin/python crates/python/bench/vector_env.py [--seconds 2] [--envs ID ...]

It prints one table per environment: environment steps per second (calls x N)
for N = 1, 8, 64, 256, the native env's speed-up over SyncVectorEnv, the
Python overhead over the Rust VecEnv (``native / rust - 1`` in time per step)
and the native env's time per call. The Rust column comes from the
``vec_step`` example (``cargo run --release --example vec_step``), built on
first use. Actions come from a pool of 64 seeded batches drawn before timing.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import subprocess
import time

import gymnasium as gym
import numpy as np

import gomdp
from gomdp.vector import GomdpVectorEnv

CRATE = pathlib.Path(__file__).resolve().parents[1]


def _rate(step, pool, seconds):
    calls = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        step(pool[calls % len(pool)])
        calls += 1
    return calls, elapsed


def _pool(space, seed):
    space.seed(seed)
    return [space.sample() for _ in range(64)]


def bench_python(envs, n, seconds):
    pool = _pool(envs.action_space, 0)
    envs.reset(seed=0)
    _rate(envs.step, pool, min(0.2, seconds))  # warm-up
    calls, elapsed = _rate(envs.step, pool, seconds)
    envs.close()
    return calls * n / elapsed, elapsed / calls


def bench_rust(env_id, n, seconds, min_envs_per_task):
    cmd = ["cargo", "run", "--quiet", "--release", "--manifest-path", str(CRATE / "Cargo.toml"), "--example", "vec_step", "--", env_id, str(n), str(seconds), str(min_envs_per_task)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="timing per measurement")
    parser.add_argument("--envs", nargs="+", default=["gomdp/Tiger-v0", "gomdp/GenWurtzReact-v2"], help="ids to measure")
    parser.add_argument("--sizes", nargs="+", type=int, default=[1, 8, 64, 256])
    parser.add_argument("--min-envs-per-task", type=int, default=0, help="rayon batch size; 0: N for Tiger-v0 (cheap), 1 otherwise")
    args = parser.parse_args()
    print(f"gomdp {gomdp.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}, Python {platform.python_version()}, {os.cpu_count()} CPUs ({platform.processor() or platform.machine()})")
    for env_id in args.envs:
        print(f"\n{env_id}: environment steps/s")
        print(f"{'N':>5} {'native':>12} {'sync':>12} {'rust VecEnv':>12} {'native/sync':>12} {'python cost':>12} {'us/call':>9}")
        for n in args.sizes:
            k = args.min_envs_per_task or (n if env_id.endswith("Tiger-v0") else 1)
            native, per_call = bench_python(GomdpVectorEnv(env_id, num_envs=n, min_envs_per_task=k), n, args.seconds)
            sync, _ = bench_python(gym.make_vec(env_id, num_envs=n, vectorization_mode="sync"), n, args.seconds)
            rust = bench_rust(env_id, n, args.seconds, k)
            print(f"{n:>5} {native:>12.0f} {sync:>12.0f} {rust:>12.0f} {native / sync:>11.1f}x {rust / native - 1:>11.1%} {per_call * 1e6:>9.1f}")


if __name__ == "__main__":
    main()
