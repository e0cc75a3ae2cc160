"""Game state snapshots: ``snapshot()`` and ``restore(state)``, so a game can be put back in a state it was in.

A game that has them (the optional part of :class:`arcs.games.base.Game`) can be restarted from a
saved state and then steps exactly as it did from there, bit for bit (tested per game family in
``tests/games/test_snapshots.py``): the basis of starting training episodes from critical states.

- :class:`SnapshotState` is the mixin of the games whose whole state is Python and numpy objects
  (the built-in games, the highway games): a deep copy of their attributes, less the ones named in
  ``_SNAPSHOT_SKIP`` (what never changes) and any array that is a *view* of memory the game does
  not own (it follows that memory when the memory is restored).
- The MuJoCo games add the simulator's own state: a copy of their ``MjData`` (every field, the
  warm start and the contacts included), copied back in place with ``mj_copyData`` so that every
  view into it stays valid.

A game without them (a PettingZoo game of one's own) is refused with one line by
:func:`require_snapshots`.
"""

from __future__ import annotations

import copy
from typing import Any, Protocol, runtime_checkable

import numpy as np

from arcs.errors import ArcsError

SPACES = frozenset({"victim_observation_space", "attacker_observation_space", "victim_action_space",
                    "attacker_action_space"})


@runtime_checkable
class Snapshots(Protocol):
    """What a game that can be put back in a saved state has."""

    def snapshot(self) -> Any:
        """The game's whole state now (an object that :meth:`restore` takes back, unchanged by later steps)."""
        ...

    def restore(self, state: Any) -> None:
        """Put the game in ``state``; the next steps are those it took from there (the same state may be
        restored any number of times)."""
        ...


def supports_snapshots(game: Any) -> bool:
    return callable(getattr(game, "snapshot", None)) and callable(getattr(game, "restore", None))


def require_snapshots(game: Any, what: str) -> None:
    """One actionable line when ``game`` cannot save and restore its state (``what`` needs it)."""
    if not supports_snapshots(game):
        raise ArcsError(f"{what} restarts episodes from saved game states, which game {getattr(game, 'name', game)!r} "
                        "cannot do: it has no snapshot()/restore() (arcs.games.snapshot.Snapshots); use another "
                        "fine-tuning mode, or give the game those two methods")


class SnapshotState:
    """Mixin: :meth:`snapshot` / :meth:`restore` as a deep copy of the game's changing attributes."""

    _SNAPSHOT_SKIP: frozenset[str] = frozenset()

    def _state_attrs(self) -> dict[str, Any]:
        skip = SPACES | self._SNAPSHOT_SKIP
        return {k: v for k, v in vars(self).items()
                if k not in skip and not (isinstance(v, np.ndarray) and v.base is not None)}

    def snapshot(self) -> Any:
        return copy.deepcopy(self._state_attrs())

    def restore(self, state: Any) -> None:
        for k, v in state.items():
            cur = self.__dict__.get(k)
            if isinstance(v, np.ndarray) and isinstance(cur, np.ndarray) and cur.shape == v.shape \
                    and cur.dtype == v.dtype:
                # in place: the same memory, so a BLAS kernel that depends on an array's alignment
                # computes the same bits as before the snapshot
                np.copyto(cur, v)
            else:
                self.__dict__[k] = copy.deepcopy(v)
