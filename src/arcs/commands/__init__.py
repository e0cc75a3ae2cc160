"""The ``arcs`` command line: the top-level parser and the dispatch to each command module."""

from __future__ import annotations

import os

# one BLAS thread per process: training runs one process per core (train/shards.py), and BLAS threads of
# several processes busy-waiting on the same cores slow every env step (set before numpy is imported)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

from arcs.commands import (  # noqa: E402
    attack,
    catalog,
    critical,
    evaluate,
    experiment,
    grid,
    record,
    search,
    show,
    zoo,
)
from arcs.errors import ArcsError  # noqa: E402

# in the order `arcs --help` lists their subcommands
MODULES = (attack, evaluate, critical, record, grid, catalog, experiment, show, zoo, search)
HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    name: fn for m in MODULES for name, fn in m.HANDLERS.items()}


def build_parser() -> argparse.ArgumentParser:
    """The ``arcs`` parser with every subcommand."""
    import arcs

    ap = argparse.ArgumentParser(prog="arcs", description="Black-box adversarial policy training (ARCS).")
    ap.add_argument("--version", action="version", version=f"arcs {arcs.__version__}")
    ap.add_argument("--zoo-dir", type=Path, help="folder holding the agent-zoo victim files "
                                                "(sets ARCS_ZOO_DIR; default: the `arcs zoo download` cache)")
    sub = ap.add_subparsers(dest="command", required=True)
    for m in MODULES:
        m.add_parser(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run ``arcs ARGV``; return the exit status (2 on an arcs error, 130 when interrupted)."""
    args = build_parser().parse_args(argv)
    if args.zoo_dir is not None:
        os.environ["ARCS_ZOO_DIR"] = str(args.zoo_dir.expanduser().resolve())
    try:
        return HANDLERS[args.command](args)
    except ArcsError as exc:
        print(f"arcs: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        out = getattr(args, "out", None)
        resumable = {"attack": "arcs attack --resume --out", "search": "arcs search --resume --out"}
        hint = f" (resume with: {resumable[args.command]} {out})" if out and args.command in resumable else ""
        print(f"arcs: interrupted{hint}", file=sys.stderr)
        return 130
