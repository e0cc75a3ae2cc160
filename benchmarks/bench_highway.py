"""Two-agent steps per second: the highway games' fast path against stock highway-env.

Both sides run the same scenario env (same road, cars, seeds and random
actions for both controlled cars).  *stock* steps it through highway-env's own
``env.step((a0, a1))`` with its pandas Kinematics observation of both agents;
*arcs* steps it through the game (``game.step``: the joint step, the numpy
observation and the fast road of ``arcs.games.highway.road``; resets skip the stock
observation).  Prints the median steps/s over repeats and their ratio.

    python benchmarks/bench_highway.py [--games highway-merge,...] [--steps 400] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from arcs.games import make_game
from arcs.games.highway.scenario import ACTIONS, STOCK_ACTIONS

TO_STOCK = [STOCK_ACTIONS.index(a) for a in ACTIONS]


def run_stock(game, steps: int, seed: int) -> float:
    env = game.env
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        a = rng.integers(5, size=2)
        _, _, term, trunc, _ = env.step((TO_STOCK[a[0]], TO_STOCK[a[1]]))
        if term or trunc:
            env.reset(seed=int(rng.integers(2**31)))
    return steps / (time.perf_counter() - t0)


def run_fast(game, steps: int, seed: int) -> float:
    rng = np.random.default_rng(seed)
    game.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        a = rng.integers(5, size=2)
        if game.step(a[0], a[1]).done:
            game.reset(seed=int(rng.integers(2**31)))
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", default="highway-merge,highway-exit,highway-cutin")
    ap.add_argument("--steps", type=int, default=400, help="steps per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"{'game':15s} {'stock steps/s':>14s} {'arcs steps/s':>13s} {'ratio':>6s}")
    for name in args.games.split(","):
        stock_game = make_game(name, fast_road=False)  # highway-env's own road network
        game = make_game(name)
        stock, fast = [], []
        for r in range(args.repeats):  # interleaved so both see the same machine load
            stock.append(run_stock(stock_game, args.steps, r))
            fast.append(run_fast(game, args.steps, r))
        s, f = statistics.median(stock), statistics.median(fast)
        print(f"{name:15s} {s:14.0f} {f:13.0f} {f / s:6.2f}x", flush=True)
        game.close()
        stock_game.close()


if __name__ == "__main__":
    main()
