"""Self-descriptions of the games that need an optional extra, stored as text with the package.

``arcs games NAME`` prints a game's live description; where the game's extra
(``mujoco``, ``highway``) is not installed it prints the stored one, written by
``scripts/write_game_descriptions.py`` and checked against the live games by the tests.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def description_path(name: str) -> Path:
    """Where the stored description of game ``name`` lives."""
    return Path(str(resources.files("arcs.games") / "descriptions" / f"{name}.md"))


def stored_description(name: str) -> str | None:
    """The stored description of ``name`` (None when there is none)."""
    path = description_path(name)
    return path.read_text() if path.is_file() else None
