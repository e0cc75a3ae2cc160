"""The ``arcs`` command line: the top-level parser and the dispatch to each command module."""

from __future__ import annotations

import os

# one BLAS thread per process: training runs one process per core (train/shards.py), and BLAS threads of
# several processes busy-waiting on the same cores slow every env step (set before numpy is imported)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

from arcs.commands import (  # noqa: E402
    attack,
    catalog,
    critical,
    evaluate,
    experiment,
    grid,
    harden,
    record,
    search,
    show,
    zoo,
)
from arcs.errors import ArcsError  # noqa: E402

# in the order `arcs --help` lists their subcommands
MODULES = (attack, evaluate, critical, harden, record, grid, catalog, experiment, show, zoo, search)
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


class _Termination:
    """SIGTERM handled as Ctrl-C: the run is marked interrupted and the job processes it started (reward
    candidates, grid cells, shards) are stopped by the same code, instead of the process dying at once
    and leaving them to run on and write into its folder."""

    def __init__(self) -> None:
        self.received = False
        self.previous: Any = None

    def __enter__(self) -> _Termination:
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGTERM, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        self.received = True
        raise KeyboardInterrupt

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)


def main(argv: list[str] | None = None) -> int:
    """Run ``arcs ARGV``; return the exit status (2 on an arcs error, 130 when interrupted, 143 when
    terminated by SIGTERM)."""
    args = build_parser().parse_args(argv)
    if args.zoo_dir is not None:
        os.environ["ARCS_ZOO_DIR"] = str(args.zoo_dir.expanduser().resolve())
    with _Termination() as term:
        try:
            return HANDLERS[args.command](args)
        except ArcsError as exc:
            print(f"arcs: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            out = getattr(args, "out", None)
            resumable = {"attack": "arcs attack --resume --out", "search": "arcs search --resume --out",
                         "harden": "arcs harden --resume --out"}
            hint = f" (resume with: {resumable[args.command]} {out})" if out and args.command in resumable else ""
            print(f"arcs: {'terminated' if term.received else 'interrupted'}{hint}", file=sys.stderr)
            return 143 if term.received else 130
