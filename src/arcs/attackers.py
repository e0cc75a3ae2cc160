"""Attackers by name, wherever a command takes one (``arcs critical``, ``arcs eval``, ``arcs record``).

A spec is one of:

- ``zero`` / ``random``: the reference attackers;
- ``scripted:NAME``: a hand-written player of the game (``arcs games GAME`` lists them);
- a run folder any method writes (:func:`arcs.runs.attacker_files.run_attacker`): its final
  attacker (``cs/`` for the CS methods and ``arcs``), the attacker of one phase with ``phase``
  (``pre``, ``plain``, ``cs``), a reward-search candidate's, or an unfinished run's latest checkpoint;
- a path to an attacker ``.zip`` (its ``vecnormalize.pkl`` beside it);
- ``victim:SPEC``: a victim (any ``--victim`` spec) playing the attacker's seat of a symmetric game,
  greedy, or sampling its actions when ``deterministic`` is false (the self-play opponent).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.builtin.scripted import SCRIPTED
from arcs.games.masks import first_legal, mask_size
from arcs.runs.attacker_files import run_attacker
from arcs.victims.base import random_action

SingleAttacker = Callable[[np.ndarray], np.ndarray]  # one observation -> one action
BatchAttacker = Callable[[np.ndarray], np.ndarray]  # observations (n, d) -> actions (n, ...)


@dataclass
class Attacker:
    """A resolved attacker: what it is, and its single-observation and batched forms."""

    label: str
    single: SingleAttacker
    batch: BatchAttacker
    model_path: Path | None = None  # set for trained attackers
    norm_path: Path | None = None


def scripted_names(game: str) -> list[str]:
    return sorted(SCRIPTED.get(game, {}))


def _batched(single: SingleAttacker) -> BatchAttacker:
    return lambda obs: np.stack([single(o) for o in obs])


def _trained(model_path: Path, norm_path: Path | None, space: gym.spaces.Space, deterministic: bool,
             seed: int) -> Attacker:
    from arcs.train.policies import attacker_function, sb3_policy
    from arcs.train.ppo import load_attacker

    try:
        model, vecnorm = load_attacker(model_path, norm_path)
    except Exception as exc:  # a corrupt or foreign zip: say which file
        raise ArcsError(f"cannot load attacker {model_path}: {type(exc).__name__}: {exc}") from None
    return Attacker(str(model_path), attacker_function(model, vecnorm, space, deterministic, seed),
                    sb3_policy(model, vecnorm, deterministic), model_path, norm_path)


def resolve_attacker(spec: str | Path, game: Any, deterministic: bool = True, seed: int = 0,
                     phase: str | None = None, norm: Path | None = None) -> Attacker:
    """The attacker named by ``spec`` for ``game`` (see the module docstring for the forms).

    ``norm`` overrides the VecNormalize statistics of a trained attacker (default: beside its zip).
    """
    text = str(spec)
    space = game.attacker_action_space
    if text == "zero":
        from arcs.train.policies import attacker_function

        n = mask_size(game)
        if n:  # a board game: the lowest legal move (arcs.games.masks)
            first = lambda obs: first_legal(np.asarray(obs)[None], n)[0]  # noqa: E731
            return Attacker("zero", first, _batched(first))
        zero = attacker_function(None, None, space)
        return Attacker("zero", zero, _batched(zero))
    if text == "random":
        from arcs.train.policies import SampledAttacker

        n = mask_size(game)
        rand = SampledAttacker(lambda obs, rng: random_action(space, rng, obs, n), seed)
        return Attacker("random", rand, _batched(rand))
    if text.startswith("scripted:"):
        name = text[len("scripted:"):]
        players = SCRIPTED.get(game.name, {})
        if name not in players:
            known = ", ".join(f"scripted:{n}" for n in scripted_names(game.name)) or "none"
            raise ArcsError(f"game {game.name} has no scripted attacker {name!r}; it has: {known}")
        fn = players[name]
        return Attacker(text, lambda obs: np.asarray(fn(obs), dtype=np.float32), _batched(fn))
    if text.startswith("victim:"):
        return _victim_seat(text, game, deterministic, seed)
    path = Path(text)
    if path.is_dir():
        _, model, run_norm = run_attacker(path, phase)
        return _trained(model, norm or run_norm, space, deterministic, seed)
    if path.suffix == ".zip" and path.is_file():
        return _trained(path, norm or path.with_name("vecnormalize.pkl"), space, deterministic, seed)
    scripted = ", ".join(f"scripted:{n}" for n in scripted_names(game.name))
    raise ArcsError(f"unknown attacker {text!r}: give zero, random{', ' + scripted if scripted else ''}, "
                    "a run folder, an attacker .zip or victim:SPEC")


def _victim_seat(text: str, game: Any, deterministic: bool, seed: int) -> Attacker:
    from arcs.games.base import is_symmetric
    from arcs.victims import load_victim

    spec = text[len("victim:"):]
    if not is_symmetric(game):
        raise ArcsError(f"attacker {text!r}: game {game.name} is not symmetric (its two seats differ), so a victim "
                        "cannot play the attacker's seat")
    victim = load_victim(spec, game, stochastic=not deterministic, seed=seed)

    def act(obs: np.ndarray) -> np.ndarray:
        return np.asarray(victim.act(obs), dtype=np.float32)

    return Attacker(text, act, _batched(act))
