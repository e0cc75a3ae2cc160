"""``arcs eval``: evaluate a saved attacker (or the reference attackers) against a victim."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from arcs.commands.args import add_attacker_flags, add_game_flags, apply_game_flags, positive
from arcs.errors import ArcsError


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


# keys a run folder's config.json may carry beside the AttackConfig fields: a phase sub-folder's name,
# a search candidate's label, the command that wrote it
_FOLDER_KEYS = ("phase", "candidate", "command")


def run_attacker(run: Path, phase: str | None = None) -> tuple[dict[str, Any], Path, Path | None]:
    """(config, attacker.zip, its VecNormalize statistics) of any run folder any method writes.

    ``run``: a plain run (baseline1, baseline2, ar), a CS run (baseline1cs, baseline2cs, arcs: its
    final attacker is the fine-tuned one in ``cs/``), one of its phase folders (``pre``, ``plain``,
    ``cs``), or a reward-search candidate's training folder (``search/round_R/candidate_C``, or its
    ``train`` folder).  ``phase`` picks a phase of a CS run (from the run or from one of its phases).
    A run that stopped before its final attacker gives its latest checkpoint, and says so.
    """
    from arcs.attackers import PHASES
    from arcs.runs.folder import RunFolder

    if phase is not None and phase not in PHASES:
        raise ArcsError(f"unknown phase {phase!r}; phases: {', '.join(PHASES)}")
    run = training_folder(run)
    if not (run / "config.json").is_file() and (run / "search.json").is_file():
        raise ArcsError(f"{run} is a reward search (its candidates are in {run}/round_R/candidate_C): give "
                        "the run folder above it, or a candidate's folder")
    folder = RunFolder.open(run)
    raw = dict(folder.config())
    if raw.get("command") == "critical":
        raise ArcsError(f"{run} is an `arcs critical` folder (a mask, no attacker): give a run folder "
                        "of `arcs attack`")
    own_phase = raw.get("phase")
    if own_phase == "mask" or (run / "mask.zip").is_file() and not (run / "attacker.zip").is_file():
        raise ArcsError(f"{run} holds the critical-state mask of {run.parent} (no attacker): give --run "
                        f"{run.parent} (its final attacker) or --run {run.parent} --phase "
                        f"{'|'.join(PHASES)}")
    if own_phase is not None and phase is not None and phase != own_phase:
        return run_attacker(run.parent, phase)  # a phase folder and another phase: that phase of its run
    if "candidate" in raw:
        raw = _candidate_config(run, raw)
    raw = {k: v for k, v in raw.items() if k not in _FOLDER_KEYS}
    if phase is not None and own_phase is None:
        phases = [p for p in PHASES if (run / p / "config.json").is_file()]
        if not phases:
            raise ArcsError(f"{run} is a one-phase run (method {raw.get('method', '?')}): it has no phase "
                            f"{phase!r}; drop --phase (phases belong to the CS methods: pre-training, plain "
                            "continuation and critical-state fine-tuning)")
        if phase not in phases:
            raise ArcsError(f"{run} has no phase {phase!r} yet; its phases: {', '.join(phases)} (unfinished "
                            f"run? resume it with arcs attack --resume --out {run})")
        run = run / phase
    elif phase is None and own_phase is None and (run / "cs" / "attacker.zip").is_file():
        run = run / "cs"  # a CS run's final attacker is the fine-tuned one
    model, norm = _final_or_latest(run)
    return raw, model, norm


def training_folder(run: Path) -> Path:
    """``run``, or for a reward-search candidate's folder its training run (``train/``)."""
    if not (run / "config.json").is_file() and (run / "candidate.json").is_file() and (run / "train").is_dir():
        return run / "train"
    return run


def _candidate_config(run: Path, raw: dict[str, Any]) -> dict[str, Any]:
    """A search candidate's config: its own seed and steps over the search's game, victim and PPO."""
    import json

    for up in (run, *run.parents):
        if (up / "search.json").is_file():
            search = json.loads((up / "search.json").read_text())
            keep = ("game", "victim", "game_kwargs", "victim_stochastic", "ppo")
            return {**{k: search[k] for k in keep if k in search}, **raw}
    return raw


def _final_or_latest(run: Path) -> tuple[Path, Path | None]:
    """The folder's attacker.zip, else its latest checkpoint (with a note), else an error."""
    import sys

    from arcs.runs.folder import read_json

    if (run / "attacker.zip").is_file():
        return run / "attacker.zip", run / "vecnormalize.pkl"
    latest = run / "checkpoints" / "latest.json"
    if latest.is_file():
        info = read_json(latest)
        model = run / "checkpoints" / str(info.get("model", ""))
        if model.is_file():
            vec = info.get("vecnormalize")
            print(f"note: {run} has no final attacker.zip; using its latest checkpoint "
                  f"({info.get('timesteps', '?')} steps)", file=sys.stderr)
            return model, (run / "checkpoints" / str(vec)) if vec else None
    raise ArcsError(f"{run} has no attacker yet: no attacker.zip and no checkpoint (unfinished run? resume it "
                    f"with arcs attack --resume --out {run})")


HANDLERS = {"eval": cmd_eval}
