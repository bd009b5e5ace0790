"""Trains Stable-Baselines3 PPO on gomdp/GenWurtzReact-v2 and prints its returns per target beside the heuristic's.

    pip install stable-baselines3            # pulls in PyTorch
    python crates/python/examples/sb3_ppo_wurtz.py --timesteps 100000

PPO trains on gomdp's SB3 VecEnv (all environments stepped in Rust); the
evaluation plays episode k from seed k, as ``gomdp chem run --seed 0`` does,
so the heuristic column (from the ``gomdp`` binary, when one is found) is
over the same targets.
"""

from __future__ import annotations

import argparse
import collections
import pathlib
import shutil
import subprocess

import gymnasium as gym
from stable_baselines3 import PPO

import gomdp  # noqa: F401  (registers the gomdp/ ids)
from gomdp.sb3 import make_sb3_vec_env

ENV_ID = "gomdp/GenWurtzReact-v2"
REPO = pathlib.Path(__file__).resolve().parents[3]


def evaluate(model: PPO, episodes: int) -> dict[str, list[float]]:
    env = gym.make(ENV_ID)
    returns: dict[str, list[float]] = collections.defaultdict(list)
    for k in range(episodes):
        obs, info = env.reset(seed=k)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns[info["target"]].append(total)
    return returns


def heuristic(episodes: int) -> dict[str, float]:
    binary = next((p for p in [REPO / "target/release/gomdp", REPO / "target/debug/gomdp"] if p.is_file()), None) or shutil.which("gomdp")
    if binary is None:
        return {}
    out = subprocess.run([str(binary), "chem", "run", "--env", ENV_ID, "--episodes", str(episodes), "--seed", "0"], capture_output=True, text=True, check=True).stdout
    means = {}
    for line in out.splitlines()[2:]:
        cols = line.split()
        if cols[:1] == ["all"] and len(cols) == 3:
            means["all"] = float(cols[2])
        elif len(cols) >= 5:
            means[" ".join(cols[:-4])] = float(cols[-3])
    return means


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--episodes", type=int, default=200, help="evaluation episodes (seeds 0..N-1)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    venv = make_sb3_vec_env(ENV_ID, n_envs=args.n_envs, seed=args.seed)
    model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0)
    model.learn(total_timesteps=args.timesteps)
    ppo = evaluate(model, args.episodes)
    reference = heuristic(args.episodes)
    print(f"{ENV_ID}: PPO after {args.timesteps} steps ({args.n_envs} envs, seed {args.seed}) against the heuristic, seeds 0..{args.episodes - 1}")
    print(f"{'target':<26} {'episodes':>8} {'PPO mean':>12} {'heuristic':>12}")
    for target in sorted(ppo):
        h = reference.get(target)
        print(f"{target:<26} {len(ppo[target]):>8} {sum(ppo[target]) / len(ppo[target]):>12.6f} {'-' if h is None else f'{h:.6f}':>12}")
    all_returns = [r for rs in ppo.values() for r in rs]
    print(f"{'all':<26} {len(all_returns):>8} {sum(all_returns) / len(all_returns):>12.6f} {'-' if 'all' not in reference else format(reference['all'], '.6f'):>12}")


if __name__ == "__main__":
    main()
