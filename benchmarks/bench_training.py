"""End-to-end training speed against the raw simulator's, on all the cores training uses.

For each game, in one run:

- **raw env steps/s per core**: the simulator alone on one core. For the MuJoCo
  games, bare ``mujoco.mj_step`` replaying the controls of attacker-env episodes
  from their start states (:func:`bench_mujoco.measure`, this thread's CPU time);
  for the built-in games, the game's own ``step`` with random actions (one
  process, wall time);
- **training env steps/s**: ``arcs.train.ppo.train`` with the default settings
  (PPO of the paper, 8 envs, ``vec_env: auto``, so sharded over the usable cores),
  the game's Baseline1 reward, wall time of the whole call (start-up of the shard
  processes included);
- **ratio** = training / (raw per core x cores used by training) (target >= 0.7).

Medians over ``--repeats``; the machine's load average is printed with the results.

    ARCS_ZOO_DIR=../shared/zoo python benchmarks/bench_training.py [--steps 65536] [--repeats 1]
        [--games sumo2d,you-shall-not-pass,kick-and-defend,sumo-humans]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

MUJOCO = ("you-shall-not-pass", "kick-and-defend", "sumo-humans")


def raw_per_core(game: str, steps: int) -> float:
    """Raw simulator env steps per second on one core."""
    if game in MUJOCO:
        from bench_mujoco import measure

        return measure(game, steps, seed=0)[1]
    from bench_builtin import raw_game

    return raw_game(game, steps)


def training(game: str, steps: int) -> tuple[float, int]:
    """(training env steps per wall-second, shards used) with the default settings."""
    from arcs.config import PPOConfig
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import shard_count, train

    ppo = PPOConfig()
    t = time.perf_counter()
    train(EnvSpec(game, reward="sparse"), ppo, steps, seed=0)
    return steps / (time.perf_counter() - t), shard_count(ppo, steps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=65_536, help="training env steps per measurement")
    ap.add_argument("--raw-steps", type=int, default=3_000, help="raw simulator env steps per measurement")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--games", default="sumo2d," + ",".join(MUJOCO))
    args = ap.parse_args()
    from arcs.train.shards import usable_cores

    cores = usable_cores()
    print(f"{'game':20s} {'raw env/s per core':>19s} {'training env/s':>15s} {'cores used':>10s} {'ratio':>7s}")
    for game in args.games.split(","):
        raws, trains, ratios = [], [], []
        used = 1
        for _ in range(args.repeats):
            raw = raw_per_core(game, args.raw_steps if game in MUJOCO else 20 * args.raw_steps)
            sps, used = training(game, args.steps)
            raws.append(raw)
            trains.append(sps)
            ratios.append(sps / (raw * used))
        print(f"{game:20s} {statistics.median(raws):19.0f} {statistics.median(trains):15.0f} {used:10d} "
              f"{statistics.median(ratios):7.3f}", flush=True)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"({cores} usable cores of {os.cpu_count()}; load average {load}; {args.steps} training steps, "
          f"medians of {args.repeats})")


if __name__ == "__main__":
    main()
