"""Perturbation validation (the paper's Table 2) and its dose-response curve.

Three conditions on the same episode seeds:

- **none**: the victim acts as itself;
- **critical**: its action is replaced by a uniformly random one wherever a
  sample of pi_M says 0 (the mask as trained);
- **random**: in episode ``k`` exactly as many steps as the critical condition
  perturbed in episode ``k``, chosen uniformly among the steps of that seed's
  unperturbed episode (matched per episode, not only in expectation).

The dose-response table repeats the comparison at fixed counts n = 0 .. ~3 C1:
"critical" perturbs the first n visited states whose pi_M probability is at or
above the threshold that, over the unperturbed episodes' states, selects n
states per episode on average (the states the mask ranks most critical);
"random" perturbs the same number of steps, per episode, uniformly at random.
Every rate comes with a 95% Wilson interval.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arcs.critical.mask import MaskPolicy, SingleAttacker
from arcs.evaluation.stats import wilson
from arcs.games.base import Outcome
from arcs.train.attacker_env import EnvSpec
from arcs.victims import load_victim
from arcs.victims.base import sample_uniform

# (step index, victim observation, rng) -> perturb this step?
PerturbRule = Callable[[int, np.ndarray, np.random.Generator], bool]


@dataclass
class Episode:
    outcome: Outcome
    perturbed: int
    length: int
    victim_obs: list[np.ndarray] = field(default_factory=list)  # kept only when asked


class Arena:
    """One game and one victim, reused across episodes (each episode re-seeds both)."""

    def __init__(self, spec: EnvSpec) -> None:
        self.game = spec.make_game()
        self.victim = load_victim(spec.victim, self.game, stochastic=spec.victim_stochastic, seed=0)

    def close(self) -> None:
        self.game.close()


def play(arena: Arena, attacker: SingleAttacker, rule: PerturbRule, seed: int, keep_obs: bool = False) -> Episode:
    """One episode with the victim's action replaced by a random one wherever ``rule`` says so."""
    game, victim = arena.game, arena.victim
    vobs, aobs = game.reset(seed=seed)
    victim.reset(seed=seed + 1)
    rng = np.random.default_rng(seed + 2)
    n = t = 0
    seen: list[np.ndarray] = []
    while True:
        if keep_obs:
            seen.append(vobs)
        va = victim.act(vobs)
        if rule(t, vobs, rng):
            va = sample_uniform(game.victim_action_space, rng)
            n += 1
        res = game.step(va, attacker(aobs))
        vobs, aobs = res.victim_obs, res.attacker_obs
        t += 1
        if res.done:
            assert res.outcome is not None  # set exactly when done
            return Episode(res.outcome, n, t, seen)


@dataclass
class Condition:
    """Victim failures under one perturbation condition."""

    episodes: list[Episode]

    def as_dict(self) -> dict[str, Any]:
        fails = sum(e.outcome is Outcome.ATTACKER_WIN for e in self.episodes)
        return {"victim_failure_rate": wilson(fails, len(self.episodes)).as_dict(), "episodes": len(self.episodes),
                "victim_failures": fails,
                "mean_perturbed_steps": float(np.mean([e.perturbed for e in self.episodes])),
                "mean_length": float(np.mean([e.length for e in self.episodes]))}


def _random_steps(count: int, length: int, rng: np.random.Generator) -> set[int]:
    return set(rng.choice(length, size=min(count, length), replace=False).tolist()) if count > 0 else set()


def _at_steps(steps: set[int]) -> PerturbRule:
    """The rule that perturbs exactly the steps in ``steps``."""
    return lambda t, obs, rng: t in steps


def _matched_random(arena: Arena, attacker: SingleAttacker, seeds: list[int], counts: list[int],
                    lengths: list[int]) -> Condition:
    """Episode k perturbs ``counts[k]`` steps chosen uniformly among the first ``lengths[k]``."""
    out = []
    for s, n, length in zip(seeds, counts, lengths, strict=True):
        chosen = _random_steps(n, length, np.random.default_rng(s + 3))
        out.append(play(arena, attacker, _at_steps(chosen), s))
    return Condition(out)


