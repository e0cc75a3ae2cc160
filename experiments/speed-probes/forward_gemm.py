"""The lever issue 26 names first, measured: the attacker's and the victims' forward passes as one
matrix-matrix product per layer for all of a process's envs (``X @ W``) instead of a stack of
one-row products (:mod:`arcs.rowwise`, every env's row bit for bit its own call).

Collects PPO rollouts of 4 envs in one process (the layout of a shard on 2 cores; zoo victims, the
Baseline1 reward) with :func:`arcs.train.collector.collect`, alternately with the project's row-wise
products and with the products patched to plain ``X @ W`` in the collector, the zoo victims and
the built-in MLP victims; prints CPU microseconds per env step of each, pair by pair
(docs/results.md#speed).

    ARCS_ZOO_DIR=../shared/zoo python experiments/speed-probes/forward_gemm.py [GAME ...] [--pairs 5]
"""

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from arcs.config import PPOConfig  # noqa: E402
from arcs.train import collector  # noqa: E402
from arcs.train.attacker_env import EnvSpec  # noqa: E402
from arcs.train.ppo import make_vec_env, new_model, normalise  # noqa: E402
from arcs.victims import mlp, zoo  # noqa: E402


def gemm(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    return x @ w


MODULES = (collector, zoo, mlp)


def per_step_us(venv, snap, obs0, n_steps: int, seed: int) -> float:
    rngs = [np.random.default_rng([seed, i]) for i in range(venv.num_envs)]
    t = time.process_time()
    collector.collect(venv, snap, obs0, rngs, n_steps)
    return (time.process_time() - t) / (n_steps * venv.num_envs) * 1e6


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("games", nargs="*", default=["you-shall-not-pass", "sumo-humans", "sumo2d"])
    p.add_argument("--pairs", type=int, default=5)
    p.add_argument("--steps", type=int, default=512, help="steps per env of each timed rollout")
    args = p.parse_args()
    torch.set_num_threads(1)
    rows = collector.matmul_rows
    for game in args.games:
        ppo = PPOConfig(vec_env="dummy", n_envs=4)
        venv = make_vec_env(EnvSpec(game, reward="sparse"), ppo, 0)
        vecnorm = normalise(venv, ppo)
        model = new_model(vecnorm, ppo, 0, None)
        snap = collector.PolicySnapshot.of(model.policy, vecnorm)
        obs0 = venv.reset()
        per_step_us(venv, snap, obs0, 64, 0)  # warm-up
        pairs = []
        for k in range(args.pairs):
            times = []
            for fn in (rows, gemm):
                for mod in MODULES:
                    mod.matmul_rows = fn
                times.append(per_step_us(venv, snap, obs0, args.steps, k))
            pairs.append(times)
        for mod in MODULES:
            mod.matmul_rows = rows
        ratio = float(np.median([a / b for a, b in pairs]))
        text = ", ".join(f"{a:.0f}/{b:.0f}" for a, b in pairs)
        print(f"{game}: CPU us per env step, rows/gemm: {text}; median ratio rows/gemm {ratio:.3f}")
        venv.close()


if __name__ == "__main__":
    main()
