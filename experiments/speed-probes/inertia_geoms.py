"""The legacy-inertia cylinders dropped from the compiled scenes: ``mj_step`` with and without them.

:func:`arcs.games.mujoco.scene.build_model` compiles each scene once with the cylinders that give
the agents' capsules their pre-2.1.2 masses, writes the compiled inertials as explicit values and
compiles again without them.  This probe steps both builds of each scene with the same full-range
random controls (5 substeps per env step, resets every 200 steps), checks that the trajectories
agree bit for bit, and prints wall microseconds per env step, pair by pair (docs/results.md#speed).

    python experiments/speed-probes/inertia_geoms.py [--pairs 6]
"""

import argparse
import time

import mujoco
import numpy as np

from arcs.games.mujoco.kick_and_defend import KickAndDefend
from arcs.games.mujoco.scene import build_model
from arcs.games.mujoco.sumo import SumoHumans
from arcs.games.mujoco.you_shall_not_pass import YouShallNotPass


def run(m: mujoco.MjModel, n: int, seed: int = 0) -> tuple[float, np.ndarray]:
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    mujoco.mj_forward(m, d)
    qpos = np.empty((n, m.nq))
    t = time.perf_counter()
    for k in range(n):
        d.ctrl[:] = rng.uniform(-0.4, 0.4, m.nu)
        mujoco.mj_step(m, d, 5)
        qpos[k] = d.qpos
        if k % 200 == 199:
            mujoco.mj_resetData(m, d)
            mujoco.mj_forward(m, d)
    return (time.perf_counter() - t) / n * 1e6, qpos


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--pairs", type=int, default=6)
    p.add_argument("--steps", type=int, default=800)
    args = p.parse_args()
    for game in (YouShallNotPass, KickAndDefend, SumoHumans):
        kept, frozen = (build_model(game.scene_kind, game.placements, keep_inertia_geoms=k) for k in (True, False))
        pairs = []
        for k in range(args.pairs):
            (a, qa), (b, qb) = run(kept, args.steps, k), run(frozen, args.steps, k)
            if not np.array_equal(qa, qb):
                raise SystemExit(f"{game.name}: the two builds' trajectories differ")
            pairs.append((a, b))
        ratio = float(np.median([a / b for a, b in pairs]))
        text = ", ".join(f"{a:.0f}/{b:.0f}" for a, b in pairs)
        print(f"{game.name} (ngeom {kept.ngeom} -> {frozen.ngeom}): us per env step, with/without: {text}; "
              f"median speed-up {ratio:.3f}; trajectories identical")


if __name__ == "__main__":
    main()
