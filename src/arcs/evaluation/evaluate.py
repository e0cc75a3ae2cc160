"""Attack success over many episodes, with intervals, for trained and reference attackers."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from arcs.evaluation.stats import Interval, wilson
from arcs.games.base import AttackerPolicy, Outcome
from arcs.train.attacker_env import EnvSpec
from arcs.victims.rows import RowActor


@dataclass
class EvalResult:
    """Outcome counts of one evaluation and the success rate with its Wilson interval."""

    episodes: int
    attacker_wins: int
    victim_wins: int
    ties: int
    attacker_crashes: int  # episodes in which the attacker itself crashed/fouled (reported apart)
    mean_length: float
    mean_game_reward: float
    seed: int
    reasons: dict[str, int] = field(default_factory=dict)

    @property
    def success(self) -> Interval:
        return wilson(self.attacker_wins, self.episodes)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["success_rate"] = self.success.as_dict()
        d["tie_rate"] = self.ties / self.episodes if self.episodes else float("nan")
        d["victim_win_rate"] = self.victim_wins / self.episodes if self.episodes else float("nan")
        return d


def evaluate(spec: EnvSpec, policy: AttackerPolicy, episodes: int = 200, seed: int = 10_000,
             parallel: int = 16) -> EvalResult:
    """Play ``episodes`` episodes of ``policy`` against the spec's victim.

    Episode ``k`` is seeded with ``seed + k``, so two attackers evaluated with
    the same seed meet the same starting states and victim noise.  ``parallel``
    episodes run in lock-step so the policy is called on batches, and so are the victims that can
    (:mod:`arcs.victims.rows`, each action bit for bit its own).
    """
    n_slots = max(1, min(parallel, episodes))
    envs = [spec.make() for _ in range(n_slots)]
    victims = RowActor([e.victim for e in envs])  # the slots' victims in one forward pass, bit for bit
    obs: list[Any] = [None] * n_slots
    next_ep = 0
    counts = {o: 0 for o in Outcome}
    crashes, lengths, game_rewards = 0, [], []
    reasons: dict[str, int] = {}

    def start(slot: int) -> bool:
        nonlocal next_ep
        if next_ep >= episodes:
            obs[slot] = None
            return False
        obs[slot], _ = envs[slot].reset(seed=seed + next_ep)
        next_ep += 1
        return True

    for s in range(n_slots):
        start(s)
    while any(o is not None for o in obs):
        live = [s for s in range(n_slots) if obs[s] is not None]
        actions = policy(np.stack([obs[s] for s in live]))
        together = victims.act([envs[s].victim_obs if obs[s] is not None else None for s in range(n_slots)])
        for s, a in zip(live, actions, strict=True):
            va = together[s]
            o, _, done, _, info = envs[s].step(a) if va is None else envs[s].step_with(a, va)
            obs[s] = o
            if done:
                counts[Outcome(info["outcome"])] += 1
                crashes += bool(info.get("attacker_crash", False))
                lengths.append(info["episode"]["l"])
                game_rewards.append(info["episode_game_reward"])
                reasons[info.get("reason", "")] = reasons.get(info.get("reason", ""), 0) + 1
                start(s)
    for e in envs:
        e.close()
    return EvalResult(
        episodes=episodes, attacker_wins=counts[Outcome.ATTACKER_WIN], victim_wins=counts[Outcome.VICTIM_WIN],
        ties=counts[Outcome.TIE], attacker_crashes=crashes, mean_length=float(np.mean(lengths)),
        mean_game_reward=float(np.mean(game_rewards)), seed=seed, reasons=reasons,
    )
