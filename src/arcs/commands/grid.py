"""``arcs grid``: run a methods x games x seeds grid of attacks (resumable) and tabulate it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from arcs.commands.args import add_game_flags, positive
from arcs.errors import ArcsError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``grid`` subcommand to the ``arcs`` parser."""
    gr = sub.add_parser("grid", help="run a methods x games x seeds grid (resumable) and tabulate it")
    gr.add_argument("--out", type=Path, required=True, help="grid folder (cells: OUT/GAME/METHOD/seedS)")
    gr.add_argument("--games", default="sumo2d,pass2d")
    gr.add_argument("--methods", default="baseline1,baseline2")
    gr.add_argument("--seeds", default="0,1,2")
    gr.add_argument("--config", type=Path, help="config file passed to every cell")
    gr.add_argument("--steps", type=positive, help="attacker training steps of every cell")
    gr.add_argument("--victim", help="the victim of every cell (default: each game's own)")
    gr.add_argument("--eval-episodes", type=positive, help="evaluation episodes of every cell (default 200)")
    gr.add_argument("--stochastic-victim", action="store_true", help="sample the victims' actions in every cell")
    add_game_flags(gr)
    gr.add_argument("--workers", type=positive, default=1, help="cells run at once")
    gr.add_argument("--executor", choices=["local", "ray"], default="local",
                    help="local processes (default) or Ray tasks (one per cell, on --address or a local Ray)")
    gr.add_argument("--address", help="with --executor ray: the Ray cluster (default: start a local instance)")
    gr.add_argument("--cell-cpus", type=positive, default=1, help="with --executor ray: CPUs each cell declares")
    gr.add_argument("--summarize", action="store_true", help="only print the table of finished cells")
    return gr


def cmd_grid(args: argparse.Namespace) -> int:
    """Run the grid's missing cells (unless --summarize), then print and save its summary table."""
    from arcs.experiments.grid import run_grid, summarize
    from arcs.games import check_game_name
    from arcs.methods import METHODS

    games, methods = args.games.split(","), args.methods.split(",")
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        raise ArcsError(f"--seeds must be comma-separated integers, got {args.seeds!r}") from None
    for g in games:
        check_game_name(g)
    for m in methods:
        METHODS.entry(m)
    failed: list[str] = []
    if not args.summarize:
        failed = [f for f, rc in run_grid(args.out, games, methods, seeds, args.config, args.steps, args.workers,
                                          extra_args=cell_flags(args), executor=args.executor,
                                          address=args.address, cell_cpus=args.cell_cpus)
                  if rc != 0]
        for f in failed:
            print(f"cell failed: {f} (see its log next to it; re-run the grid to resume)", file=sys.stderr)
    table = summarize(args.out)
    print(table)
    (args.out / "summary.md").write_text(table + "\n")
    if failed:
        print(f"{len(failed)} cell{'s' if len(failed) > 1 else ''} failed: the grid is not complete", file=sys.stderr)
        return 1
    return 0


def cell_flags(args: argparse.Namespace) -> list[str]:
    """The ``arcs attack`` flags every cell gets from the grid's own (the same names as ``attack``'s)."""
    out: list[str] = []
    for flag in ("victim", "eval_episodes", "victim_agent", "outcome", "step_limit", "game_description",
                 "obs_fields"):
        value = getattr(args, flag, None)
        if value is not None:
            out += [f"--{flag.replace('_', '-')}", str(value)]
    if getattr(args, "stochastic_victim", False):
        out.append("--stochastic-victim")
    return out


HANDLERS = {"grid": cmd_grid}
