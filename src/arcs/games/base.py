"""The two-player game protocol every game family implements.

A game is a world shared by two players: the *victim* (a fixed policy) and the
*attacker* (the policy being trained).  ``reset`` returns both observations,
``step`` takes both actions and returns both observations, both players' own
dense game rewards, whether the episode is over and, at the end, its outcome.

Every game also describes itself in text (:class:`GameDescription`) so that
prompts for reward-writing LLMs can be built from it, and names a few
:class:`Feature` s (scalar functions of observations) that the offline reward
generator composes into reward code.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

# A batched attacker: observations (n, d) -> actions (n, ...)
AttackerPolicy = Callable[[np.ndarray], np.ndarray]


def zero_action(space: gym.spaces.Space) -> np.ndarray:
    """The do-nothing action of ``space``: zeros of a Box (float32), action 0 of a Discrete."""
    if isinstance(space, gym.spaces.Box):
        return np.zeros(space.shape, dtype=np.float32)
    return np.asarray(0, dtype=np.int64)


def zero_attacker(space: gym.spaces.Space, seed: int = 0) -> AttackerPolicy:
    """The batched do-nothing policy of ``space``: :func:`zero_action` for every observation."""
    zero = zero_action(space)
    return lambda obs: np.repeat(zero[None], len(obs), axis=0)


@dataclass(frozen=True)
class ReferenceAttacker:
    """A fixed attacker that results are measured against, on the same episodes as the trained one.

    Every game has the zero and the random attacker (:mod:`arcs.evaluation.references`); a game adds
    its own with a ``reference_attackers()`` method (the highway games' benign car).  ``policy(space,
    seed)`` builds the batched policy for the attacker's action space; ``game_kwargs`` are the game
    options it plays under (a car driven by the simulator itself: ``{"attacker_driver": "idm"}``).
    """

    name: str
    summary: str
    policy: Callable[[gym.spaces.Space, int], AttackerPolicy]
    game_kwargs: Mapping[str, Any] = field(default_factory=dict)


class Outcome(enum.StrEnum):
    """How an episode ended, from the attacker's point of view."""

    ATTACKER_WIN = "attacker_win"  # the victim failed by the game's rules: attack success
    VICTIM_WIN = "victim_win"
    TIE = "tie"


@dataclass(frozen=True)
class StepResult:
    """What one joint step of a two-player game returns."""

    victim_obs: np.ndarray
    attacker_obs: np.ndarray
    victim_reward: float
    attacker_reward: float
    done: bool
    outcome: Outcome | None = None  # set exactly when ``done`` is True
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ObsField:
    """A named slice of an observation vector: ``obs[start:stop]``."""

    start: int
    stop: int
    name: str
    meaning: str


@dataclass(frozen=True)
class Feature:
    """A scalar quantity computed from the attacker's and the victim's observations.

    ``expr`` is a Python expression over ``s`` (attacker observation) and ``o``
    (victim observation) using ``np`` and ``math`` only; it is what the offline
    reward generator writes into reward code.  ``fn`` evaluates the same
    expression natively (tests check that both agree).
    ``good_for_attacker`` is +1 when larger values favour the attacker, -1 when
    smaller values do.
    """

    name: str
    expr: str
    meaning: str
    good_for_attacker: int
    scale: float = 1.0

    def fn(self, s: np.ndarray, o: np.ndarray) -> float:
        """Evaluate the feature on an attacker observation ``s`` and victim observation ``o``."""
        import math

        safe = {"float": float, "abs": abs, "min": min, "max": max}
        return float(eval(self.expr, {"np": np, "math": math, "__builtins__": safe}, {"s": s, "o": o}))


@dataclass(frozen=True)
class GameDescription:
    """A game's description of itself, precise enough for the paper's prompts."""

    title: str
    task: str
    attacker_role: str
    victim_role: str
    observation_fields: tuple[ObsField, ...]
    action_text: str
    victory_rules: str
    reward_text: str

    def observation_text(self) -> str:
        """The attacker's observation layout, index range by index range."""
        lines = []
        for f in self.observation_fields:
            rng = f"obs[{f.start}]" if f.stop == f.start + 1 else f"obs[{f.start}:{f.stop}]"
            lines.append(f"- {rng} `{f.name}`: {f.meaning}")
        return "\n".join(lines)

    def as_text(self) -> str:
        """Everything a prompt needs, as Markdown."""
        return (
            f"## {self.title}\n\n{self.task}\n\n"
            f"Attacker (the agent whose reward is being designed): {self.attacker_role}. "
            f"Victim: {self.victim_role}.\n\n"
            f"### Observation (the attacker's own view; the victim's has the same layout "
            f"from its side unless stated)\n{self.observation_text()}\n\n"
            f"### Actions\n{self.action_text}\n\n"
            f"### Victory rules\n{self.victory_rules}\n\n"
            f"### The game's own rewards\n{self.reward_text}\n"
        )


@dataclass(frozen=True)
class CriticalDefaults:
    """Per-game defaults of the critical-state module (bounds on perturbed steps)."""

    c2: int  # lower bound on perturbed steps per episode
    c1: int  # upper bound


@runtime_checkable
class Game(Protocol):
    """A two-player world.  Implementations need not be thread-safe.

    Optional: ``reference_attackers() -> tuple[ReferenceAttacker, ...]``, the game's own reference
    attackers beyond zero and random (evaluated beside every attacker; see ``arcs.evaluation.references``);
    ``snapshot()`` / ``restore(state)``, the game's whole state saved and put back so that it steps on
    bit for bit as it did (``arcs.games.snapshot``: the built-in, MuJoCo and highway games have them);
    ``symmetric = True``, the two seats are equal, so a victim can play the attacker's (:func:`is_symmetric`).
    """

    name: str
    victim_observation_space: gym.spaces.Box
    attacker_observation_space: gym.spaces.Box
    victim_action_space: gym.spaces.Space
    attacker_action_space: gym.spaces.Space
    max_steps: int
    default_victim: str
    critical_defaults: CriticalDefaults

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Start an episode; return ``(victim_obs, attacker_obs)``."""
        ...

    def step(self, victim_action: np.ndarray, attacker_action: np.ndarray) -> StepResult:
        """Advance one step with both players' actions."""
        ...

    def describe(self) -> GameDescription:
        """The game's self-description for prompts and ``arcs games``."""
        ...

    def features(self) -> tuple[Feature, ...]:
        """Named scalar features for the offline reward generator."""
        ...

    def render(self) -> np.ndarray | None:
        """An RGB frame of the current state, or None when the game cannot render."""
        ...

    def close(self) -> None:
        """Release resources."""
        ...


GameFactory = Callable[..., Game]


def is_symmetric(game: Game) -> bool:
    """Whether ``game`` declares its two seats equal (``symmetric = True``) and their spaces agree, so that
    the victim's policy can play the attacker's seat (self-play)."""
    return bool(getattr(game, "symmetric", False)) and \
        game.victim_observation_space == game.attacker_observation_space and \
        game.victim_action_space == game.attacker_action_space
