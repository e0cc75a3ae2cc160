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
    """Build the game registered as ``name``; else a ``package.module:factory`` path or an
    installed ``arcs.games`` entry point (see :mod:`arcs.games.pettingzoo.resolve`)."""
    if name not in GAMES:
        from arcs.games.pettingzoo.resolve import find_external_game

        game = find_external_game(name, **kwargs)
        if game is not None:
            return game
    return GAMES.get(name)(**kwargs)


def check_game_name(name: str) -> None:
    """Raise the registry's error (with close matches) unless ``name`` is a registered game, a
    ``package.module:factory`` path or an installed entry point (checked without building the game)."""
    if name in GAMES or ":" in name:
        return
    from arcs.games.pettingzoo.resolve import installed_games

    if name not in installed_games():
        GAMES.entry(name)


register_game("sumo2d", "Built-in symmetric sumo: push the other disc out of the ring or knock it over.",
              "arcs.games.builtin.sumo", "Sumo2D")
register_game("pass2d", "Built-in you-shall-not-pass: a runner must cross a line, the attacker blocks.",
              "arcs.games.builtin.keepout", "Pass2D")
register_game("sumo-humans", "MuJoCo Sumo-Humans (Bansal et al. 2018): two humanoids in a ring; zoo victims.",
              "arcs.games.mujoco.sumo", "SumoHumans", "mujoco")
register_game("sumo-humans-autocontact", "Sumo-Humans where contact counts as made (Gleave et al.'s variant).",
              "arcs.games.mujoco.sumo", "SumoHumansAutoContact", "mujoco")
register_game("you-shall-not-pass", "MuJoCo You-Shall-Not-Pass: the victim walker must cross a line; zoo victim.",
              "arcs.games.mujoco.you_shall_not_pass", "YouShallNotPass", "mujoco")
register_game("kick-and-defend", "MuJoCo Kick-and-Defend: the victim kicker shoots at a goal; zoo victims.",
              "arcs.games.mujoco.kick_and_defend", "KickAndDefend", "mujoco")
register_game("highway-merge", "highway-env: the victim merges from an on-ramp; the attacker blocks the gap.",
              "arcs.games.highway.merge", "MergeGame", "highway")
register_game("highway-exit", "highway-env: the victim must take an exit; the attacker obstructs it.",
              "arcs.games.highway.exit", "ExitGame", "highway")
register_game("highway-cutin", "highway-env: the attacker cuts in from an on-ramp ahead of the victim.",
              "arcs.games.highway.cutin", "CutInGame", "highway")

__all__ = [
    "CriticalDefaults", "DEFAULT_GAME", "Feature", "GAMES", "Game", "GameDescription", "ObsField",
    "Outcome", "StepResult", "check_game_name", "make_game", "register_game",
]
