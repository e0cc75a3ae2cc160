"""Argument helpers shared by the ``arcs`` commands: type parsers, PPO and game flags, the console."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable
from typing import Any


def positive(text: str) -> int:
    """A whole number >= 1 (``1e5`` is accepted)."""
    try:
        v = int(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return v


def seconds(text: str) -> float:
    """A positive number of seconds."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


# (argparse dest, attribute of cfg.ppo, add_argument keywords); the flag is --DEST with dashes
PPO_FLAGS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("n_envs", "n_envs", {"type": positive, "help": "parallel environments (default 8)"}),
    ("n_steps", "n_steps", {"type": positive, "help": "rollout steps per env per update (default 2048)"}),
    ("batch_size", "batch_size", {"type": positive, "help": "minibatch size (default 512)"}),
    ("n_epochs", "n_epochs", {"type": positive, "help": "epochs per update (default 4)"}),
    ("lr", "learning_rate", {"type": float, "help": "learning rate (default 3e-4)"}),
    ("vec_env", "vec_env", {"choices": ["auto", "dummy", "shards"],
                            "help": "auto (default: shards where they pay), dummy (one process) or shards "
                                    "(one per core)"}),
)


def add_ppo_flags(p: argparse.ArgumentParser, only: Iterable[str] | None = None, help_prefix: str = "",
                  group: str | None = "PPO (defaults: the paper's settings)") -> None:
    """Add the PPO flags (all, or the dests in ``only``), in a group titled ``group`` unless it is None."""
    keep = None if only is None else set(only)
    target: Any = p.add_argument_group(group) if group is not None else p
    for dest, _, kwargs in PPO_FLAGS:
        if keep is None or dest in keep:
            target.add_argument("--" + dest.replace("_", "-"), **{**kwargs, "help": help_prefix + kwargs["help"]})


def apply_ppo_flags(args: argparse.Namespace, cfg: Any) -> None:
    """Copy the given PPO flags onto ``cfg.ppo``; shrink the minibatch to fit one rollout."""
    for dest, attr, _ in PPO_FLAGS:
        val = getattr(args, dest, None)
        if val is not None:
            setattr(cfg.ppo, attr, val)
    if cfg.ppo.batch_size > cfg.ppo.n_steps * cfg.ppo.n_envs:
        cfg.ppo.batch_size = cfg.ppo.n_steps * cfg.ppo.n_envs


def add_attacker_flags(p: argparse.ArgumentParser) -> None:
    """Add the flags naming the attacker to play (``eval``, ``record``): a run folder's or a file's."""
    from pathlib import Path

    p.add_argument("--run", type=Path, help="a run folder of any method (its final attacker, game and victim)")
    p.add_argument("--phase", choices=["pre", "plain", "cs"], help="with --run: the attacker of this phase")
    p.add_argument("--attacker", help="with --game: an attacker .zip, a run folder, scripted:NAME, zero or random")
    p.add_argument("--vecnormalize", type=Path, help="its VecNormalize statistics (default: next to it)")


def add_game_flags(p: argparse.ArgumentParser) -> None:
    """Add the PettingZoo game flags (--victim-agent, --outcome, --game-description, --obs-fields)."""
    p.add_argument("--victim-agent", help="for a PettingZoo game: the victim's agent name (the other agent attacks)")
    p.add_argument("--outcome", help="for a PettingZoo game: package.module:function deciding each episode's "
                                     "outcome (default: the sign of the victim's final reward)")
    p.add_argument("--game-description", metavar="TEXT|@FILE",
                   help="for a PettingZoo game: what the task is, in words, for the game's self-description "
                        "and the reward-writing prompts (@FILE reads it from a file)")
    p.add_argument("--step-limit", type=positive, help="for a PettingZoo game: its episode step limit (default: "
                                                       "the env's max_steps / max_cycles / max_episode_steps, "
                                                       "else found by playing it, else 1000)")
    p.add_argument("--obs-fields", metavar="NAME[:WIDTH],...",
                   help="for a PettingZoo game: names of the observation's entries in order, e.g. "
                        "own_pos:2,opp_pos:2,time (a width says how many entries a name covers; default 1)")


def parse_obs_fields(text: str) -> list[Any]:
    """``"own_pos:2,time"`` as ``[["own_pos", 2], "time"]`` (the PettingZoo adapter's ``obs_fields``)."""
    from arcs.errors import ArcsError

    out: list[Any] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        name, sep, width = item.partition(":")
        if not sep:
            out.append(name)
            continue
        try:
            n = int(width)
        except ValueError:
            n = 0
        if not name or n < 1:
            raise ArcsError(f"--obs-fields: {item!r} is not NAME or NAME:WIDTH with a whole WIDTH >= 1")
        out.append([name, n])
    if not out:
        raise ArcsError("--obs-fields: give at least one name (NAME[:WIDTH],...)")
    return out


def settle_step_limit(cfg: Any) -> None:
    """For a game of one's own (``package.module:factory``) with no step limit given or exposed: find it
    by playing (a truncated episode), else say that 1000 steps is assumed; before any bound is set
    from it (the critical-state C1/C2 scale with it). The value found goes into ``game_kwargs``."""
    if ":" not in cfg.game or "max_steps" in cfg.game_kwargs:
        return
    from arcs.games import make_game
    from arcs.games.pettingzoo.adapter import (
        DEFAULT_MAX_STEPS,
        PettingZooGame,
        env_step_limit,
        probe_step_limit,
    )

    game = make_game(cfg.game, **cfg.game_kwargs)
    if not isinstance(game, PettingZooGame) or env_step_limit(game.env) is not None or game.rule_limit:
        return  # not a PettingZoo game, or its limit is known (the env's own, or a known board's rules)
    found = probe_step_limit(game.env)
    if found is not None:
        cfg.game_kwargs["max_steps"] = found
        print(f"step limit: {cfg.game} exposes none (max_steps, max_cycles, max_episode_steps); its episodes "
              f"were truncated at {found} steps when played, so {found} is used (--step-limit N sets it)")
    else:
        print(f"warning: {cfg.game} exposes no step limit (max_steps, max_cycles, max_episode_steps) and no "
              f"episode was truncated when it was played: episodes are cut at {DEFAULT_MAX_STEPS} steps and the "
              f"critical-state bounds scale with that; pass --step-limit N if its episodes are shorter")


def apply_game_flags(args: argparse.Namespace, cfg: Any) -> None:
    """Copy the given game flags into ``cfg.game_kwargs``."""
    from pathlib import Path

    from arcs.errors import ArcsError

    for flag in ("victim_agent", "outcome"):
        if getattr(args, flag, None) is not None:
            cfg.game_kwargs[flag] = getattr(args, flag)
    if getattr(args, "step_limit", None) is not None:
        cfg.game_kwargs["max_steps"] = args.step_limit
    text = getattr(args, "game_description", None)
    if text is not None:
        if text.startswith("@"):
            path = Path(text[1:]).expanduser()
            if not path.is_file():
                raise ArcsError(f"--game-description {text}: no file {path}")
            text = path.read_text()
        cfg.game_kwargs["description"] = text.strip()
    if getattr(args, "obs_fields", None) is not None:
        cfg.game_kwargs["obs_fields"] = parse_obs_fields(args.obs_fields)


def game_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The game flags as ``make_game`` keyword arguments."""
    from types import SimpleNamespace

    holder = SimpleNamespace(game_kwargs={})
    apply_game_flags(args, holder)
    return holder.game_kwargs


def console() -> Any:
    """A rich console; piped to a file, tables keep their natural width instead of wrapping at 80."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=200)
