"""The victim interface: a fixed policy the attacker can only play against and query."""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from arcs.games.base import zero_action
from arcs.games.masks import first_legal, random_legal


@runtime_checkable
class Victim(Protocol):
    """A fixed policy.

    ``act`` is what the game calls each step (it may advance internal state,
    such as an LSTM's, and draw noise for a stochastic policy).  ``query`` is the
    black-box probe that reward code and the critical-state module may use: it
    returns the action the victim would take at ``obs`` *now*, without changing
    any state or consuming any random numbers.
    """

    name: str

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode (clears recurrent state, reseeds action noise)."""
        ...

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The victim's action at ``obs`` during play."""
        ...

    def query(self, obs: np.ndarray) -> np.ndarray:
        """The victim's deterministic action at ``obs``; no side effects."""
        ...


class ZeroVictim:
    """Always the zero action (a do-nothing player); in a game with legal-move masks of ``mask`` moves
    (:mod:`arcs.games.masks`), the lowest-numbered legal move."""

    def __init__(self, action_space: gym.spaces.Space, mask: int = 0) -> None:
        self.name = "zero"
        self._zero = zero_action(action_space)
        self.mask = int(mask)

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return first_legal(np.asarray(obs)[None], self.mask)[0] if self.mask else self._zero.copy()

    def query(self, obs: np.ndarray) -> np.ndarray:
        return self.act(obs)


class RandomVictim:
    """Uniformly random actions from the action space (seeded per episode); in a game with legal-move
    masks of ``mask`` moves (:mod:`arcs.games.masks`), a uniformly random legal move."""

    def __init__(self, action_space: gym.spaces.Space, seed: int | None = None, mask: int = 0) -> None:
        self.name = "random"
        self.space = action_space
        self.mask = int(mask)
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def _draw(self, rng: np.random.Generator, obs: np.ndarray) -> np.ndarray:
        return random_legal(obs, self.mask, rng) if self.mask else sample_uniform(self.space, rng)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._draw(self.rng, obs)

    def query(self, obs: np.ndarray) -> np.ndarray:
        # A fresh generator seeded from the observation: repeatable, and the play RNG is untouched.
        return self._draw(np.random.default_rng(abs(hash(np.asarray(obs).tobytes())) % 2**32), obs)


def random_action(space: gym.spaces.Space, rng: np.random.Generator, obs: np.ndarray | None = None,
                  mask: int = 0) -> np.ndarray:
    """A uniformly random action of ``space``; where the player's observation ``obs`` ends in a legal-move
    mask of ``mask`` moves (:mod:`arcs.games.masks`), a uniformly random legal move."""
    if mask and obs is not None:
        return random_legal(obs, mask, rng)
    return sample_uniform(space, rng)


def sample_uniform(space: gym.spaces.Space, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random action of ``space`` drawn from ``rng`` (Box or Discrete)."""
    if isinstance(space, gym.spaces.Box):
        low = np.where(np.isfinite(space.low), space.low, -1.0)
        high = np.where(np.isfinite(space.high), space.high, 1.0)
        return rng.uniform(low, high).astype(space.dtype)
    if isinstance(space, gym.spaces.Discrete):
        return np.asarray(space.start + rng.integers(space.n), dtype=np.int64)
    raise TypeError(f"no uniform sampler for action space {space}")


@runtime_checkable
class ActsInRows(Protocol):
    """A victim whose copies in a vector env's envs can act in one call (:mod:`arcs.victims.rows`)."""

    def row_key(self) -> Hashable:
        """Victims with equal keys can act together in ``act_rows``."""
        ...

    @classmethod
    def act_rows(cls, victims: Sequence[Any], obs: np.ndarray) -> list[np.ndarray]:
        """``[v.act(o) for v, o in zip(victims, obs)]``, bit for bit, for victims of one key."""
        ...
