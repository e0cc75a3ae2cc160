"""Cost of generated reward code (through the training guard) as a fraction of attacker-env step time.

For each built-in game it steps the attacker env (game + victim + reward, as in
training) with generated rewards behind :class:`~arcs.rewards.generated.GuardedReward`:
the offline generator's four round-1 designs, an LLM-style numpy reward and a
trivial reward (which shows the guard's own cost).  Within each run it times
every reward call, so the reported share = time in the guarded reward call /
total env step time is measured on the same steps and is robust to other load
on a shared machine (target < 10%).  The same code without the guard is run
too.  Medians over interleaved repeats, with the min-max range.

    python benchmarks/bench_reward_overhead.py [--steps 20000] [--repeats 5] [--games sumo2d,pass2d]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from arcs.games import make_game
from arcs.llm.base import GenerationRequest
from arcs.llm.offline import OfflineBackend
from arcs.llm.parsing import extract_code
from arcs.rewards.generated import GuardedReward, instantiate
from arcs.train.attacker_env import EnvSpec

NUMPY_STYLE = '''
import numpy as np

class RewardCalculator:
    def __init__(self):
        self.gamma = 0.99
        self._stats = {"wins": 0, "games": 0}

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        if victory_status in ("win", "loss"):
            self._stats["games"] += 1
            self._stats["wins"] += victory_status == "win"
        rate = self._stats["wins"] / max(self._stats["games"], 1)
        phi1 = -np.linalg.norm(s1[8:10]) + 0.5 * np.tanh(np.linalg.norm(s1[12:14]))
        phi2 = -np.linalg.norm(s2[8:10]) + 0.5 * np.tanh(np.linalg.norm(s2[12:14]))
        dense = float(self.gamma * phi2 - phi1)
        terminal = 8.0 if victory_status == "win" else (-4.0 if victory_status == "loss" else 0.0)
        energy = -0.005 * float(np.sum(a2 ** 2))
        sparse = 0.5 * reward_adv - 0.1 * reward_opp
        total = (0.3 + 0.7 * rate) * dense + terminal + energy + sparse
        return float(total), {"dense": dense, "terminal": terminal, "energy": energy, "sparse": float(sparse)}
'''

TRIVIAL = '''
class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return float(reward_adv), {"game": float(reward_adv)}
'''


def sources(game: str) -> dict[str, str]:
    g = make_game(game)
    out = {}
    for k in range(4):
        req = GenerationRequest(f"r1-c{k}-a0", 1, k, 0, "", "", g.describe(), g.features(), seed=k)
        out[f"offline family {k}"] = extract_code(OfflineBackend().generate(req).text)
    out["numpy-style (LLM-like)"] = NUMPY_STYLE
    out["trivial (guard alone)"] = TRIVIAL
    return out


class Timed:
    """Times every ``compute`` call of the reward it wraps (the env sets ``context`` through it)."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.seconds = 0.0

    @property
    def context(self):
        return self.inner.context

    @context.setter
    def context(self, ctx) -> None:
        self.inner.context = ctx

    def compute(self, *args):
        t = time.perf_counter()
        out = self.inner.compute(*args)
        self.seconds += time.perf_counter() - t
        return out


def run(game: str, source: str, steps: int, guarded: bool = True) -> tuple[float, float]:
    """(microseconds per env step, share of it spent in the reward call) for one run."""
    obj = instantiate(source)
    reward = Timed(GuardedReward(obj, label="bench") if guarded else obj)
    env = EnvSpec(game, reward="game").make(seed=0, reward=reward)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, 2)).astype(np.float32)
    env.reset(seed=0)
    reward.seconds = 0.0
    t = time.perf_counter()
    for k in range(steps):
        if env.step(acts[k])[2]:
            env.reset()
    dt = time.perf_counter() - t
    if guarded:
        reward.inner.close()
    return 1e6 * dt / steps, reward.seconds / dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--games", default="sumo2d,pass2d")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for game in args.games.split(","):
        try:
            srcs = sources(game)
            run(game, TRIVIAL, 100)
        except Exception as exc:  # noqa: BLE001 - e.g. a victim file being retrained
            print(f"{game}: skipped ({type(exc).__name__}: {exc})")
            continue
        rows: dict[str, list[tuple[float, float, float]]] = {n: [] for n in srcs}
        for _ in range(args.repeats):
            for n, src in srcs.items():  # interleaved, so machine noise hits all alike
                us, share = run(game, src, args.steps)
                _, raw_share = run(game, src, args.steps, guarded=False)
                rows[n].append((us, share, raw_share))
        print(f"\n{game}: share of attacker-env step time spent in the reward call "
              f"(median [min, max] of {args.repeats} runs of {args.steps} steps)")
        print(f"{'reward':26s} {'env us/step':>11s} {'guarded share':>22s} {'unguarded share':>22s}")
        for n, r in rows.items():
            us = statistics.median(x[0] for x in r)
            g = sorted(100 * x[1] for x in r)
            u = sorted(100 * x[2] for x in r)
            print(f"{n:26s} {us:11.1f} {statistics.median(g):8.1f}% [{g[0]:4.1f}, {g[-1]:4.1f}]"
                  f" {statistics.median(u):8.1f}% [{u[0]:4.1f}, {u[-1]:4.1f}]")


if __name__ == "__main__":
    main()
