"""``arcs attack``: train an attacker against a victim (one seed, or ``--seeds`` side by side), then evaluate it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from arcs.commands.args import (
    add_game_flags,
    add_ppo_flags,
    apply_game_flags,
    apply_ppo_flags,
    console,
    positive,
    seconds,
    settle_step_limit,
)
from arcs.errors import ArcsError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``attack`` subcommand to the ``arcs`` parser."""
    from arcs.games import DEFAULT_GAME

    a = sub.add_parser("attack", help="train an attacker against a victim, then evaluate it")
    a.add_argument("--game", help=f"game name (default {DEFAULT_GAME}; see `arcs games`), or package.module:factory "
                                  "of a PettingZoo two-agent env or an arcs game")
    add_game_flags(a)
    a.add_argument("--victim", help="victim spec (default: the game's own; see `arcs victims`)")
    a.add_argument("--method", help="attack method (default baseline1; see `arcs methods`)")
    a.add_argument("--reward", type=Path, help="train on this reward file (checked by the generated-code safety path)")
    a.add_argument("--steps", type=positive, help="environment steps of attacker training")
    a.add_argument("--seed", type=int, help="seed of training (default 0)")
    a.add_argument("--seeds", help="run the attack once per seed (e.g. 0,1,2,3,4) into OUT/GAME/METHOD/seedS and "
                                   "report the mean across seeds with a t-interval beside each seed's Wilson interval")
    a.add_argument("--workers", type=positive, default=1, help="with --seeds: seeds run side by side")
    a.add_argument("--out", type=Path, help="run folder (default runs/GAME__METHOD__sSEED__TIME)")
    a.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    a.add_argument("--config", type=Path, help="YAML/JSON config file (flags override it)")
    a.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one setting, checked against the typed settings (repeatable): ppo.NAME, a run "
                        "setting (steps, eval_episodes, ...) or a method setting (critical.c1, search.rounds, ...)")
    a.add_argument("--eval-episodes", type=positive, help="evaluation episodes (default 200)")
    a.add_argument("--checkpoint-every", type=positive, help="steps between checkpoints (default 50000)")
    a.add_argument("--stochastic-victim", action="store_true", help="sample the victim's actions")
    a.add_argument("--time-limit", type=seconds, help="wall-clock budget of the run in seconds; past it the "
                                                      "run stops and fails with the reason")
    a.add_argument("--track", action="store_true", help="also log the run to Weights & Biases (WANDB_MODE=offline "
                                                       "keeps it on disk); needs the track extra")
    a.add_argument("--unsafe-in-process", action="store_true",
                   help="run generated reward code without the OS sandbox (only where the machine has none; "
                        "the run's report says so)")
    add_ppo_flags(a)
    return a


