"""PettingZoo two-agent games as arcs games.

:class:`PettingZooGame` wraps a ``ParallelEnv`` (or an ``AECEnv``, converted)
with exactly two agents; :func:`find_external_game` resolves the names that
``make_game`` does not know (``package.module:factory`` paths, ``arcs.games``
entry points).  PettingZoo itself is imported only when an env is wrapped.
"""

from arcs.games.pettingzoo.adapter import PettingZooGame
from arcs.games.pettingzoo.outcome import OutcomeFn, VictimRewardSign, as_outcome
from arcs.games.pettingzoo.resolve import (
           ADAPTER_KWARGS,
           build_game,
           find_external_game,
           installed_games,
)

__all__ = ["ADAPTER_KWARGS", "OutcomeFn", "PettingZooGame", "VictimRewardSign", "as_outcome", "build_game",
           "find_external_game", "installed_games"]
