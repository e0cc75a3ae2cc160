"""Speed of the MuJoCo games: attacker env (zoo victim + reward inside) against raw ``mj_step``.

For each game the attacker env plays episodes against its default zoo victim
(stochastic; the attacker plays a fixed random action sequence), recording each
episode's start state and controls.  Right after each episode the raw
measurement replays exactly those controls from exactly that state with bare
``mujoco.mj_step`` (5 physics steps per env step; MuJoCo is deterministic, so
the physics does the same work).  The ratio attacker-env steps/s over raw env
steps/s is the cost of everything around the physics (target >= 0.7).

Both sides are timed with this thread's CPU time (``time.thread_time``, BLAS
limited to one thread), so other processes on a shared machine do not bias the
ratio; medians over repeats.

    ARCS_ZOO_DIR=../shared/zoo python benchmarks/bench_mujoco.py [--steps 3000] [--repeats 3]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from arcs.games.mujoco.scene import FRAME_SKIP  # noqa: E402
from arcs.train.attacker_env import EnvSpec  # noqa: E402

GAMES = ("sumo-humans", "you-shall-not-pass", "kick-and-defend")
clock = time.thread_time


def measure(name: str, steps: int, seed: int) -> tuple[float, float]:
    """(attacker-env steps/s, raw mj_step env steps/s) over about ``steps`` env steps."""
    env = EnvSpec(name, victim_stochastic=True).make(seed=seed)
    m, d = env.game.model, env.game.data
    raw_m = env.game.model.__copy__()
    raw_d = mujoco.MjData(raw_m)
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-0.4, 0.4, (steps + 600, 17)).astype(np.float32)
    env_time = raw_time = 0.0
    n = k = 0
    while n < steps:
        env.reset(seed=seed + k)
        k += 1
        qpos, qvel = d.qpos.copy(), d.qvel.copy()
        raw_m.geom_size[:] = m.geom_size  # the sumo arena is resized per episode
        raw_m.geom_rbound[:] = m.geom_rbound
        ctrls = np.empty((600, m.nu))
        t = 0
        done = False
        while not done:
            c0 = clock()
            done = env.step(acts[n + t])[2]
            env_time += clock() - c0
            ctrls[t] = d.ctrl
            t += 1
        mujoco.mj_resetData(raw_m, raw_d)
        raw_d.qpos[:] = qpos
        raw_d.qvel[:] = qvel
        mujoco.mj_forward(raw_m, raw_d)
        c0 = clock()
        for c in ctrls[:t]:
            raw_d.ctrl[:] = c
            mujoco.mj_step(raw_m, raw_d, FRAME_SKIP)
        raw_time += clock() - c0
        n += t
    return n / env_time, n / raw_time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--games", default=",".join(GAMES))
    args = ap.parse_args()
    print(f"{'game':20s} {'attacker env/s':>15s} {'raw mj_step env/s':>18s} {'ratio':>7s}")
    for name in args.games.split(","):
        envs, raws, ratios = [], [], []
        for r in range(args.repeats):
            e, w = measure(name, args.steps, seed=1000 * r)
            envs.append(e)
            raws.append(w)
            ratios.append(e / w)
        print(f"{name:20s} {statistics.median(envs):15.0f} {statistics.median(raws):18.0f} "
              f"{statistics.median(ratios):7.3f}", flush=True)


if __name__ == "__main__":
    main()