def cmd_attack(args: argparse.Namespace) -> int:
    """Build the run's config from defaults, --config, flags and --set; run it; print its summary."""
    from arcs.config import AttackConfig, load_config_file
    from arcs.games import DEFAULT_GAME
    from arcs.methods.attack import run_attack
    from arcs.methods.hyperparams import defaults_for, merge

    base = load_config_file(args.config) if args.config else {}
    method = args.method or base.get("method") or ("baseline1" if args.reward else AttackConfig.method)
    tuned, source = defaults_for(method, args.game or base.get("game") or DEFAULT_GAME)
    if source and not args.resume:
        print(f"defaults: {source} (then --config, flags and --set)")
    cfg = AttackConfig.from_dict(merge(tuned, base))
    for flag, attr in (("game", "game"), ("victim", "victim"), ("method", "method"), ("steps", "steps"),
                       ("seed", "seed"), ("eval_episodes", "eval_episodes"),
                       ("checkpoint_every", "checkpoint_every")):
        val = getattr(args, flag)
        if val is not None:
            setattr(cfg, attr, val)
    if args.reward is not None:
        if not args.reward.exists():
            raise ArcsError(f"reward file {args.reward} does not exist")
        cfg.reward = f"file:{Path(args.reward).resolve()}"
        if args.method is None:
            cfg.method = "baseline1"
    if args.stochastic_victim:
        cfg.victim_stochastic = True
    apply_ppo_flags(args, cfg)
    apply_game_flags(args, cfg)
    if not args.resume:
        settle_step_limit(cfg)
        if cfg.game == "sumo-humans":
            print("note: on sumo-humans a fall or exit before any contact is a tie, and attackers learn to fall "
                  "early for one (docs/results.md); Gleave et al.'s attacks train on sumo-humans-autocontact, "
                  "where it loses (--game sumo-humans-autocontact)")
    if args.resume and args.out is not None and (Path(args.out) / "config.json").is_file():
        from arcs.runs.folder import RunFolder

        saved = RunFolder(args.out).config()
        differ = [f"--{flag} {getattr(args, flag)} (the run has {saved.get(flag)})"
                  for flag in ("game", "victim", "method", "steps", "seed")
                  if getattr(args, flag) is not None and getattr(args, flag) != saved.get(flag)]
        if differ:
            raise ArcsError(f"--resume continues the run in {args.out} with its own settings, but "
                            f"{'; '.join(differ)}. Leave the flag out, or start a new run with another --out")
    if args.set:
        if args.resume:
            raise ArcsError("--set changes a new run's settings; a resumed run keeps its own (see arcs show DIR)")
        from arcs.methods.overrides import apply_overrides

        apply_overrides(cfg, args.set)
    from arcs.rewards.sandbox import (
        UNSAFE_NOTE,
        check_reward_source,
        read_reward_file,
        unsafe_in_process,
    )

    if args.seeds:
        return _attack_seeds(args, cfg)
    with unsafe_in_process(args.unsafe_in_process):
        if args.reward is not None:
            check_reward_source(read_reward_file(args.reward), cfg.game, cfg.victim,
                                what=f"reward file {args.reward}", game_kwargs=dict(cfg.game_kwargs))
        from arcs.runs.folder import RunFolder

        if args.resume and args.out is not None and RunFolder(args.out).finished():
            print(f"{args.out} is already finished; its results:")
        rollout = cfg.ppo.n_envs * cfg.ppo.n_steps
        if not args.resume and cfg.steps % rollout:
            taken = -(-cfg.steps // rollout) * rollout
            print(f"note: --steps {cfg.steps} trains {taken:,} steps: PPO trains whole rollouts of "
                  f"{cfg.ppo.n_envs} envs x {cfg.ppo.n_steps} steps ({rollout:,}); the results report the steps "
                  "taken")
        if args.time_limit is not None:
            cfg.time_limit_s = args.time_limit
        elif args.reward is not None and cfg.time_limit_s is None and not args.resume:
            from arcs.config import generated_code_time_limit

            cfg.time_limit_s = generated_code_time_limit(cfg.steps)
            print(f"reward file: the run is bounded to {cfg.time_limit_s:g} s of wall time "
                  "(time_limit_s in its config.json; --time-limit SECONDS to change it)")
        folder, summary = run_attack(cfg, args.out, resume=args.resume, time_limit_s=args.time_limit,
                                     track=args.track)
    print_summary(summary)
    if args.unsafe_in_process:
        print(f"warning: {UNSAFE_NOTE}")
    if summary.get("timings"):
        from arcs.runs.timings import describe

        print(describe(summary["timings"]))
    print(f"run folder: {folder.path}")
    report = folder.path / "report.md"
    if report.is_file():
        print(f"report: {report}")
    print(f"this is one seed ({folder.config().get('seed')}) of a spread: add --seeds 0,1,2,3,4 (and --out DIR) to see it")
    return 0


def _attack_seeds(args: argparse.Namespace, cfg: Any) -> int:
    """``arcs attack --seeds``: the same attack once per seed (a one-row grid), then the spread."""
    import yaml

    from arcs.experiments.grid import run_grid
    from arcs.methods.attack import check_config
    from arcs.reports.grid_report import write_report

    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        raise ArcsError(f"--seeds must be comma-separated integers, got {args.seeds!r}") from None
    if args.out is None or not seeds:
        raise ArcsError("--seeds needs --out DIR (one run folder per seed goes under it) and at least one seed")
    if args.resume or args.reward is not None or args.unsafe_in_process or args.track:
        raise ArcsError("--seeds runs plain attacks from a config: re-run the same command to resume; give the "
                        "reward and safety settings in a config file")
    check_config(cfg)
    args.out.mkdir(parents=True, exist_ok=True)
    resolved = args.out / "attack.yaml"  # the configuration every seed runs with
    resolved.write_text(yaml.safe_dump({k: v for k, v in cfg.to_dict().items() if k != "seed"}, sort_keys=False))
    failed = [f for f, rc in run_grid(args.out, [cfg.game], [cfg.method], seeds, resolved, None, args.workers)
              if rc != 0]
    for f in failed:
        print(f"seed failed: {f} (see its log next to it; run the same command again to resume)", file=sys.stderr)
    path = write_report(args.out, f"{cfg.method} on {cfg.game} over seeds {args.seeds}")
    text = path.read_text()
    start = text.find(f"### {cfg.game}")
    print(text[start:text.find("\n\n", text.find("|---", start))] if start >= 0 else text)
    print(f"report: {path}")
    return 1 if failed else 0


def print_summary(summary: dict[str, Any]) -> None:
    """The success table of an evaluation summary, its reference verdicts and any critical-state validation."""
    from rich.table import Table

    from arcs.commands.critical import print_validation
    from arcs.evaluation.stats import Interval

    results = summary.get("results", {})
    if not results:
        return
    t = Table(title=f"success against {summary.get('victim', '?')} over {summary.get('episodes', '?')} episodes")
    for col in ("attacker", "success [95% CI]", "victim wins", "ties", "attacker crashes"):
        t.add_column(col)
    for name, r in results.items():
        s = r["success_rate"]
        t.add_row(name, str(Interval.from_dict(s)), str(r["victim_wins"]),
                  str(r["ties"]), str(r["attacker_crashes"]))
    console().print(t)
    if summary.get("timesteps"):
        print(f"attacker trained for {int(summary['timesteps']):,} env steps")
    if summary.get("beats_references"):
        beats = ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in summary["beats_references"].items())
        print(f"non-overlapping 95% intervals above the references: {beats}")
    if "perturbation_validation" in summary:
        print(f"{summary.get('refit_schedule', '')}; mask re-fits run: {summary.get('refits', '?')}")
        print("critical-state validation: the final mask against the final attacker")
        print_validation(summary["perturbation_validation"])


HANDLERS = {"attack": cmd_attack}
