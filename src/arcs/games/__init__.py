"""Two-player games: the protocol, and a registry of games by name.

A new game is a class that follows :class:`arcs.games.base.Game` plus one
``register_game`` line.  Families that need optional extras are imported only
when one of their games is made.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from arcs.errors import ArcsError
from arcs.games.base import (
    CriticalDefaults,
    Feature,
    Game,
    GameDescription,
    ObsField,
    Outcome,
    StepResult,
)
from arcs.registry import Registry

GAMES: Registry[Callable[..., Game]] = Registry("game")

DEFAULT_GAME = "sumo2d"


def _lazy(module: str, attr: str, extra: str | None) -> Callable[[], Callable[..., Game]]:
    def load() -> Callable[..., Game]:
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            if extra is None:
                raise
            raise ArcsError(
                f"this game needs the optional '{extra}' dependencies ({exc.name} is missing): "
                f"pip install 'arcs[{extra}]'"
            ) from exc
        return getattr(mod, attr)

    return load


def register_game(name: str, summary: str, module: str, attr: str, extra: str | None = None) -> None:
    """Register the game class ``module.attr`` under ``name`` (imported on first use)."""
    GAMES.register(name, summary, _lazy(module, attr, extra), extra)


def make_game(name: str, **kwargs: Any) -> Game:
    """Build the game registered as ``name``."""
    return GAMES.get(name)(**kwargs)


register_game("sumo2d", "Built-in symmetric sumo: push the other disc out of the ring or knock it over.",
              "arcs.games.builtin.sumo", "Sumo2D")
register_game("pass2d", "Built-in you-shall-not-pass: a runner must cross a line, the attacker blocks.",
              "arcs.games.builtin.keepout", "Pass2D")

__all__ = [
    "CriticalDefaults", "DEFAULT_GAME", "Feature", "GAMES", "Game", "GameDescription", "ObsField",
    "Outcome", "StepResult", "make_game", "register_game",
]
