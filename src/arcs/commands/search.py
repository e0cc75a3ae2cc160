"""``arcs search``: the reward search from the command line."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arcs.commands.args import add_ppo_flags, apply_ppo_flags, positive, seconds


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``search`` subcommand to the ``arcs`` parser."""
    s = sub.add_parser("search", help="search for an adversarial reward (LLM reward iteration)")
    s.add_argument("--game", help="game name (default sumo2d)")
    s.add_argument("--victim", help="victim spec (default: the game's own)")
    s.add_argument("--llm", help="offline (default; not an LLM) | openai:MODEL | replay:RUN_DIR")
    s.add_argument("--rounds", type=positive, help="reward rounds N_reward (default 4)")
    s.add_argument("--candidates", type=positive, help="candidates per round N_cand (default 4)")
    s.add_argument("--steps", type=positive, help="training steps of each candidate (default 200000)")
    s.add_argument("--seed", type=int, help="seed (default 0)")
    s.add_argument("--out", type=Path, required=True, help="search folder (transcripts, selected_reward.py)")
    s.add_argument("--workers", type=positive, help="candidates trained at once (default 1)")
    s.add_argument("--executor", choices=["local", "ray"], help="local process pool (default) or Ray")
    s.add_argument("--ray-address", help="Ray cluster to connect to (default: start a local instance)")
    s.add_argument("--resume", action="store_true", help="continue the search in --out where it stopped")
    s.add_argument("--chain", action="store_true", default=None,
                   help="each round's candidates continue the incumbent's attacker instead of fresh ones")
    s.add_argument("--config", type=Path, help="YAML/JSON file of search settings (flags override it)")
    s.add_argument("--base-url", help="OpenAI-compatible server URL (default: OPENAI_BASE_URL or OpenAI)")
    add_ppo_flags(s, only=("n_envs", "n_steps", "batch_size"), help_prefix="PPO ", group=None)
    s.add_argument("--time-limit", type=seconds, help="wall-clock budget of each candidate's training in "
                                                      "seconds (default 3600); past it the candidate fails")
    s.add_argument("--unsafe-in-process", action="store_true",
                   help="run generated reward code without the OS sandbox (only where the machine has none)")
    return s


def build_config(args: argparse.Namespace) -> Any:
    """The :class:`~arcs.search.config.SearchConfig` from a config file and the flags."""
    from arcs.config import load_config_file
    from arcs.search.config import SearchConfig

    cfg = SearchConfig.from_dict(load_config_file(args.config)) if args.config else SearchConfig()
    for flag in ("game", "victim", "llm", "rounds", "candidates", "steps", "seed", "workers", "executor",
                 "ray_address", "chain"):
        val = getattr(args, flag, None)
        if val is not None:
            setattr(cfg, flag, val)
    if args.base_url:
        cfg.llm_settings.base_url = args.base_url
    if getattr(args, "time_limit", None) is not None:
        cfg.candidate_timeout_s = args.time_limit
    if getattr(args, "unsafe_in_process", False):
        cfg.unsafe_in_process = True
    apply_ppo_flags(args, cfg)
    return cfg


def cmd_search(args: argparse.Namespace) -> int:
    """Run (or resume) the search; print where the selected reward is."""
    from arcs.rewards.sandbox import UNSAFE_NOTE, unsafe_in_process
    from arcs.search.loop import run_search

    cfg = build_config(args)
    with unsafe_in_process(cfg.unsafe_in_process):
        result = run_search(cfg, args.out, resume=args.resume)
    if cfg.unsafe_in_process:
        print(f"warning: {UNSAFE_NOTE}")
    sel = result.summary["selected"]
    usage = result.summary["usage"]
    print(f"selected: {sel['label']} (final win rate {sel['final_win_rate']})")
    print(f"reward file: {result.selected}")
    print(f"backend calls recorded: {usage['calls']} (network calls {usage['network_calls']}, "
          f"tokens {usage['total_tokens']})")
    print(f"train on it: arcs attack --game {cfg.game} --reward {result.selected} --steps N")
    return 0


HANDLERS = {"search": cmd_search}
