"""``arcs harden``: fine-tune a victim against the attackers found, then attack it again (rounds)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arcs.commands.args import console, positive
from arcs.errors import ArcsError


def _mix(text: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, sep, value = part.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"bad mix entry {part!r}: give NAME=WEIGHT, e.g. attackers=0.7") from None
        if not sep:
            raise argparse.ArgumentTypeError(f"bad mix entry {part!r}: give NAME=WEIGHT")
    return out


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``harden`` subcommand to the ``arcs`` parser."""
    h = sub.add_parser("harden", help="fine-tune the victim against the attackers found, then attack it again")
    h.add_argument("--game", help="game (default sumo2d)")
    h.add_argument("--victim", help="the victim to harden: builtin:NAME, npz:PATH, sb3:PATH (a PPO model) or a "
                                    "feed-forward zoo: victim; default: the game's own")
    h.add_argument("--attackers", help="comma-separated run folders or attacker zips of the attacks found "
                                       "(required unless --resume)")
    h.add_argument("--steps", type=positive, help="victim fine-tuning steps per round (default 400000)")
    h.add_argument("--seed", type=int, default=0)
    h.add_argument("--rounds", type=positive, default=1, help="attack, harden, attack again: K rounds (default 1)")
    h.add_argument("--mix", type=_mix, help="opponent weights, e.g. attackers=0.7,zero=0.1,random=0.1,scripted=0.1 "
                                            "(the default); self=W adds self-play on a symmetric game (sumo2d, "
                                            "sumo-humans): the learning victim in the attacker's seat")
    h.add_argument("--reattack", default="same",
                   help="the attack run on each hardened victim: same (the first attacker run's method, config and "
                        "steps; default), a method name, or none")
    h.add_argument("--reattack-steps", type=positive, help="the re-attack's steps (default: the first attack's)")
    h.add_argument("--eval-episodes", type=positive, default=200)
    h.add_argument("--n-envs", type=positive, default=8, help="the victim's fine-tuning envs (default 8)")
    h.add_argument("--stochastic-victim", action=argparse.BooleanOptionalAction, default=None,
                   help="the victims sample their actions in the evaluations (default: as in the first attack)")
    h.add_argument("--out", type=Path, help="run folder (default runs/harden-GAME-seedS)")
    h.add_argument("--resume", action="store_true", help="continue the run in --out at the round it reached")
    return h


def _run(args: argparse.Namespace) -> int:
    from arcs.harden.learner import HardenPPO
    from arcs.harden.loop import DEFAULT_MIX, HardenSettings, run_harden

    if args.resume:
        if args.out is None:
            raise ArcsError("--resume needs --out DIR: the harden run folder to continue")
        summary = run_harden(None, args.out, resume=True)
    else:
        from arcs.games import make_game

        game = args.game or "sumo2d"
        if not args.attackers:
            raise ArcsError("arcs harden needs --attackers RUN[,RUN...]: the attacks whose attackers to resist")
        g = make_game(game)
        victim = args.victim or g.default_victim
        g.close()
        ppo = HardenPPO()
        if args.steps is not None and args.steps < ppo.n_steps * args.n_envs:
            ppo = HardenPPO(n_steps=max(16, args.steps // args.n_envs), batch_size=max(16, args.steps // args.n_envs))
        settings = HardenSettings(game, victim, [a.strip() for a in args.attackers.split(",") if a.strip()],
                                  args.steps or 400_000, seed=args.seed, rounds=args.rounds,
                                  mix=args.mix if args.mix is not None else dict(DEFAULT_MIX),
                                  reattack=None if args.reattack == "none" else args.reattack,
                                  reattack_steps=args.reattack_steps, eval_episodes=args.eval_episodes,
                                  n_envs=args.n_envs, ppo=ppo, victim_stochastic=args.stochastic_victim)
        out = args.out or Path("runs") / f"harden-{game}-seed{args.seed}"
        summary = run_harden(settings, out)
        args.out = out
    con = console()
    con.print(f"run folder: {args.out}  (report: {Path(args.out) / 'report.md'})")
    con.print(f"hardened victim: {summary['final_victim']}")
    return 0


HANDLERS = {"harden": _run}
