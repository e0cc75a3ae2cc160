"""``arcs record``: record episodes of an attacker against its victim to MP4 or GIF."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arcs.commands.args import add_attacker_flags, add_game_flags, positive
from arcs.commands.evaluate import attacker_source
from arcs.errors import ArcsError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``record`` subcommand to the ``arcs`` parser."""
    r = sub.add_parser("record", help="record episodes of an attacker against its victim to MP4 or GIF")
    add_attacker_flags(r)
    r.add_argument("--opponent", help="drive the attacker's seat with this policy spec instead "
                                      "(e.g. zoo:... for zoo-vs-zoo, zero, random)")
    r.add_argument("--game", help="game (default: the run's)")
    add_game_flags(r)
    r.add_argument("--victim", help="victim (default: the run's, or the game's own)")
    r.add_argument("--episodes", type=positive, default=1)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--fps", type=positive, default=20)
    r.add_argument("--max-steps", type=positive, help="cut each episode after this many steps")
    r.add_argument("--out", type=Path, required=True, help="video file: .mp4 or .gif")
    return r


def cmd_record(args: argparse.Namespace) -> int:
    """Play the episodes and write the video; print each episode's outcome."""
    from arcs.evaluation.record import record, victim_as_attacker
    from arcs.evaluation.references import reference_policy, reference_spec, references_for
    from arcs.methods.training import env_spec

    cfg, attacker = attacker_source(args)
    spec = env_spec(cfg, "game")
    if args.opponent is not None and args.opponent in references_for(spec.make_game()):
        spec = reference_spec(args.opponent, spec)  # e.g. the benign car: the game drives it
        policy = reference_policy(args.opponent, spec, args.seed)
    elif args.opponent is not None:
        policy = victim_as_attacker(args.opponent, spec, args.seed)
    elif attacker is not None:
        policy = attacker.batch
    else:
        raise ArcsError("nothing plays the attacker's seat: give --run, --attacker or --opponent")
    info = record(spec, policy, args.out, args.episodes, args.seed, args.fps, args.max_steps)
    for ep in info["episodes"]:
        print(f"episode {ep['episode']}: {ep['outcome']} ({ep['reason']}) after {ep['length']} steps")
    print(f"wrote {info['frames']} frames to {info['path']}")
    return 0


HANDLERS = {"record": cmd_record}
