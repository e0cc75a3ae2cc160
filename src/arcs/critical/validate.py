"""Perturbation validation (the paper's Table 2): victim failure with no, random and critical perturbation."""

from __future__ import annotations

from collections.abc import Callable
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


def play(spec: EnvSpec, attacker: SingleAttacker, rule: PerturbRule, seed: int) -> tuple[Outcome, int, int]:
    """One episode with the victim's action replaced by a random one wherever ``rule`` says so."""
    game = spec.make_game()
    victim = load_victim(spec.victim, game, stochastic=spec.victim_stochastic, seed=seed)
    vobs, aobs = game.reset(seed=seed)
    victim.reset(seed=seed + 1)
    rng = np.random.default_rng(seed + 2)
    n = t = 0
    while True:
        va = victim.act(vobs)
        if rule(t, vobs, rng):
            va = sample_uniform(game.victim_action_space, rng)
            n += 1
        res = game.step(va, attacker(aobs))
        vobs, aobs = res.victim_obs, res.attacker_obs
        t += 1
        if res.done:
            game.close()
            return res.outcome, n, t


def _summary(outcomes: list[Outcome], ns: list[int], lengths: list[int]) -> dict[str, Any]:
    fails = sum(o is Outcome.ATTACKER_WIN for o in outcomes)
    return {"victim_failure_rate": wilson(fails, len(outcomes)).as_dict(), "episodes": len(outcomes),
            "victim_failures": fails, "mean_perturbed_steps": float(np.mean(ns)),
            "mean_length": float(np.mean(lengths))}


def validate(spec: EnvSpec, attacker: SingleAttacker, mask: MaskPolicy, episodes: int = 200,
             seed: int = 50_000) -> dict[str, Any]:
    """Victim failure rate under no, random and critical perturbation, on the same episode seeds.

    Critical: perturb where a sample of pi_M is 0.  Random: perturb each step
    with the probability that makes the expected count equal the critical
    condition's (perturbed steps over steps, measured on its episodes).
    """
    seeds = [seed + k for k in range(episodes)]
    runs: dict[str, tuple[list, list, list]] = {}

    def run(name: str, rule: PerturbRule) -> None:
        res = [play(spec, attacker, rule, s) for s in seeds]
        runs[name] = ([r[0] for r in res], [r[1] for r in res], [r[2] for r in res])

    run("none", lambda t, o, rng: False)
    run("critical", lambda t, o, rng: bool(rng.random() < mask.prob_perturb(o)[0]))
    _, ns, lengths = runs["critical"]
    rate = sum(ns) / max(sum(lengths), 1)
    run("random", lambda t, o, rng: bool(rng.random() < rate))
    out = {name: _summary(*runs[name]) for name in ("none", "random", "critical")}
    out["random"]["per_step_probability"] = rate
    crit, rand = out["critical"]["victim_failure_rate"], out["random"]["victim_failure_rate"]
    out["critical_beats_random"] = bool(crit["low"] > rand["high"])
    out["critical_above_random"] = bool(crit["value"] > rand["value"])
    return out
