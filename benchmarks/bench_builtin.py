"""Speed of the built-in games: raw game, attacker env (victim + reward inside), PPO training.

Prints steps per second and the ratio attacker-env / raw game (target >= 0.5),
medians over interleaved repeats so that machine noise hits both alike.

    python benchmarks/bench_builtin.py [--steps 20000] [--repeats 5] [--ppo-steps 32768]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from arcs.config import PPOConfig
from arcs.games import make_game
from arcs.train.attacker_env import EnvSpec
from arcs.train.ppo import train


def raw_game(name: str, steps: int) -> float:
    g = make_game(name)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, 2, 2))
    g.reset(seed=0)
    t = time.perf_counter()
    for k in range(steps):
        if g.step(acts[k, 0], acts[k, 1]).done:
            g.reset()
    return steps / (time.perf_counter() - t)


def attacker_env(name: str, reward: str, steps: int) -> float:
    env = EnvSpec(name, reward=reward).make(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, 2)).astype(np.float32)
    env.reset(seed=0)
    t = time.perf_counter()
    for k in range(steps):
        if env.step(acts[k])[2]:
            env.reset()
    return steps / (time.perf_counter() - t)


def ppo_training(name: str, steps: int) -> float:
    t = time.perf_counter()
    train(EnvSpec(name, reward="guo"), PPOConfig(), steps, seed=0)
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ppo-steps", type=int, default=32_768, help="0 skips the PPO measurement")
    ap.add_argument("--games", default="sumo2d,pass2d")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for name in args.games.split(","):
        raw, sparse, guo = [], [], []
        for _ in range(args.repeats):
            raw.append(raw_game(name, args.steps))
            sparse.append(attacker_env(name, "sparse", args.steps))
            guo.append(attacker_env(name, "guo", args.steps))
        r, s, g = (statistics.median(x) for x in (raw, sparse, guo))
        print(f"{name}: raw game {r:,.0f} steps/s | attacker env (builtin victim, sparse reward) {s:,.0f} "
              f"steps/s, ratio {s / r:.2f} | with Guo reward {g:,.0f} steps/s, ratio {g / r:.2f}")
        if args.ppo_steps:
            p = ppo_training(name, args.ppo_steps)
            print(f"{name}: PPO training (paper settings, 8 envs) {p:,.0f} env steps/s, "
                  f"ratio to raw game {p / r:.2f}")


if __name__ == "__main__":
    main()
