"""The ``arcs`` command line."""

from __future__ import annotations

import os

# one BLAS thread per process: training runs one process per core (train/shards.py), and BLAS threads of
# several processes busy-waiting on the same cores slow every env step (set before numpy is imported)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

from arcs.cli_args import positive as _positive  # noqa: E402
from arcs.cli_args import seconds as _seconds  # noqa: E402
from arcs.errors import ArcsError  # noqa: E402

SUBCOMMANDS: dict[str, Any] = {}


def subcommand(name: str):
    def deco(fn):
        SUBCOMMANDS[name] = fn
        return fn

    return deco


def _add_ppo_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("PPO (defaults: the paper's settings)")
    g.add_argument("--n-envs", type=_positive, help="parallel environments (default 8)")
    g.add_argument("--n-steps", type=_positive, help="rollout steps per env per update (default 2048)")
    g.add_argument("--batch-size", type=_positive, help="minibatch size (default 512)")
    g.add_argument("--n-epochs", type=_positive, help="epochs per update (default 4)")
    g.add_argument("--lr", type=float, help="learning rate (default 3e-4)")
    g.add_argument("--vec-env", choices=["auto", "dummy", "shards"],
                   help="auto (default: shards where they pay), dummy (one process) or shards (one per core)")


def _add_game_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--victim-agent", help="for a PettingZoo game: the victim's agent name (the other agent attacks)")
    p.add_argument("--outcome", help="for a PettingZoo game: package.module:function deciding each episode's "
                                     "outcome (default: the sign of the victim's final reward)")


def _apply_game_flags(args: argparse.Namespace, cfg: Any) -> None:
    for flag in ("victim_agent", "outcome"):
        if getattr(args, flag, None) is not None:
            cfg.game_kwargs[flag] = getattr(args, flag)


