"""``arcs critical``: train the critical-state mask against an attacker and validate it (the paper's Table 2)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arcs.commands.args import (
    add_game_flags,
    add_ppo_flags,
    apply_game_flags,
    apply_ppo_flags,
    console,
    positive,
)

if TYPE_CHECKING:
    from arcs.config import AttackConfig
    from arcs.critical.settings import MaskSettings


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``critical`` subcommand to the ``arcs`` parser."""
    c = sub.add_parser("critical", help="train the critical-state mask and validate it (paper Table 2)")
    c.add_argument("--game", help="game (default sumo2d)")
    add_game_flags(c)
    c.add_argument("--victim", help="victim (default: the game's own)")
    c.add_argument("--attacker", default="zero",
                   help="who plays the attacker's seat: zero (default), random, scripted:NAME, a run folder "
                        "or an attacker .zip")
    c.add_argument("--updates", type=positive, help="most mask PPO updates (default 150; stops earlier "
                                                    "when converged)")
    c.add_argument("--min-updates", type=positive, help="fewest mask updates before the convergence rule "
                                                        "applies (default 30)")
    c.add_argument("--dense-reward", action="store_true", help="add the victim's dense game reward to the "
                                                               "mask's objective (default: its outcome only)")
    c.add_argument("--objective", default="failure",  # checked by MaskSettings.validate
                   help="what the mask is trained for: make the victim fail (failure, the paper's; default) or "
                        "win (rescue: its states are where the victim's own action is what loses)")
    c.add_argument("--episodes", type=positive, default=200, help="validation episodes per condition")
    c.add_argument("--no-doses", action="store_true", help="skip the dose-response table")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--c1", type=positive, help="upper bound on perturbed steps (default: the game's)")
    c.add_argument("--c2", type=int, help="lower bound on perturbed steps (default: the game's)")
    c.add_argument("--out", type=Path, help="run folder (default runs/GAME__critical__sSEED__TIME)")
    c.add_argument("--config", type=Path, help="YAML/JSON config file (its ppo section is used)")
    add_ppo_flags(c)
    return c


def cmd_critical(args: argparse.Namespace) -> int:
    """Build the config and mask settings from the flags, train and validate the mask, print the tables."""
    import time

    from arcs.config import AttackConfig, load_config_file
    from arcs.critical.settings import MaskSettings
    from arcs.methods.attack import check_config

    cfg = AttackConfig.from_dict(load_config_file(args.config) if args.config else {})
    if args.game:
        cfg.game = args.game
    if args.victim:
        cfg.victim = args.victim
    cfg.seed = args.seed
    apply_ppo_flags(args, cfg)
    apply_game_flags(args, cfg)
    check_config(cfg, method=False)
    settings = MaskSettings(dense_reward=args.dense_reward, objective=args.objective)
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


def run_critical(cfg: AttackConfig, out: Path, attacker: str, episodes: int, settings: MaskSettings,
                 c1: int | None = None, c2: int | None = None, doses: bool = True) -> dict[str, Any]:
    """Train pi_M against ``attacker`` (any spec of :mod:`arcs.attackers`), then validate it."""
    from arcs.attackers import resolve_attacker
    from arcs.critical.lagrangian import DualState
    from arcs.critical.mask import train_mask
    from arcs.critical.perturbation import default_doses, validate_perturbation
    from arcs.reports.critical_report import write_critical_report
    from arcs.reports.plots import plot_dose_response, plot_mask
    from arcs.runs.folder import RunFolder
    from arcs.train.attacker_env import EnvSpec

    spec = EnvSpec(cfg.game, cfg.victim, "game", cfg.victim_stochastic, game_kwargs=dict(cfg.game_kwargs))
    game = spec.make_game()
    c1 = c1 if c1 is not None else game.critical_defaults.c1
    c2 = c2 if c2 is not None else game.critical_defaults.c2
    att = resolve_attacker(attacker, game, seed=cfg.seed)
    duals = DualState(c1=c1, c2=c2, normalised=settings.normalised_penalty, nu_max=settings.nu_max)
    folder = RunFolder.create(out, {**cfg.to_dict(), "command": "critical", "attacker": att.label,
                                    "c1": c1, "c2": c2, "episodes": episodes, "mask": settings.__dict__})
    res = train_mask(spec, att.single, duals, cfg.ppo, settings, seed=cfg.seed, log=folder.append_metrics,
                     tensorboard=str(folder.tensorboard))
    res.policy.save(str(folder.path / "mask"))
    table = validate_perturbation(spec, att.single, res.policy, episodes, seed=cfg.eval_seed,
                     doses=default_doses(c1, c2) if doses else None)
    summary = {"game": cfg.game, "victim": spec.victim or game.default_victim, "attacker": att.label,
               "seed": cfg.seed, "c1": c1, "c2": c2, "mask": res.summary(), "validation": table,
               "critical_beats_random": table["critical_beats_random"]}
    folder.write("critical.json", summary)
    title = f"{cfg.game}: mask against {att.label}"
    plot_mask(res.rows, folder.path / "mask_training.png", c1, c2, title)
    plot_dose_response(table["dose_response"], folder.path / "dose_response.png", c1, c2, title)
    write_critical_report(folder.path, summary)
    folder.set_status("finished")
    return summary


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
    console().print(t)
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
        console().print(d)


HANDLERS = {"critical": cmd_critical}
