"""Where the shipped victim files live, and the check that a victim fits a game's observations."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from arcs.errors import ArcsError
from arcs.games.base import Game


def builtin_dir() -> Path:
    """Where the shipped built-in victim files live."""
    return Path(str(resources.files("arcs.victims") / "data"))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob("*.npz"))


def check_obs_dim(dim: int, game: Game, name: str) -> None:
    """Refuse a victim whose observation size is not the game's victim observation size."""
    want = game.victim_observation_space.shape[0]
    if dim != want:
        raise ArcsError(f"victim {name} expects {dim}-dimensional observations but game "
                        f"{game.name} gives its victim {want}: pick a victim made for {game.name}")
