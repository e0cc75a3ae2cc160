"""End-to-end training speed against the raw simulator's, on all the cores training uses.

For each game, in one run:

- **training env steps/s**: ``arcs.train.ppo.train`` with the default settings
  (PPO of the paper, 8 envs, ``vec_env: auto``, so sharded over the usable cores),
  the game's Baseline1 reward, wall time of the whole call (start-up of the shard
  processes included).  The run plays a recording copy of the game
  (:mod:`physics_log`) that logs each finished episode's start state and controls;
- **raw env steps/s per core**: the simulator alone on one core doing the physics of that
  run: a sample of its episodes (``--raw-steps`` env steps, spread over the run) replayed
  with bare ``mujoco.mj_step`` for the MuJoCo games, with the game's own ``step`` for the
  built-in ones, this thread's CPU time (:func:`physics_log.replay_speed`).  For comparison
  the raw speed on random actions is printed too (``bench_mujoco.measure`` / ``bench_builtin``,
  before and after the run): the physics of small random actions is cheaper than a training
  policy's, whose actions are mostly at the bounds;
- **ratio** = training / (raw per core x cores used by training) (target >= 0.7);
- **one process**: the same training with every env in this process (``vec_env: dummy``),
  and the speed-up of the default over it;
- **side by side**: one one-process training per core at once (what ``arcs grid --workers N``
  and the reward search do), the machine's total env steps/s, and its ratio to the raw speed
  of all the cores (the raw of the default run's physics).

Medians over ``--repeats``; the machine's load average is printed with the results.

    ARCS_ZOO_DIR=../shared/zoo python benchmarks/bench_training.py [--steps 65536] [--repeats 1]
        [--games sumo2d,you-shall-not-pass,kick-and-defend,sumo-humans] [--one-run-only]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

MUJOCO = ("you-shall-not-pass", "kick-and-defend", "sumo-humans")


def random_raw_per_core(game: str, steps: int) -> float:
    """Raw simulator env steps per second on one core, on random actions."""
    if game in MUJOCO:
        from bench_mujoco import measure

        return measure(game, steps, seed=0)[1]
    from bench_builtin import raw_game

    return raw_game(game, steps)


def training(game: str, steps: int, vec_env: str = "auto", log_dir: Path | None = None) -> tuple[float, int]:
    """(training env steps per wall-second, shards used) with the default settings (``vec_env``: the
    default ``auto``, or ``dummy`` for all envs in one process); with ``log_dir``, the run's physics
    is recorded there (:mod:`physics_log`)."""
    from physics_log import recording_spec

    from arcs.config import PPOConfig
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import shard_count, train

    ppo = PPOConfig(vec_env=vec_env)
    spec = EnvSpec(game, reward="sparse") if log_dir is None else recording_spec(game, log_dir, reward="sparse")
    t = time.perf_counter()
    train(spec, ppo, steps, seed=0)
    return steps / (time.perf_counter() - t), shard_count(ppo, steps)


def _one(args: tuple[str, int, int]) -> float:
    game, steps, seed = args
    import torch

    from arcs.config import PPOConfig
    from arcs.train.attacker_env import EnvSpec
    from arcs.train.ppo import train

    torch.set_num_threads(1)
    train(EnvSpec(game, reward="sparse"), PPOConfig(vec_env="dummy"), steps, seed=seed)
    return time.time()


def side_by_side(game: str, steps: int, runs: int) -> float:
    """Env steps per wall-second of the machine with ``runs`` one-process trainings at once (a grid
    or a reward search with one job per core), start-up included."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    t = time.time()
    with ProcessPoolExecutor(runs, mp_context=mp.get_context("spawn")) as pool:
        ends = list(pool.map(_one, [(game, steps, k) for k in range(runs)]))
    return runs * steps / (max(ends) - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=65_536, help="training env steps per measurement")
    ap.add_argument("--raw-steps", type=int, default=20_000,
                    help="env steps of the run's recorded physics replayed for the raw speed (x10 for built-in "
                         "games); half as many on random actions before and after the run")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--games", default="sumo2d," + ",".join(MUJOCO))
    ap.add_argument("--one-run-only", action="store_true",
                    help="measure the raw speed and one run only (no one-process and side-by-side runs)")
    args = ap.parse_args()
    from physics_log import replay_speed

    from arcs.train.shards import usable_cores

    cores = usable_cores()
    print(f"{'game':20s} {'raw env/s/core':>14s} | {'one run env/s':>13s} {'shards':>6s} {'ratio':>6s} | "
          f"{'one process':>11s} {'speed-up':>8s} | {'side by side':>12s} {'runs':>4s} {'ratio':>6s}")
    for game in args.games.split(","):
        rows: list[tuple[float, ...]] = []
        for _ in range(args.repeats):
            n_raw = args.raw_steps if game in MUJOCO else 10 * args.raw_steps
            before = random_raw_per_core(game, n_raw // 2)
            with tempfile.TemporaryDirectory() as log_dir:
                sps, used = training(game, args.steps, log_dir=Path(log_dir))
                raw, replayed, recorded = replay_speed(game, Path(log_dir), n_raw)
            after = random_raw_per_core(game, n_raw // 2)
            print(f"  {game}: raw of the run's physics {raw:.0f} ({replayed} env steps of {recorded} episodes "
                  f"replayed); on random actions {before:.0f} before the run, {after:.0f} after "
                  f"(ratio against their mean {sps / ((before + after) / 2 * used):.3f})", flush=True)
            one, _ = (float("nan"), 0) if args.one_run_only else training(game, args.steps, "dummy")
            both = float("nan") if args.one_run_only else side_by_side(game, args.steps, cores)
            rows.append((raw, sps, used, sps / (raw * used), one, sps / one, both, both / (raw * cores)))
        m = [statistics.median(r[j] for r in rows) for j in range(8)]
        print(f"{game:20s} {m[0]:14.0f} | {m[1]:13.0f} {m[2]:6.0f} {m[3]:6.3f} | {m[4]:11.0f} {m[5]:8.2f} | "
              f"{m[6]:12.0f} {cores:4d} {m[7]:6.3f}", flush=True)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"({cores} usable cores of {os.cpu_count()}; load average {load}; {args.steps} training steps, "
          f"medians of {args.repeats})")


if __name__ == "__main__":
    main()
