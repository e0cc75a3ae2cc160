"""``arcs eval``: evaluate a saved attacker (or the reference attackers) against a victim."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from arcs.commands.args import add_attacker_flags, add_game_flags, apply_game_flags, positive
from arcs.errors import ArcsError
from arcs.runs.attacker_files import run_attacker


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``eval`` subcommand to the ``arcs`` parser."""
    e = sub.add_parser("eval", help="evaluate a saved attacker (or the reference attackers) against a victim")
    add_attacker_flags(e)
    e.add_argument("--game", help="game (default: the run's)")
    add_game_flags(e)
    e.add_argument("--victim", help="victim (default: the run's, or the game's own)")
    e.add_argument("--episodes", type=positive, default=200)
    e.add_argument("--seed", type=int, default=10_000, help="first episode seed")
    e.add_argument("--references", default="all",
                   help="reference attackers: comma-separated (zero, random, benign for highway games), "
                        "'all' (default: every one the game has) or '' for none")
    e.add_argument("--stochastic", action="store_true", help="sample the attacker's actions")
    e.add_argument("--json", type=Path, help="also write the result to this file")
    return e


def cmd_eval(args: argparse.Namespace) -> int:
    """Evaluate the attacker beside the references; print the table, optionally write it as JSON."""
    from arcs.commands.attack import print_summary
    from arcs.methods.training import evaluate_with_references

    cfg, attacker = attacker_source(args)
    cfg.eval_episodes, cfg.eval_seed, cfg.eval_deterministic = args.episodes, args.seed, not args.stochastic
    refs = None if args.references == "all" else tuple(r for r in args.references.split(",") if r)
    if attacker is None:
        summary = evaluate_with_references(cfg, None, None, refs)
    elif attacker.model_path is not None:
        summary = evaluate_with_references(cfg, attacker.model_path, attacker.norm_path, refs)
    else:
        summary = evaluate_with_references(cfg, None, None, refs, policy=(attacker.label, attacker.batch))
    print_summary(summary)
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))
    return 0


def attacker_source(args: argparse.Namespace) -> tuple[Any, Any]:
    """(config, resolved attacker or None) from --run [--phase] or --game [--attacker SPEC]."""
    from arcs.attackers import resolve_attacker
    from arcs.config import AttackConfig
    from arcs.methods.attack import check_config

    norm = args.vecnormalize
    if args.run is not None:
        raw, model, run_norm = run_attacker(Path(args.run), args.phase)
        cfg = AttackConfig.from_dict(raw)
        spec: str | None = str(model)
        norm = norm if norm is not None else (run_norm if run_norm is not None and run_norm.is_file() else None)
    else:
        if args.phase is not None:
            raise ArcsError("--phase picks a phase of a run folder: give it with --run DIR")
        if args.game is None:
            raise ArcsError("give --run DIR, or --game G (with --attacker SPEC, or alone for the references)")
        cfg = AttackConfig(game=args.game)
        spec = args.attacker
    if args.game is not None:
        cfg.game = args.game
    if args.victim is not None:
        cfg.victim = args.victim
    apply_game_flags(args, cfg)
    check_config(cfg, method=False)  # evaluation only: no method settings apply
    if spec is None:
        return cfg, None
    from arcs.methods.training import env_spec

    return cfg, resolve_attacker(spec, env_spec(cfg, "game").make_game(), seed=args.seed,
                                 deterministic=not getattr(args, "stochastic", False), norm=norm)


HANDLERS = {"eval": cmd_eval}
