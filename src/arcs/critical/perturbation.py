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
from arcs.games.masks import mask_size
from arcs.train.attacker_env import EnvSpec
from arcs.victims import load_victim
from arcs.victims.base import random_action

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
    """One episode with the victim's action replaced by a random one wherever ``rule`` says so.

    The episode depends on ``seed`` alone: the game, the victim, the rule's generator and (when it
    samples) the attacker are all seeded from it, so every condition plays the same noise.
    """
    game, victim = arena.game, arena.victim
    vobs, aobs = game.reset(seed=seed)
    victim.reset(seed=seed + 1)
    rng = np.random.default_rng(seed + 2)
    reseed = getattr(attacker, "reseed", None)
    if callable(reseed):
        reseed(seed + 4)
    n = t = 0
    seen: list[np.ndarray] = []
    while True:
        if keep_obs:
            seen.append(vobs)
        va = victim.act(vobs)
        if rule(t, vobs, rng):
            va = random_action(game.victim_action_space, rng, vobs, mask_size(game, "victim"))  # legal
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


def _top_ranked_threshold(scores: np.ndarray, n: int, episodes: int) -> float:
    """The pi_M probability that, over the unperturbed episodes' states, selects ``n`` per episode."""
    ranked = np.sort(scores)[::-1]
    return float(ranked[min(len(ranked) - 1, n * episodes - 1)])


# What the forked workers of one validation inherit: (arena, attacker, pi_M's probability).
_SHARED: dict[str, Any] = {}


def _base_chunk(seeds: list[int], scores: bool) -> tuple[list[Episode], list[Episode], list[Episode], np.ndarray]:
    """The none, critical and matched-random episodes of ``seeds``, and (``scores``) pi_M's probability of
    every state of the unperturbed episodes."""
    arena, attacker, prob = _SHARED["arena"], _SHARED["attacker"], _SHARED["prob"]
    none = [play(arena, attacker, lambda t, o, rng: False, s, keep_obs=scores) for s in seeds]
    critical = [play(arena, attacker, lambda t, o, rng: bool(rng.random() < prob(o)), s) for s in seeds]
    random = _matched_random(arena, attacker, seeds, [e.perturbed for e in critical],
                             [e.length for e in none]).episodes
    probs = np.asarray([prob(o) for e in none for o in e.victim_obs], dtype=np.float64)
    for e in none:
        e.victim_obs = []  # the scores are what the dose-response needs; no observations cross processes
    return none, critical, random, probs


def _dose_chunk(seeds: list[int], lengths: list[int], doses: list[tuple[int, float]]
                ) -> list[tuple[list[Episode], list[Episode]]]:
    """For each (n, threshold): the top-ranked critical and the matched random episodes of ``seeds``."""
    arena, attacker, prob = _SHARED["arena"], _SHARED["attacker"], _SHARED["prob"]
    out = []
    for n, tau in doses:
        crit = [play(arena, attacker, _TopRanked(prob, tau, n), s) for s in seeds]
        rand = _matched_random(arena, attacker, seeds, [e.perturbed for e in crit], lengths).episodes
        out.append((crit, rand))
    return out


def _chunks(seeds: list[int], parts: int) -> list[list[int]]:
    size = -(-len(seeds) // parts)
    return [seeds[i:i + size] for i in range(0, len(seeds), size)]


def _run_chunks(fn: Callable[..., Any], args: list[tuple[Any, ...]]) -> list[Any]:
    """``fn(*a)`` for each ``a``: in forked worker processes (they inherit ``_SHARED``) when there are
    several, else here.  Each episode depends on its seed alone, so the results are the same either way."""
    if len(args) <= 1:
        return [fn(*a) for a in args]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(len(args), mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(fn, *zip(*args, strict=True)))


def validate_perturbation(spec: EnvSpec, attacker: SingleAttacker, mask: MaskPolicy, episodes: int = 200,
             seed: int = 50_000, doses: list[int] | None = None, workers: int | None = None) -> dict[str, Any]:
    """Victim failure rate under no, random and critical perturbation, on the same episode seeds.

    ``doses`` adds the dose-response table (``None``: none).  The result holds
    each condition's rate with its interval, ``critical_beats_random``
    (non-overlapping 95% intervals, critical above), ``critical_above_random``
    (point estimates) and ``dose_response``.  The episodes are spread over
    ``workers`` forked processes (default: the usable cores); every episode is
    seeded by its own seed, so the result does not depend on how many.
    """
    from arcs.runs.progress import progress
    from arcs.train.shards import usable_cores

    seeds = [seed + k for k in range(episodes)]
    parts = max(1, min(workers or usable_cores(), episodes // 10 or 1))
    chunks = _chunks(seeds, parts)
    arena = Arena(spec)
    _SHARED.update(arena=arena, attacker=attacker, prob=mask.fast())
    try:
        with progress(2 if doses else 1, f"perturbation validation ({episodes} episodes x none, critical, random"
                      + (f", {len(doses)} doses" if doses else "") + f"; {len(chunks)} process(es))") as advance:
            base = _run_chunks(_base_chunk, [(c, bool(doses)) for c in chunks])
            advance()
            none = Condition([e for b in base for e in b[0]])
            critical = Condition([e for b in base for e in b[1]])
            random = Condition([e for b in base for e in b[2]])
            rows: list[dict[str, Any]] = []
            if doses:
                scores = np.concatenate([b[3] for b in base])
                plan = [(n, _top_ranked_threshold(scores, n, episodes)) for n in doses if n > 0]
                lengths = [e.length for e in none.episodes]
                starts = np.cumsum([0] + [len(c) for c in chunks])
                per = _run_chunks(_dose_chunk, [(c, lengths[starts[i]:starts[i + 1]], plan)
                                                for i, c in enumerate(chunks)])
                advance()
                rows = _dose_rows(doses, plan, none, per)
    finally:
        _SHARED.clear()
        arena.close()
    out: dict[str, Any] = {"none": none.as_dict(), "random": random.as_dict(), "critical": critical.as_dict()}
    out["random"]["matching"] = "per episode: the critical episode's count, uniformly among the unperturbed steps"
    crit, rand = out["critical"]["victim_failure_rate"], out["random"]["victim_failure_rate"]
    out["critical_beats_random"] = _beats(out["critical"], out["random"])
    out["critical_above_random"] = bool(crit["value"] > rand["value"])
    out["episode_seeds"] = [seeds[0], seeds[-1]]
    out["dose_response"] = rows
    return out


def _dose_rows(doses: list[int], plan: list[tuple[int, float]], none: Condition,
               per_chunk: list[list[tuple[list[Episode], list[Episode]]]]) -> list[dict[str, Any]]:
    """The dose-response table from the chunks' episodes (dose 0 is the unperturbed condition)."""
    rows: list[dict[str, Any]] = []
    at = {n: i for i, (n, _) in enumerate(plan)}
    for n in doses:
        if n == 0:
            base = none.as_dict()
            rows.append({"n": 0, "threshold": None, "critical": base, "random": base, "critical_beats_random": False})
            continue
        i = at[n]
        c = Condition([e for chunk in per_chunk for e in chunk[i][0]]).as_dict()
        r = Condition([e for chunk in per_chunk for e in chunk[i][1]]).as_dict()
        rows.append({"n": n, "threshold": plan[i][1], "critical": c, "random": r,
                     "critical_beats_random": _beats(c, r)})
    return rows
