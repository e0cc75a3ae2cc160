"""``arcs experiment``, ``arcs transfer`` and ``arcs report``: paper experiments and what is made of grid folders."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arcs.commands.args import positive
from arcs.errors import ArcsError


def add_parser(sub: Any) -> None:
    """Add the ``experiment``, ``transfer`` and ``report`` subcommands to the ``arcs`` parser."""
    ex = sub.add_parser("experiment", help="run one paper table or figure (configs/experiments/NAME.yaml)")
    exs = ex.add_subparsers(dest="action", required=True)
    exr = exs.add_parser("run", help="run (or resume) a variant of an experiment, then write its report")
    exr.add_argument("name", help="table1, table2, figure2, ... or an experiment .yaml file")
    exr.add_argument("--variant", default="fast", help="fast (this machine) or paper (a cluster); default fast")
    exr.add_argument("--out", type=Path, required=True, help="the experiment's folder (cells: OUT/GAME/METHOD/seedS)")
    exr.add_argument("--workers", type=positive, help="cells at once (default: the variant's)")
    exr.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes or Ray tasks")
    exr.add_argument("--address", help="with --executor ray: the Ray cluster (default: start a local instance)")
    exs.add_parser("list", help="list the experiment files and their variants")
    tr = sub.add_parser("transfer", help="score every attacker of a grid against every victim of its game")
    tr.add_argument("dir", type=Path, help="a grid folder (DIR/GAME/METHOD/seedS)")
    tr.add_argument("--victims", action="append", required=True, metavar="GAME=V1,V2",
                    help="the victims of one game (repeat for more games)")
    tr.add_argument("--episodes", type=positive, default=100, help="evaluation episodes per cell (default 100)")
    tr.add_argument("--seed", type=int, default=10_000, help="first episode seed")
    rp = sub.add_parser("report", help="write the report of a grid folder: tables in the paper's layout, "
                                       "curves, bars, CSV")
    rp.add_argument("dir", type=Path, help="a grid folder (DIR/GAME/METHOD/seedS)")
    rp.add_argument("--title", help="the report's title")
    rp.add_argument("--to", type=Path, help="write the report into this folder (default: DIR/report)")


def cmd_experiment(args: argparse.Namespace) -> int:
    """List the experiment files, or run one variant of an experiment and print its report's path."""
    from arcs.experiments import files

    if args.action == "list":
        seen = set()
        for d in files.experiments_dirs():
            for p in sorted(d.glob("*.yaml")) if d.is_dir() else []:
                if p.stem in seen:
                    continue
                seen.add(p.stem)
                _, data = files.load(str(p))
                print(f"{p.stem:10s} {', '.join(data['variants']):14s} {data.get('description', '')}")
        return 0
    path = files.run_experiment(args.name, args.variant, args.out, args.workers, args.executor, args.address)
    print(f"report: {path}")
    return 0


def cmd_transfer(args: argparse.Namespace) -> int:
    """Write and print the transfer matrix of a grid folder."""
    from arcs.experiments.transfer import parse_victims, write_transfer

    path = write_transfer(args.dir, parse_victims(args.victims), args.episodes, args.seed)
    print(path.read_text())
    print(f"transfer: {path}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Write the report of a grid folder and print its path."""
    from arcs.reports.grid_report import write_report

    if not args.dir.is_dir():
        raise ArcsError(f"{args.dir} is not a folder (give the --out folder of arcs grid or arcs experiment run)")
    path = write_report(args.dir, args.title, dest=args.to)
    print(f"report: {path}")
    return 0


HANDLERS = {"experiment": cmd_experiment, "transfer": cmd_transfer, "report": cmd_report}
