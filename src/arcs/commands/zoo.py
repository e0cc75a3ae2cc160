"""``arcs zoo``: fetch and list the agent-zoo victim files."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``zoo download`` and ``zoo list`` to the ``arcs`` sub-command parsers."""
    from arcs.victims.zoo import DEFAULT_BASE_URL

    z = sub.add_parser("zoo", help="download or list the original agent-zoo victims (MuJoCo games)")
    zs = z.add_subparsers(dest="zoo_command", required=True)
    d = zs.add_parser("download", help="fetch the zoo parameter files and check their SHA-256 sums")
    d.add_argument("--dest", type=Path, help="folder to fill (default: the user cache, ~/.cache/arcs/zoo)")
    d.add_argument("--base-url", default=DEFAULT_BASE_URL,
                   help="where the agent-zoo/ folder is served (default: the public GitHub repository)")
    d.add_argument("--force", action="store_true", help="download again even when a good copy exists")
    zs.add_parser("list", help="list the zoo victim names and where each file was found")
    return z


def cmd_zoo(args: argparse.Namespace) -> int:
    """Download and verify the zoo files, or list each zoo victim and where its file was found."""
    from arcs.victims import zoo

    if args.zoo_command == "download":
        files = zoo.download(args.dest, args.base_url, force=args.force)
        where = args.dest or zoo.cache_dir()
        print(f"{len(files)} zoo files verified in {where}")
        return 0
    if args.zoo_command == "list":
        rows = zoo_victims()
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:{width}s}  {r['where']}{' (default victim)' if r['default'] else ''}")
        return 0
    raise ArcsError(f"unknown zoo command {args.zoo_command!r}")  # pragma: no cover - argparse guards it


def zoo_victims(game: str | None = None) -> list[dict[str, Any]]:
    """The agent-zoo victims as ``arcs zoo list`` and ``arcs victims`` name them: name (the
    ``zoo:GAME/ROLE:vN`` spec), game, role, version, default (the game's default victim) and
    where (its file, or how to get it); only ``game``'s (and its variants') when given."""
    from arcs.victims import zoo

    rows = []
    for (g, role, version), entry in zoo.ZOO.items():
        if game is not None and game != g and not game.startswith(g + "-"):
            continue
        try:
            where = str(zoo.resolve(entry))
        except ArcsError:
            where = "(not found: run `arcs zoo download`)"
        rows.append({"name": f"zoo:{g}/{role}:{version}", "game": g, "role": role, "version": version,
                     "default": zoo.VICTIM_ROLE[g] == role and version == "v1", "where": where})
    return rows


HANDLERS = {"zoo": cmd_zoo}
