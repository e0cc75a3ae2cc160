"""Where a sharded training run's wall time goes, against the physics it simulated.

For each game, one training with the default settings (PPO of the paper, 8 envs in one shard per
usable core, shard 0 in this process), the game's Baseline1 reward, its physics recorded
(:mod:`physics_log`).  Timers around the phases of each rollout (collecting, and
within it this process's shard at work, the replay into the rollout buffer, PPO's update) and
the whole call; then the physics of this process's own envs replayed alone on one core.  It
prints, per env step of this process's shard, what collecting cost and what the simulator alone
costs for the same steps, so

- **collection efficiency** = physics / collecting: the ratio the run would reach if the update,
  the replay and the start-up took no time (an upper bound of ``bench_training.py``'s ratio);
- the shares of the wall time of the other phases.

    ARCS_ZOO_DIR=../shared/zoo python benchmarks/bench_phases.py [--steps 65536]
        [--games sumo2d,you-shall-not-pass,kick-and-defend,sumo-humans]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

MUJOCO = ("you-shall-not-pass", "kick-and-defend", "sumo-humans")


def timed_run(game: str, steps: int, log_dir: Path) -> tuple[float, dict[str, float], int]:
    """(wall seconds, seconds per phase, env steps of this process's shard) of one training."""
    from physics_log import recording_spec

    from arcs.config import PPOConfig
    from arcs.train import collector, shards
    from arcs.train.ppo import train

    spent: dict[str, float] = defaultdict(float)
    local_steps = [0]

    def around(cls: type, name: str, phase: str) -> Any:
        orig = getattr(cls, name)

        def wrapper(*a: Any, **k: Any) -> Any:
            t = time.perf_counter()
            try:
                return orig(*a, **k)
            finally:
                spent[phase] += time.perf_counter() - t

        setattr(cls, name, wrapper)
        return orig

    def local_recv(self: Any) -> Any:  # shards._Local.recv, timed: this process's shard at work
        cmd, data = self._cmd
        t = time.perf_counter()
        try:
            return orig_local_recv(self)
        finally:
            if cmd == "collect":
                spent["collect: this shard"] += time.perf_counter() - t
                local_steps[0] += self.venv.num_envs * data[3]

    def all_shards(self: Any, cmd: str, data: Any = None) -> list[Any]:  # ShardedVecEnv._all, timed for collect
        t = time.perf_counter()
        try:
            return orig_all(self, cmd, data)
        finally:
            if cmd == "collect":
                spent["collect"] += time.perf_counter() - t

    orig_local_recv, orig_all = shards._Local.recv, shards.ShardedVecEnv._all
    saved = [(shards._Local, "recv", orig_local_recv), (shards.ShardedVecEnv, "_all", orig_all),
             (collector.SnapshotPPO, "_replay", around(collector.SnapshotPPO, "_replay", "replay")),
             (collector.SnapshotPPO, "train", around(collector.SnapshotPPO, "train", "update"))]
    shards._Local.recv = local_recv  # type: ignore[method-assign]
    shards.ShardedVecEnv._all = all_shards  # type: ignore[method-assign]
    try:
        spec = recording_spec(game, log_dir, reward="sparse")
        t = time.perf_counter()
        train(spec, PPOConfig(vec_env="shards"), steps, seed=0)
        wall = time.perf_counter() - t
    finally:
        for cls, name, orig in saved:
            setattr(cls, name, orig)
    return wall, dict(spent), local_steps[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=65_536, help="training env steps")
    ap.add_argument("--games", default="sumo2d," + ",".join(MUJOCO))
    args = ap.parse_args()
    from physics_log import replay_speed

    from arcs.train.shards import usable_cores

    print(f"{'game':20s} {'wall s':>7s} | {'collect':>7s} {'update':>7s} {'replay':>7s} {'other':>6s} (share of wall) | "
          f"{'collect us':>10s} {'physics us':>10s} {'efficiency':>10s}  (per env step of this shard)")
    for game in args.games.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            log_dir = Path(tmp)
            wall, spent, local = timed_run(game, args.steps, log_dir)
            mine = log_dir / "this-process"
            mine.mkdir()
            for f in log_dir.glob(f"physics-{os.getpid()}-*.pkl"):
                f.rename(mine / f.name)
            raw, _, _ = replay_speed(game, mine, 10**12)  # every episode of this shard's envs
        collect = spent.get("collect", 0.0)  # this shard's own work and the wait for the others
        update, replay = spent.get("update", 0.0), spent.get("replay", 0.0)
        other = wall - collect - update - replay
        per_step = 1e6 * spent.get("collect: this shard", 0.0) / max(local, 1)
        print(f"{game:20s} {wall:7.1f} | {collect / wall:7.2f} {update / wall:7.2f} {replay / wall:7.2f} "
              f"{other / wall:6.2f}                  | {per_step:10.0f} {1e6 / raw:10.0f} {1e6 / raw / per_step:10.3f}",
              flush=True)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"({usable_cores()} usable cores; load average {load}; {args.steps} training steps; 'other' is the "
          "start-up and shut-down of the shards and the run)")


if __name__ == "__main__":
    main()
