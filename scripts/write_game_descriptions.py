"""Write the self-description of every game that needs an optional extra into
``src/arcs/games/descriptions/NAME.md``, so ``arcs games NAME`` can describe it where the
extra is not installed (a test checks that the files match the live games).

    ARCS_ZOO_DIR=../shared/zoo python scripts/write_game_descriptions.py
"""

from __future__ import annotations

from arcs.games import GAMES, make_game
from arcs.games.static import description_path


def main() -> None:
    for entry in GAMES:
        if entry.extra is None:
            continue
        path = description_path(entry.name)
        path.write_text(make_game(entry.name).describe().as_text() + "\n")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
