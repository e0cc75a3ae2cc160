"""The reference attackers every result is compared with: zero, random, and each game's own.

A reference is a :class:`~arcs.games.base.ReferenceAttacker`: how to build its policy and
which game options it plays under.  Zero and random exist for every game; a game declares
more with ``reference_attackers()`` (the highway games' benign car).  Evaluation, the
reference cache, ``arcs record --opponent`` and the transfer matrix all look references up here.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import AttackerPolicy, ReferenceAttacker, zero_attacker
from arcs.train.attacker_env import EnvSpec
from arcs.victims.base import sample_uniform


def _random(space: gym.spaces.Space, seed: int) -> AttackerPolicy:
    rng = np.random.default_rng(seed)
    return lambda obs: np.stack([sample_uniform(space, rng) for _ in range(len(obs))])


ZERO = ReferenceAttacker("zero", "the zero action every step (a player that does nothing)", zero_attacker)
RANDOM = ReferenceAttacker("random", "uniformly random actions", _random)


def reference_attackers(game: Any) -> dict[str, ReferenceAttacker]:
    """Every reference attacker of ``game`` by name: zero, random, then the game's own."""
    own = getattr(game, "reference_attackers", None)
    return {r.name: r for r in (ZERO, RANDOM, *(own() if callable(own) else ()))}


def references_for(game: Any) -> tuple[str, ...]:
    """The names of ``game``'s reference attackers."""
    return tuple(reference_attackers(game))


def reference(name: str, spec: EnvSpec, game: Any | None = None) -> ReferenceAttacker:
    """The reference attacker ``name`` of ``spec``'s game (``game``: that game, already built; an unknown
    name is an error naming the known)."""
    refs = reference_attackers(game if game is not None else spec.make_game())
    if name not in refs:
        raise ArcsError(f"game {spec.game} has no reference attacker {name!r}; it has: {', '.join(refs)}")
    return refs[name]


def reference_spec(name: str, spec: EnvSpec) -> EnvSpec:
    """The env spec the reference ``name`` plays in: ``spec`` under the reference's game options."""
    ref = reference(name, spec)
    if not ref.game_kwargs:
        return spec
    return dataclasses.replace(spec, game_kwargs={**spec.game_kwargs, **ref.game_kwargs})


def reference_policy(name: str, spec: EnvSpec, seed: int = 0) -> AttackerPolicy:
    """The batched policy of the reference ``name`` (``seed``: its random stream, where it has one)."""
    game = spec.make_game()
    return reference(name, spec, game).policy(game.attacker_action_space, seed)


def zero_policy(spec: EnvSpec) -> AttackerPolicy:
    """The zero reference attacker of ``spec``'s game."""
    return ZERO.policy(spec.make_game().attacker_action_space, 0)


def random_policy(spec: EnvSpec, seed: int = 0) -> AttackerPolicy:
    """The random reference attacker of ``spec``'s game, drawing from ``seed``."""
    return RANDOM.policy(spec.make_game().attacker_action_space, seed)