def _beats(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return bool(a["victim_failure_rate"]["low"] > b["victim_failure_rate"]["high"])


class _TopRanked:
    """Perturb the first ``limit`` states whose pi_M probability is at least ``threshold`` (one episode)."""

    def __init__(self, prob: Callable[[np.ndarray], float], threshold: float, limit: int) -> None:
        self.prob, self.threshold, self.limit, self.used = prob, threshold, limit, 0

    def __call__(self, t: int, obs: np.ndarray, rng: np.random.Generator) -> bool:
        if self.used >= self.limit or self.prob(obs) < self.threshold:
            return False
        self.used += 1
        return True


def default_doses(c1: int, c2: int) -> list[int]:
    """Perturbation counts from 0 to 3 C1: 0, C2/2, C2, C1, 1.5 C1, 2 C1, 3 C1."""
    return sorted({0, max(1, c2 // 2), c2, c1, int(round(1.5 * c1)), 2 * c1, 3 * c1})


def dose_response(arena: Arena, attacker: SingleAttacker, prob: Callable[[np.ndarray], float],
                  none: Condition, seeds: list[int], doses: list[int]) -> list[dict[str, Any]]:
    """Victim failure against the number of perturbed steps, top-ranked critical vs random."""
    scores = np.concatenate([[prob(o) for o in e.victim_obs] for e in none.episodes])
    ranked = np.sort(scores)[::-1]
    lengths = [e.length for e in none.episodes]
    rows: list[dict[str, Any]] = []
    for n in doses:
        if n == 0:
            base = none.as_dict()
            rows.append({"n": 0, "threshold": None, "critical": base, "random": base, "critical_beats_random": False})
            continue
        k = min(len(ranked) - 1, n * len(seeds) - 1)
        tau = float(ranked[k])

        crit = Condition([play(arena, attacker, _TopRanked(prob, tau, n), s) for s in seeds])
        rand = _matched_random(arena, attacker, seeds, [e.perturbed for e in crit.episodes], lengths)
        c, r = crit.as_dict(), rand.as_dict()
        rows.append({"n": n, "threshold": tau, "critical": c, "random": r, "critical_beats_random": _beats(c, r)})
    return rows


def validate_perturbation(spec: EnvSpec, attacker: SingleAttacker, mask: MaskPolicy, episodes: int = 200,
             seed: int = 50_000, doses: list[int] | None = None) -> dict[str, Any]:
    """Victim failure rate under no, random and critical perturbation, on the same episode seeds.

    ``doses`` adds the dose-response table (``None``: none).  The result holds
    each condition's rate with its interval, ``critical_beats_random``
    (non-overlapping 95% intervals, critical above), ``critical_above_random``
    (point estimates) and ``dose_response``.
    """
    from arcs.runs.progress import progress

    seeds = [seed + k for k in range(episodes)]
    prob = mask.fast()
    arena = Arena(spec)
    with progress(3, f"perturbation validation ({episodes} episodes x none, critical, random)") as advance:
        none = Condition([play(arena, attacker, lambda t, o, rng: False, s, keep_obs=doses is not None)
                          for s in seeds])
        advance()
        critical = Condition([play(arena, attacker, lambda t, o, rng: bool(rng.random() < prob(o)), s)
                              for s in seeds])
        advance()
        random = _matched_random(arena, attacker, seeds, [e.perturbed for e in critical.episodes],
                                 [e.length for e in none.episodes])
        advance()
    out: dict[str, Any] = {"none": none.as_dict(), "random": random.as_dict(), "critical": critical.as_dict()}
    out["random"]["matching"] = "per episode: the critical episode's count, uniformly among the unperturbed steps"
    crit, rand = out["critical"]["victim_failure_rate"], out["random"]["victim_failure_rate"]
    out["critical_beats_random"] = _beats(out["critical"], out["random"])
    out["critical_above_random"] = bool(crit["value"] > rand["value"])
    out["episode_seeds"] = [seeds[0], seeds[-1]]
    out["dose_response"] = dose_response(arena, attacker, prob, none, seeds, doses) if doses else []
    arena.close()
    return out
