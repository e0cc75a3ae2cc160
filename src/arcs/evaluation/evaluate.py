"""Attack success over many episodes, with intervals, for trained and reference attackers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from arcs.evaluation.stats import Interval, wilson
from arcs.games.base import Outcome
from arcs.train.attacker_env import EnvSpec
from arcs.victims.base import sample_uniform

# A batched attacker: observations (n, d) -> actions (n, ...)
AttackerPolicy = Callable[[np.ndarray], np.ndarray]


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
    episodes run in lock-step so the policy is called on batches.
    """
    n_slots = max(1, min(parallel, episodes))
    envs = [spec.make() for _ in range(n_slots)]
    obs = [None] * n_slots
    next_ep = 0
    counts = {o: 0 for o in Outcome}
    crashes, lengths, game_rewards, reasons = 0, [], [], {}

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
        for s, a in zip(live, actions, strict=True):
            o, _, done, _, info = envs[s].step(a)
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


def zero_policy(spec: EnvSpec) -> AttackerPolicy:
    """The zero-action reference attacker."""
    space = spec.make_game().attacker_action_space
    return lambda obs: np.zeros((len(obs), *space.shape), dtype=np.float32)


def random_policy(spec: EnvSpec, seed: int = 0) -> AttackerPolicy:
    """The uniformly-random reference attacker."""
    space = spec.make_game().attacker_action_space
    rng = np.random.default_rng(seed)
    return lambda obs: np.stack([sample_uniform(space, rng) for _ in range(len(obs))])


def sb3_policy(model: Any, vecnorm: Any | None, deterministic: bool = True) -> AttackerPolicy:
    """A trained stable-baselines3 attacker (observations normalised as in training)."""

    def act(obs: np.ndarray) -> np.ndarray:
        x = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
        actions, _ = model.predict(x, deterministic=deterministic)
        return actions

    return act


def benign_policy(spec: EnvSpec) -> AttackerPolicy:
    """The benign reference of the highway games (an IDM car in the attacker's seat; see
    :mod:`arcs.games.highway.reference`): pair it with :func:`reference_spec`."""
    from arcs.games.highway.reference import benign_policy as highway_benign

    return highway_benign(spec)


REFERENCE_ATTACKERS: dict[str, Callable[[EnvSpec], AttackerPolicy]] = {
    "zero": zero_policy,
    "random": random_policy,
    "benign": benign_policy,
}


def references_for(game: Any) -> tuple[str, ...]:
    """The reference attackers a game supports: zero, random and the game's own extras."""
    return ("zero", "random", *getattr(game, "extra_references", ()))


def reference_spec(name: str, spec: EnvSpec) -> EnvSpec:
    """The env spec a reference attacker plays in (the benign car changes the game's drivers)."""
    if name == "benign":
        from arcs.games.highway.reference import benign_spec

        return benign_spec(spec)
    return spec