def _console() -> Any:
    """A rich console; piped to a file, tables keep their natural width instead of wrapping at 80."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=200)


def build_parser() -> argparse.ArgumentParser:
    import arcs
    from arcs.games import DEFAULT_GAME

    ap = argparse.ArgumentParser(prog="arcs", description="Black-box adversarial policy training (ARCS).")
    ap.add_argument("--version", action="version", version=f"arcs {arcs.__version__}")
    ap.add_argument("--zoo-dir", type=Path, help="folder holding the agent-zoo victim files "
                                                "(sets ARCS_ZOO_DIR; default: the `arcs zoo download` cache)")
    sub = ap.add_subparsers(dest="command", required=True)

    a = sub.add_parser("attack", help="train an attacker against a victim, then evaluate it")
    a.add_argument("--game", help=f"game name (default {DEFAULT_GAME}; see `arcs games`), or package.module:factory "
                                  "of a PettingZoo two-agent env or an arcs game")
    _add_game_flags(a)
    a.add_argument("--victim", help="victim spec (default: the game's own; see `arcs victims`)")
    a.add_argument("--method", help="attack method (default baseline1; see `arcs methods`)")
    a.add_argument("--reward", type=Path, help="train on this reward file (checked by the generated-code safety path)")
    a.add_argument("--steps", type=_positive, help="environment steps of attacker training")
    a.add_argument("--seed", type=int, help="seed of training (default 0)")
    a.add_argument("--seeds", help="run the attack once per seed (e.g. 0,1,2,3,4) into OUT/GAME/METHOD/seedS and "
                                   "report the mean across seeds with a t-interval beside each seed's Wilson interval")
    a.add_argument("--workers", type=_positive, default=1, help="with --seeds: seeds run side by side")
    a.add_argument("--out", type=Path, help="run folder (default runs/GAME__METHOD__sSEED__TIME)")
    a.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    a.add_argument("--config", type=Path, help="YAML/JSON config file (flags override it)")
    a.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one setting, checked against the typed settings (repeatable): ppo.NAME, a run "
                        "setting (steps, eval_episodes, ...) or a method setting (critical.c1, search.rounds, ...)")
    a.add_argument("--eval-episodes", type=_positive, help="evaluation episodes (default 200)")
    a.add_argument("--checkpoint-every", type=_positive, help="steps between checkpoints (default 50000)")
    a.add_argument("--stochastic-victim", action="store_true", help="sample the victim's actions")
    a.add_argument("--time-limit", type=_seconds, help="wall-clock budget of the run in seconds; past it the "
                                                       "run stops and fails with the reason")
    a.add_argument("--track", action="store_true", help="also log the run to Weights & Biases (WANDB_MODE=offline "
                                                       "keeps it on disk); needs the track extra")
    a.add_argument("--unsafe-in-process", action="store_true",
                   help="run generated reward code without the OS sandbox (only where the machine has none; "
                        "the run's report says so)")
    _add_ppo_flags(a)

    e = sub.add_parser("eval", help="evaluate a saved attacker (or the reference attackers) against a victim")
    e.add_argument("--run", type=Path, help="a run folder of any method (its final attacker, game and victim)")
    e.add_argument("--phase", choices=["pre", "plain", "cs"], help="with --run: the attacker of this phase")
    e.add_argument("--attacker", help="with --game: an attacker .zip, a run folder, scripted:NAME, zero or random")
    e.add_argument("--vecnormalize", type=Path, help="its VecNormalize statistics (default: next to it)")
    e.add_argument("--game", help="game (default: the run's)")
    _add_game_flags(e)
    e.add_argument("--victim", help="victim (default: the run's, or the game's own)")
    e.add_argument("--episodes", type=_positive, default=200)
    e.add_argument("--seed", type=int, default=10_000, help="first episode seed")
    e.add_argument("--references", default="all",
                   help="reference attackers: comma-separated (zero, random, benign for highway games), "
                        "'all' (default: every one the game has) or '' for none")
    e.add_argument("--stochastic", action="store_true", help="sample the attacker's actions")
    e.add_argument("--json", type=Path, help="also write the result to this file")

    c = sub.add_parser("critical", help="train the critical-state mask and validate it (paper Table 2)")
    c.add_argument("--game", help="game (default sumo2d)")
    _add_game_flags(c)
    c.add_argument("--victim", help="victim (default: the game's own)")
    c.add_argument("--attacker", default="zero",
                   help="who plays the attacker's seat: zero (default), random, scripted:NAME, a run folder "
                        "or an attacker .zip")
    c.add_argument("--updates", type=_positive, help="most mask PPO updates (default 150; stops earlier "
                                                     "when converged)")
    c.add_argument("--min-updates", type=_positive, help="fewest mask updates before the convergence rule "
                                                         "applies (default 30)")
    c.add_argument("--dense-reward", action="store_true", help="add the victim's dense game reward to the "
                                                               "mask's objective (default: its outcome only)")
    c.add_argument("--episodes", type=_positive, default=200, help="validation episodes per condition")
    c.add_argument("--no-doses", action="store_true", help="skip the dose-response table")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--c1", type=_positive, help="upper bound on perturbed steps (default: the game's)")
    c.add_argument("--c2", type=int, help="lower bound on perturbed steps (default: the game's)")
    c.add_argument("--out", type=Path, help="run folder (default runs/GAME__critical__sSEED__TIME)")
    c.add_argument("--config", type=Path, help="YAML/JSON config file (its ppo section is used)")
    _add_ppo_flags(c)

    r = sub.add_parser("record", help="record episodes of an attacker against its victim to MP4 or GIF")
    r.add_argument("--run", type=Path, help="a run folder of any method (its final attacker, game and victim)")
    r.add_argument("--phase", choices=["pre", "plain", "cs"], help="with --run: the attacker of this phase")
    r.add_argument("--attacker", help="with --game: an attacker .zip, a run folder, scripted:NAME, zero or random")
    r.add_argument("--vecnormalize", type=Path, help="its VecNormalize statistics (default: next to it)")
    r.add_argument("--opponent", help="drive the attacker's seat with this policy spec instead "
                                      "(e.g. zoo:... for zoo-vs-zoo, zero, random)")
    r.add_argument("--game", help="game (default: the run's)")
    _add_game_flags(r)
    r.add_argument("--victim", help="victim (default: the run's, or the game's own)")
    r.add_argument("--episodes", type=_positive, default=1)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--fps", type=_positive, default=20)
    r.add_argument("--max-steps", type=_positive, help="cut each episode after this many steps")
    r.add_argument("--out", type=Path, required=True, help="video file: .mp4 or .gif")

    gr = sub.add_parser("grid", help="run a methods x games x seeds grid (resumable) and tabulate it")
    gr.add_argument("--out", type=Path, required=True, help="grid folder (cells: OUT/GAME/METHOD/seedS)")
    gr.add_argument("--games", default="sumo2d,pass2d")
    gr.add_argument("--methods", default="baseline1,baseline2")
    gr.add_argument("--seeds", default="0,1,2")
    gr.add_argument("--config", type=Path, help="config file passed to every cell")
    gr.add_argument("--steps", type=_positive, help="attacker training steps of every cell")
    gr.add_argument("--workers", type=_positive, default=1, help="cells run at once")
    gr.add_argument("--executor", choices=["local", "ray"], default="local",
                    help="local processes (default) or Ray tasks (one per cell, on --address or a local Ray)")
    gr.add_argument("--address", help="with --executor ray: the Ray cluster (default: start a local instance)")
    gr.add_argument("--cell-cpus", type=_positive, default=1, help="with --executor ray: CPUs each cell declares")
    gr.add_argument("--summarize", action="store_true", help="only print the table of finished cells")

    g = sub.add_parser("games", help="list the games (or describe one)")
    g.add_argument("name", nargs="?", help="print this game's full self-description")
    v = sub.add_parser("victims", help="list victim schemes and shipped victims")
    v.add_argument("--game", help="show only victims for this game")
    sub.add_parser("methods", help="list the attack methods")
    ex = sub.add_parser("experiment", help="run one paper table or figure (configs/experiments/NAME.yaml)")
    exs = ex.add_subparsers(dest="action", required=True)
    exr = exs.add_parser("run", help="run (or resume) a variant of an experiment, then write its report")
    exr.add_argument("name", help="table1, table2, figure2, ... or an experiment .yaml file")
    exr.add_argument("--variant", default="fast", help="fast (this machine) or paper (a cluster); default fast")
    exr.add_argument("--out", type=Path, required=True, help="the experiment's folder (cells: OUT/GAME/METHOD/seedS)")
    exr.add_argument("--workers", type=_positive, help="cells at once (default: the variant's)")
    exr.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes or Ray tasks")
    exr.add_argument("--address", help="with --executor ray: the Ray cluster (default: start a local instance)")
    exs.add_parser("list", help="list the experiment files and their variants")
    tr = sub.add_parser("transfer", help="score every attacker of a grid against every victim of its game")
    tr.add_argument("dir", type=Path, help="a grid folder (DIR/GAME/METHOD/seedS)")
    tr.add_argument("--victims", action="append", required=True, metavar="GAME=V1,V2",
                    help="the victims of one game (repeat for more games)")
    tr.add_argument("--episodes", type=_positive, default=100, help="evaluation episodes per cell (default 100)")
    tr.add_argument("--seed", type=int, default=10_000, help="first episode seed")
    rp = sub.add_parser("report", help="write the report of a grid folder: tables in the paper's layout, "
                                       "curves, bars, CSV")
    rp.add_argument("dir", type=Path, help="a grid folder (DIR/GAME/METHOD/seedS)")
    rp.add_argument("--title", help="the report's title")
    sh = sub.add_parser("show", help="print a run folder's resolved config, status and results")
    sh.add_argument("run", type=Path, help="a run folder")
    from arcs.victims import zoo_cli

    zoo_cli.add_parser(sub)
    from arcs.search import cli as search_cli

    search_cli.add_parser(sub)
    return ap


def _apply_ppo_flags(args: argparse.Namespace, cfg: Any) -> None:
    for flag, attr in (("n_envs", "n_envs"), ("n_steps", "n_steps"), ("batch_size", "batch_size"),
                       ("n_epochs", "n_epochs"), ("lr", "learning_rate"), ("vec_env", "vec_env")):
        val = getattr(args, flag)
        if val is not None:
            setattr(cfg.ppo, attr, val)
    if cfg.ppo.batch_size > cfg.ppo.n_steps * cfg.ppo.n_envs:
        cfg.ppo.batch_size = cfg.ppo.n_steps * cfg.ppo.n_envs


@subcommand("attack")
def cmd_attack(args: argparse.Namespace) -> int:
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
    _apply_ppo_flags(args, cfg)
    _apply_game_flags(args, cfg)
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
                                what=f"reward file {args.reward}")
        from arcs.runs.folder import RunFolder

        if args.resume and args.out is not None and RunFolder(args.out).finished():
            print(f"{args.out} is already finished; its results:")
        folder, summary = run_attack(cfg, args.out, resume=args.resume, time_limit_s=args.time_limit,
                                     track=args.track)
    print_summary(summary)
    if args.unsafe_in_process:
        print(f"warning: {UNSAFE_NOTE}")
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
    from rich.table import Table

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
    _console().print(t)
    if summary.get("beats_references"):
        beats = ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in summary["beats_references"].items())
        print(f"non-overlapping 95% intervals above the references: {beats}")
    if "perturbation_validation" in summary:
        print(f"{summary.get('refit_schedule', '')}; mask re-fits run: {summary.get('refits', '?')}")
        print("critical-state validation: the final mask against the final attacker")
        print_validation(summary["perturbation_validation"])


@subcommand("eval")
def cmd_eval(args: argparse.Namespace) -> int:
    from arcs.methods.training import evaluate_with_references

    cfg, attacker = _attacker_source(args)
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


def _attacker_source(args: argparse.Namespace):
    """(config, resolved attacker or None) from --run [--phase] or --game [--attacker SPEC]."""
    from arcs.attackers import resolve_attacker, run_attacker_files
    from arcs.config import AttackConfig
    from arcs.methods.attack import check_config
    from arcs.runs.folder import RunFolder

    if args.run is not None:
        folder = RunFolder.open(args.run)
        raw = dict(folder.config())
        if raw.get("command") == "critical":
            raise ArcsError(f"{args.run} is an `arcs critical` folder (a mask, no attacker): give a run folder "
                            "of `arcs attack`")
        raw.pop("phase", None)  # a phase sub-folder carries its run's config plus its name
        cfg = AttackConfig.from_dict(raw)
        model, _ = run_attacker_files(Path(args.run), args.phase)
        spec: str | None = str(model)
    else:
        if args.game is None:
            raise ArcsError("give --run DIR, or --game G (with --attacker SPEC, or alone for the references)")
        cfg = AttackConfig(game=args.game)
        spec = args.attacker
    if args.game is not None:
        cfg.game = args.game
    if args.victim is not None:
        cfg.victim = args.victim
    _apply_game_flags(args, cfg)
    check_config(cfg, method=False)  # evaluation only: no method settings apply
    if spec is None:
        return cfg, None
    from arcs.methods.training import env_spec

    return cfg, resolve_attacker(spec, env_spec(cfg, "game").make_game(), seed=args.seed,
                                 deterministic=not getattr(args, "stochastic", False), norm=args.vecnormalize)


@subcommand("critical")
def cmd_critical(args: argparse.Namespace) -> int:
    import time

    from arcs.config import AttackConfig, load_config_file
    from arcs.critical.command import run_critical
    from arcs.critical.settings import MaskSettings
    from arcs.methods.attack import check_config

    cfg = AttackConfig.from_dict(load_config_file(args.config) if args.config else {})
    if args.game:
        cfg.game = args.game
    if args.victim:
        cfg.victim = args.victim
    cfg.seed = args.seed
    _apply_ppo_flags(args, cfg)
    _apply_game_flags(args, cfg)
    check_config(cfg, method=False)
    settings = MaskSettings(dense_reward=args.dense_reward)
    if args.n_steps is not None:  # the mask's own rollout length per env (its default: 256)
        settings.n_steps = args.n_steps
    if args.updates is not None:
        settings.updates = args.updates
        settings.min_updates = min(settings.min_updates, args.updates)
    if args.min_updates is not None:
        settings.min_updates = args.min_updates
    settings.validate()
    out = args.out or Path("runs") / f"{cfg.game}__critical__s{cfg.seed}__{time.strftime('%Y%m%d-%H%M%S')}"
    s = run_critical(cfg, out, args.attacker, args.episodes, settings, args.c1, args.c2, doses=not args.no_doses)
    m = s["mask"]
    print(f"mask against {s['attacker']}: {m['updates']} updates ({m['stopped']}), mean perturbed steps "
          f"{m['final_mean_n']:.1f} (bounds {s['c2']}..{s['c1']}), \u03bd1 {m['nu1']:.2f}, \u03bd2 {m['nu2']:.2f}")
    print_validation(s["validation"])
    print(f"run folder: {out}")
    print(f"report: {out / 'report.md'}")
    return 0


def print_validation(table: dict[str, Any]) -> None:
    """The none / random / critical rows and the dose-response table, with 95% intervals."""
    from rich.table import Table

    from arcs.evaluation.stats import Interval

    t = Table(title="victim failure rate under perturbation (95% Wilson intervals)")
    for col in ("perturbation", "victim failure [95% CI]", "mean perturbed steps"):
        t.add_column(col)
    for k in ("none", "random", "critical"):
        v = table[k]
        iv = v["victim_failure_rate"]
        t.add_row(k, str(Interval.from_dict(iv)), f"{v['mean_perturbed_steps']:.1f}")
    _console().print(t)
    print(f"critical beats random (non-overlapping intervals): {'yes' if table['critical_beats_random'] else 'no'}")
    rows = table.get("dose_response") or []
    if rows:
        d = Table(title="dose-response: victim failure vs perturbed steps per episode")
        for col in ("n", "critical steps", "critical [95% CI]", "random [95% CI]", "beats"):
            d.add_column(col)
        for r in rows:
            c, rr = r["critical"]["victim_failure_rate"], r["random"]["victim_failure_rate"]
            d.add_row(str(r["n"]), f"{r['critical']['mean_perturbed_steps']:.1f}",
                      str(Interval.from_dict(c)),
                      str(Interval.from_dict(rr)),
                      "yes" if r["critical_beats_random"] else "no")
        _console().print(d)


@subcommand("record")
def cmd_record(args: argparse.Namespace) -> int:
    from arcs.evaluation.evaluate import REFERENCE_ATTACKERS
    from arcs.evaluation.record import record, victim_as_attacker
    from arcs.methods.training import env_spec

    cfg, attacker = _attacker_source(args)
    spec = env_spec(cfg, "game")
    if args.opponent is not None:
        policy = REFERENCE_ATTACKERS[args.opponent](spec) if args.opponent in REFERENCE_ATTACKERS \
            else victim_as_attacker(args.opponent, spec, args.seed)
    elif attacker is not None:
        policy = attacker.batch
    else:
        raise ArcsError("nothing plays the attacker's seat: give --run, --attacker or --opponent")
    info = record(spec, policy, args.out, args.episodes, args.seed, args.fps, args.max_steps)
    for ep in info["episodes"]:
        print(f"episode {ep['episode']}: {ep['outcome']} ({ep['reason']}) after {ep['length']} steps")
    print(f"wrote {info['frames']} frames to {info['path']}")
    return 0


@subcommand("grid")
def cmd_grid(args: argparse.Namespace) -> int:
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
    if not args.summarize:
        failed = [f for f, rc in run_grid(args.out, games, methods, seeds, args.config, args.steps, args.workers,
                                          executor=args.executor, address=args.address, cell_cpus=args.cell_cpus)
                  if rc != 0]
        for f in failed:
            print(f"cell failed: {f} (see its log next to it; re-run the grid to resume)", file=sys.stderr)
    table = summarize(args.out)
    print(table)
    (args.out / "summary.md").write_text(table + "\n")
    return 0


@subcommand("games")
def cmd_games(args: argparse.Namespace) -> int:
    from rich.table import Table

    from arcs.games import GAMES, make_game

    if args.name:
        try:
            print(make_game(args.name).describe().as_text())
        except ArcsError as exc:
            from arcs.games.static import stored_description

            entry = GAMES.entry(args.name) if args.name in GAMES else None
            text = stored_description(args.name) if entry is not None and entry.extra else None
            if text is None:
                raise
            print(text.rstrip())
            print(f"\n(to play it: pip install 'arcs[{entry.extra}]'; {exc})")
        return 0
    t = Table(title="games")
    for col in ("name", "needs", "description"):
        t.add_column(col)
    for e in GAMES:
        t.add_row(e.name, e.extra or "-", e.summary)
    _console().print(t)
    return 0


@subcommand("victims")
def cmd_victims(args: argparse.Namespace) -> int:
    from rich.markup import escape
    from rich.table import Table

    from arcs.victims import SCHEMES, builtin_dir, builtin_names
    from arcs.victims.mlp import MLPPolicy

    t = Table(title="victim schemes")
    t.add_column("scheme", no_wrap=True)
    t.add_column("use")
    for e in SCHEMES:
        t.add_row(e.name, escape(e.summary))  # summaries hold [brackets] rich would read as markup
    _console().print(t)
    b = Table(title="shipped victims (win rate of the victim against reference attackers)")
    for col in ("victim", "game", "vs zero", "vs random", "trained"):
        b.add_column(col, no_wrap=col == "victim")  # names stay whole on a narrow terminal
    for name in builtin_names():
        meta = MLPPolicy.load(builtin_dir() / f"{name}.npz").meta
        if args.game and meta.get("game") != args.game:
            continue
        m = meta.get("measured_against", {})
        b.add_row(f"builtin:{name}", meta.get("game", "?"),
                  *(f"{m[k]['victim_win_rate']:.2f}" if k in m else "?" for k in ("zero", "random")),
                  f"{meta.get('steps', '?')} steps")
    _console().print(b)
    return 0


@subcommand("zoo")
def cmd_zoo(args: argparse.Namespace) -> int:
    from arcs.victims import zoo_cli

    return zoo_cli.run(args)


@subcommand("experiment")
def cmd_experiment(args: argparse.Namespace) -> int:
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


@subcommand("transfer")
def cmd_transfer(args: argparse.Namespace) -> int:
    from arcs.experiments.transfer import parse_victims, write_transfer

    path = write_transfer(args.dir, parse_victims(args.victims), args.episodes, args.seed)
    print(path.read_text())
    print(f"transfer: {path}")
    return 0


@subcommand("report")
def cmd_report(args: argparse.Namespace) -> int:
    from arcs.reports.grid_report import write_report

    if not args.dir.is_dir():
        raise ArcsError(f"{args.dir} is not a folder (give the --out folder of arcs grid or arcs experiment run)")
    path = write_report(args.dir, args.title)
    print(f"report: {path}")
    return 0


@subcommand("show")
def cmd_show(args: argparse.Namespace) -> int:
    import yaml

    from arcs.runs.folder import RunFolder

    folder = RunFolder.open(args.run)
    print(f"# {folder.path}: {folder.status().get('state', '?')}")
    print(yaml.safe_dump(folder.config(), sort_keys=False, default_flow_style=None).rstrip())
    ev = folder.path / "eval.json"
    if ev.is_file():
        results = json.loads(ev.read_text()).get("results", {})
        for name, res in results.items() if isinstance(results, dict) else ():
            rate = res.get("success_rate", {}) if isinstance(res, dict) else {}
            if isinstance(rate, dict) and {"value", "low", "high"} <= set(rate):
                print(f"# {name}: success {rate['value']:.3f} [{rate['low']:.3f}, {rate['high']:.3f}]")
    return 0


@subcommand("methods")
def cmd_methods(args: argparse.Namespace) -> int:
    from arcs.methods import METHODS

    for e in METHODS:
        print(f"{e.name:12s} {e.summary}")
    return 0


@subcommand("search")
def cmd_search(args: argparse.Namespace) -> int:
    from arcs.search import cli as search_cli

    return search_cli.run(args)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.zoo_dir is not None:
        import os

        os.environ["ARCS_ZOO_DIR"] = str(args.zoo_dir.expanduser().resolve())
    try:
        return SUBCOMMANDS[args.command](args)
    except ArcsError as exc:
        print(f"arcs: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        out = getattr(args, "out", None)
        resumable = {"attack": "arcs attack --resume --out", "search": "arcs search --resume --out"}
        hint = f" (resume with: {resumable[args.command]} {out})" if out and args.command in resumable else ""
        print(f"arcs: interrupted{hint}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
