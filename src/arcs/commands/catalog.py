"""``arcs games``, ``arcs victims`` and ``arcs methods``: what there is to attack, and with what."""

from __future__ import annotations

import argparse
from typing import Any

from arcs.commands.args import add_game_flags, console, game_kwargs
from arcs.errors import ArcsError


def add_parser(sub: Any) -> None:
    """Add the ``games``, ``victims`` and ``methods`` subcommands to the ``arcs`` parser."""
    g = sub.add_parser("games", help="list the games (or describe one)")
    g.add_argument("name", nargs="?", help="print this game's full self-description (a registered name, "
                                           "or package.module:factory of a PettingZoo env or an arcs game)")
    add_game_flags(g)
    v = sub.add_parser("victims", help="list victim schemes and shipped victims")
    v.add_argument("--game", help="show only victims for this game")
    sub.add_parser("methods", help="list the attack methods")


def cmd_games(args: argparse.Namespace) -> int:
    """Print the table of games, or one game's self-description."""
    from rich.table import Table

    from arcs.games import GAMES, make_game

    if args.name:
        kwargs = game_kwargs(args)
        try:
            print(make_game(args.name, **kwargs).describe().as_text())
        except ArcsError as exc:
            from arcs.games.static import stored_description

            entry = GAMES.entry(args.name) if args.name in GAMES else None
            text = stored_description(args.name) if entry is not None and entry.extra else None
            if text is None:
                raise
            assert entry is not None  # a stored description is looked up for an entry only
            print(text.rstrip())
            missing = getattr(exc.__cause__, "name", None) or getattr(exc.__context__, "name", None)
            print(f"\n(described from stored data; to play it: pip install 'arcs[{entry.extra}]'"
                  + (f", which installs {missing}" if missing else "") + ")")
        return 0
    t = Table(title="games")
    for col in ("name", "needs", "description"):
        t.add_column(col)
    for e in GAMES:
        t.add_row(e.name, e.extra or "-", e.summary)
    console().print(t)
    return 0


def cmd_victims(args: argparse.Namespace) -> int:
    """Print the victim schemes and the shipped victims with their measured win rates."""
    from rich.markup import escape
    from rich.table import Table

    from arcs.victims import SCHEMES, builtin_dir, builtin_names
    from arcs.victims.mlp import MLPPolicy

    t = Table(title="victim schemes")
    t.add_column("scheme", no_wrap=True)
    t.add_column("use")
    for e in SCHEMES:
        t.add_row(e.name, escape(e.summary))  # summaries hold [brackets] rich would read as markup
    console().print(t)
    b = Table(title="shipped victims (win rate of the victim against reference attackers)")
    for col in ("victim", "game", "vs zero", "vs random", "vs benign", "episodes", "trained"):
        b.add_column(col, no_wrap=col == "victim")  # names stay whole on a narrow terminal
    for name in builtin_names():
        meta = MLPPolicy.load(builtin_dir() / f"{name}.npz").meta
        if args.game and meta.get("game") != args.game:
            continue
        m = meta.get("measured_against", {})
        episodes = sorted({str(r["episodes"]) for r in m.values() if "episodes" in r})
        b.add_row(f"builtin:{name}", meta.get("game", "?"),
                  *(f"{m[k]['victim_win_rate']:.2f}" if k in m else "-" for k in ("zero", "random", "benign")),
                  "/".join(episodes) or "?", f"{meta.get('steps', '?')} steps")
    console().print(b)
    from arcs.commands.zoo import zoo_victims

    rows = zoo_victims(args.game)
    if rows or not args.game:
        z = Table(title="agent-zoo victims (MuJoCo games; `arcs zoo list` names them the same way)")
        z.add_column("victim", no_wrap=True)
        z.add_column("default")
        z.add_column("file", overflow="fold")
        for r in rows:
            z.add_row(r["name"], "yes" if r["default"] else "", escape(r["where"]))
        console().print(z)
    return 0


def cmd_methods(args: argparse.Namespace) -> int:
    """Print each attack method's name and summary."""
    from arcs.methods import METHODS

    for e in METHODS:
        print(f"{e.name:12s} {e.summary}")
    return 0


HANDLERS = {"games": cmd_games, "victims": cmd_victims, "methods": cmd_methods}
