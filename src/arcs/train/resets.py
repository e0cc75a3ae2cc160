"""Critical-state resets (ours, after RICE, Cheng et al. 2024): fine-tuning episodes that start where the mask
says the victim is weakest.

Instead of the paper's R_ft, a share of the fine-tuning episodes starts from saved game states that the
mask pi_M ranks most critical (the highest probability of perturbing the victim there), while the
attacker trains on the attack reward alone and is scored, as always, from the game's normal start
states.  Unlike potential-based shaping this changes the distribution of states the attacker learns
from, so it can move what PPO converges to, not only how fast.

- :func:`collect_bank` plays the pre-trained attacker against the victim, scores every state with the
  mask, and keeps the ``size`` best-scored game snapshots (``arcs.games.snapshot``), at least
  ``min_gap`` steps apart within an episode, with the observations both players had there;
- :class:`ResetBank` is that set on disk (each snapshot a compressed pickle: a MuJoCo state is about
  100 KB so);
- :class:`~arcs.train.attacker_env.AttackerEnv` with a bank starts an episode from one of its states
  with probability ``share`` (drawn from the env's own random stream) and otherwise normally.

Games without snapshots and victims with a memory of their own (recurrent policies, whose hidden
state a game snapshot does not hold) are refused with one line.
"""

from __future__ import annotations

import heapq
import pickle
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.games.snapshot import require_snapshots

_BANKS: dict[str, ResetBank] = {}  # loaded once per process (every env of a shard shares it)


@dataclass
class ResetBank:
    """Saved game states to start episodes from: compressed ``(snapshot, victim_obs, attacker_obs)`` each."""

    states: list[bytes]
    scores: list[float]  # the mask's probability of perturbing the victim at each state
    meta: dict[str, Any] = field(default_factory=dict)

    def draw(self, rng: np.random.Generator) -> tuple[Any, np.ndarray, np.ndarray]:
        """One state, uniformly (its snapshot and the two observations there)."""
        return pickle.loads(zlib.decompress(self.states[int(rng.integers(len(self.states)))]))  # noqa: S301

    def save(self, path: Path) -> None:
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as f:
            pickle.dump({"states": self.states, "scores": self.scores, "meta": self.meta}, f)
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> ResetBank:
        key = str(Path(path).resolve())
        if key not in _BANKS:
            with open(key, "rb") as f:
                d = pickle.load(f)  # noqa: S301 - written by collect_bank in this run's folder
            if not d["states"]:
                raise ArcsError(f"the critical-state bank {path} holds no state")
            _BANKS[key] = cls(d["states"], d["scores"], d.get("meta", {}))
        return _BANKS[key]


def _stateful(victim: Any) -> bool:
    policy = getattr(victim, "policy", None)
    return bool(getattr(policy, "recurrent", False) or getattr(victim, "recurrent", False)
                or getattr(victim, "stateful", False))


def collect_bank(env: Any, attacker: Callable[[np.ndarray], np.ndarray],
                 prob_perturb: Callable[[np.ndarray], Any], episodes: int, size: int, seed: int,
                 min_gap: int = 5) -> ResetBank:
    """The ``size`` states the mask ranks most critical over ``episodes`` episodes of ``attacker`` in ``env``
    (an :class:`~arcs.train.attacker_env.AttackerEnv`), at least ``min_gap`` steps apart within an episode."""
    require_snapshots(env.game, "critical-state resets (finetune_mode: resets)")
    if _stateful(env.victim):
        raise ArcsError(f"critical-state resets cannot restart victim {getattr(env.victim, 'name', '?')!r}: it has "
                        "a memory of its own (a recurrent policy) that a game snapshot does not hold; use "
                        "finetune_mode: rft with this victim")
    heap: list[tuple[float, int, bytes]] = []  # the best states so far, worst on top
    tick = 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        last_kept, t, done = -min_gap, 0, False
        while not done:
            score = float(np.asarray(prob_perturb(env.victim_obs)).reshape(-1)[0])
            if t - last_kept >= min_gap and (len(heap) < size or score > heap[0][0]):
                blob = zlib.compress(pickle.dumps((env.game.snapshot(), np.array(env.victim_obs), np.array(obs))), 1)
                item = (score, tick, blob)
                tick += 1
                if len(heap) < size:
                    heapq.heappush(heap, item)
                else:
                    heapq.heapreplace(heap, item)
                last_kept = t
            obs, _, done, _, _ = env.step(attacker(obs))
            t += 1
    best = sorted(heap, key=lambda x: -x[0])
    return ResetBank([b for _, _, b in best], [s for s, _, _ in best],
                     {"episodes": episodes, "size": size, "min_gap": min_gap, "seed": seed})
