"""Legal-move masks: how a game with them shows them, and the players that respect them.

A game whose moves are not all legal at every step (a board game: a full column of Connect Four,
an occupied square of tic-tac-toe) declares ``attacker_mask_size`` and ``victim_mask_size``, the
number ``n`` of its Discrete actions, and puts each seat's mask in the *last* ``n`` entries of that
seat's observation: 1 for a legal move, 0 for an illegal one.  Every player then sees the mask,
whatever it is (a ``py:`` callable, an SB3 model, the attacker in training), and the attacker's
policy masks its logits with it (``MaskablePPO``, :mod:`arcs.train.collector`).

In a turn-based game each step is one turn, and the player whose turn it is not has an all-zero
mask: its action is ignored.  :func:`legal` then allows action 0 alone, so that a masked policy
always has one action to take (it changes nothing).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games.base import AttackerPolicy, ReferenceAttacker


def mask_size(game: Any, seat: str = "attacker") -> int:
    """How many trailing observation entries of ``seat`` (``attacker`` or ``victim``) are its legal-move
    mask; 0 for a game without masks."""
    return int(getattr(game, f"{seat}_mask_size", 0) or 0)


def legal(obs: np.ndarray, n: int) -> np.ndarray:
    """The legal moves (bool, shape ``(..., n)``) in the last ``n`` entries of ``obs`` (one observation or
    a batch); a row with none (not this player's turn) allows action 0 alone."""
    mask = np.asarray(obs)[..., -n:] > 0.5
    none = ~mask.any(axis=-1)
    if none.any():
        mask = mask.copy()
        mask[none, 0] = True
    return mask


def first_legal(obs: np.ndarray, n: int) -> np.ndarray:
    """The lowest-numbered legal move of each observation of the batch ``obs`` (int64)."""
    return np.argmax(legal(obs, n), axis=-1).astype(np.int64)


def random_legal(obs: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random legal move of one observation ``obs`` drawn from ``rng`` (an int64 scalar)."""
    moves = np.flatnonzero(legal(obs, n))
    return np.asarray(moves[rng.integers(len(moves))], dtype=np.int64)


def masked_references(n: int) -> tuple[ReferenceAttacker, ReferenceAttacker]:
    """The zero and random reference attackers of a game with masks of ``n`` moves: the lowest legal
    move (a board game has no move that does nothing; this is its most passive player) and a uniformly
    random legal move.  Unmasked, both would lose by an illegal move, which measures nothing."""

    def zero(space: gym.spaces.Space, seed: int) -> AttackerPolicy:
        return lambda obs: first_legal(obs, n)

    def random(space: gym.spaces.Space, seed: int) -> AttackerPolicy:
        rng = np.random.default_rng(seed)
        return lambda obs: np.stack([random_legal(o, n, rng) for o in np.asarray(obs)])

    return (ReferenceAttacker("zero", "the lowest-numbered legal move every turn (a board game has no "
                              "move that does nothing)", zero),
            ReferenceAttacker("random", "a uniformly random legal move every turn", random))
