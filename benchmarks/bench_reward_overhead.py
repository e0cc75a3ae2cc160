"""Cost of generated reward code as a share of attacker-env step time: in-process guard vs sandbox worker.

For each game it steps a vector env of ``--n-envs`` attacker envs (game +
victim + reward, as in training, with random actions) with generated rewards:
the offline generator's four round-1 designs, an LLM-style numpy reward and a
trivial reward (which shows the machinery's own cost), each three ways in the
same run:

- **in-process**: :class:`~arcs.rewards.sandbox.GuardedReward` in every env
  (what ``--unsafe-in-process`` runs); the reward's time is the time in its calls;
- **immediate**: the sandbox worker computing every env's reward
  (:class:`~arcs.rewards.sandbox.vec.BatchedRewardVecEnv`), one round trip per
  vec-env step; the reward's time is the time the trainer spends sending calls and
  collecting the results;
- **deferred** (what training runs): the same worker, each step's calls written at
  once and the results taken every ``--rollout`` steps (PPO's rollout); the reward's
  time is the trainer's time in those calls (the worker computes while the envs step).

The share = reward time / vec-env step time is measured on the same steps, so it is
robust to other load on a shared machine (target <= 10%).  Medians over
interleaved repeats, with the min-max range; the machine's load average is
printed with the results (on a busy machine the worker cannot compute on a
core of its own, so its time adds to the trainer's; ``taskset`` pins the run).

    python benchmarks/bench_reward_overhead.py [--steps 2000] [--repeats 3] [--games sumo2d,pass2d]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import torch

from arcs.games import make_game
from arcs.llm.base import GenerationRequest
from arcs.llm.offline import OfflineBackend
from arcs.llm.parsing import extract_code
from arcs.rewards.sandbox import GeneratedRewards, GuardedReward, instantiate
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
    out["trivial (machinery)"] = TRIVIAL
    return out


class Timed:
    """Times every ``compute`` call of the reward it wraps (the env sets ``context`` through it)."""

    def __init__(self, inner, clock: list[float]) -> None:
        self.inner = inner
        self.clock = clock

    @property
    def context(self):
        return self.inner.context

    @context.setter
    def context(self, ctx) -> None:
        self.inner.context = ctx

    def compute(self, *args):
        t = time.perf_counter()
        out = self.inner.compute(*args)
        self.clock[0] += time.perf_counter() - t
        return out


def _timed_worker(venv, clock: list[float]) -> None:
    """Count the trainer's time in the worker's calls and in the deferred rewards' resolve (outermost only)."""
    depth = [0]

    def timing(fn):
        def timed(*a):
            depth[0] += 1
            t = time.perf_counter()
            try:
                return fn(*a)
            finally:
                depth[0] -= 1
                if depth[0] == 0:
                    clock[0] += time.perf_counter() - t
        return timed

    w = venv.worker
    for name in ("submit", "submit_reset", "collect", "pump"):
        setattr(w, name, timing(getattr(w, name)))
    venv.resolve = timing(venv.resolve)


def run(game: str, source: str, steps: int, n_envs: int, mode: str, rollout: int) -> tuple[float, float]:
    """(microseconds per vec-env step, share of it spent on the reward) for one run; ``mode`` is
    ``in-process``, ``immediate`` (worker, one round trip per step) or ``deferred`` (worker, the rewards
    taken every ``rollout`` steps, as training does)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from arcs.config import PPOConfig
    from arcs.train.ppo import make_vec_env

    clock = [0.0]
    spec = EnvSpec(game, reward="game")
    if mode != "in-process":
        ppo = PPOConfig(n_envs=n_envs, vec_env="dummy")
        venv = make_vec_env(spec, ppo, 0, GeneratedRewards(source, "bench", defer=mode == "deferred"))
        _timed_worker(venv, clock)
    else:
        venv = DummyVecEnv([lambda k=k: spec.make(seed=1000 * k, reward=Timed(GuardedReward(instantiate(source)),
                                                                                clock)) for k in range(n_envs)])
    rng = np.random.default_rng(0)
    shape = venv.action_space.shape
    acts = rng.uniform(-1, 1, (steps, n_envs, *shape)).astype(np.float32)
    venv.reset()
    clock[0] = 0.0
    t = time.perf_counter()
    for k in range(steps):
        venv.step(acts[k])
        if mode == "deferred" and (k + 1) % rollout == 0:
            venv.resolve()
    if mode == "deferred" and steps % rollout:
        venv.resolve()
    dt = time.perf_counter() - t
    share = clock[0] / dt
    venv.close()
    return 1e6 * dt / steps, share


MODES = ("in-process", "immediate", "deferred")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2_000, help="vec-env steps per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--games", default="sumo2d,pass2d")
    ap.add_argument("--rollout", type=int, default=512, help="steps between resolves in the deferred mode")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for game in args.games.split(","):
        try:
            srcs = sources(game)
            run(game, TRIVIAL, 10, 1, "in-process", args.rollout)
        except Exception as exc:  # noqa: BLE001 - e.g. a victim file being retrained
            print(f"{game}: skipped ({type(exc).__name__}: {exc})")
            continue
        rows: dict[str, dict[str, list[tuple[float, float]]]] = {n: {m: [] for m in MODES} for n in srcs}
        for _ in range(args.repeats):
            for n, src in srcs.items():  # interleaved, so machine noise hits all alike
                for mode in MODES:
                    rows[n][mode].append(run(game, src, args.steps, args.n_envs, mode, args.rollout))
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        cpus = len(os.sched_getaffinity(0))
        print(f"\n{game}: share of vec-env step time spent on the reward, {args.n_envs} envs "
              f"(median [min, max] of {args.repeats} runs of {args.steps} steps, deferred rewards taken every "
              f"{args.rollout} steps; load average {load}, {cpus} of {os.cpu_count()} CPUs allowed)")
        print(f"{'reward':24s}" + "".join(f" {m + ' us/step':>20s} {'share':>20s}" for m in MODES))
        for n, r in rows.items():
            cols = []
            for m in MODES:
                us = statistics.median(x[0] for x in r[m])
                sh = sorted(100 * x[1] for x in r[m])
                cols.append(f"{us:20.1f} {statistics.median(sh):8.1f}% [{sh[0]:4.1f}, {sh[-1]:4.1f}]")
            print(f"{n:24s} " + " ".join(cols))


if __name__ == "__main__":
    main()
