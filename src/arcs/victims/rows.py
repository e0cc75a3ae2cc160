"""The victims of a vector env's envs acting in one forward pass, each action bit for bit its own.

A victim class that can do so implements :class:`~arcs.victims.base.ActsInRows`:
``row_key()`` says which victims may act together (the same policy object and noise
setting), and the class method ``act_rows(victims, obs)`` gives what each victim's own
``act`` would, advancing each one's state and drawing each one's noise from its own
stream.  :func:`share_policies` lets the copies of one policy that every env loaded
become one object, so that their victims' keys match.  Any other victim acts alone.
:class:`RowActor` holds the groups of a fixed set of victims (a vector env's, an
evaluation's slots).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import cast

import numpy as np

from arcs.victims.base import ActsInRows, Victim


def share_policies(victims: Sequence[Victim | None]) -> None:
    """Point victims of one class whose policies are equal (the same ``fingerprint``) at one policy object."""
    seen: dict[tuple[type, type, str], object] = {}
    for v in victims:
        policy = getattr(v, "policy", None)
        digest = getattr(policy, "fingerprint", None)
        if v is None or not isinstance(v, ActsInRows) or not isinstance(digest, str):
            continue
        first = seen.setdefault((type(v), type(policy), digest), policy)
        if first is not policy:
            v.policy = first  # type: ignore[attr-defined]


def row_groups(victims: Sequence[Victim | None]) -> list[list[int]]:
    """The indices of the victims that act together (in order; every group of an :class:`ActsInRows`
    class and one key).  Victims in no group act alone."""
    groups: dict[Hashable, list[int]] = {}
    for i, v in enumerate(victims):
        if v is not None and isinstance(v, ActsInRows):
            groups.setdefault(v.row_key(), []).append(i)
    return list(groups.values())


def act_groups(victims: Sequence[Victim | None], groups: list[list[int]], obs: Sequence[np.ndarray | None]
               ) -> list[np.ndarray | None]:
    """Each grouped victim's action at its observation (None for victims in no group)."""
    out: list[np.ndarray | None] = [None] * len(victims)
    for idx in groups:
        members = [victims[i] for i in idx]
        first = cast(ActsInRows, members[0])  # row_groups groups only these (no per-step isinstance: it is slow)
        acts = type(first).act_rows(members, np.stack([np.asarray(obs[i]) for i in idx]))
        for i, a in zip(idx, acts, strict=True):
            out[i] = a
    return out


class RowActor:
    """The victims of a fixed set of envs (None where an env has no victim to batch), grouped once."""

    def __init__(self, victims: Sequence[Victim | None]) -> None:
        self.victims = list(victims)
        share_policies(self.victims)
        self.groups = row_groups(self.victims)

    def act(self, obs: Sequence[np.ndarray | None]) -> list[np.ndarray | None]:
        """The actions of the grouped victims whose observation is given (None elsewhere: that victim
        acts alone, in its env's step, or its env is not stepped)."""
        if not self.groups:
            return [None] * len(self.victims)
        groups = [[i for i in g if obs[i] is not None] for g in self.groups]
        return act_groups(self.victims, [g for g in groups if g], obs)
