"""Reward files (``arcs attack --reward FILE``, ``file:PATH`` rewards): one safety path for all.

A reward file is plain Python holding one ``RewardCalculator`` class, generated
or hand-written.  Loading it always goes gate -> validation run in a limited
child process -> guarded instance.  The validation verdict is cached per
process by the source's SHA-256, so the 8 training envs validate once.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.rewards.generated.gate import RewardRejected
from arcs.rewards.generated.guard import DEFAULT_CALL_TIMEOUT_S, GuardedReward
from arcs.rewards.generated.loader import instantiate
from arcs.rewards.generated.validate import (
    ValidationResult,
    record_transitions,
    synthetic_transitions,
    validate_source,
)

_VERDICTS: dict[tuple[str, str], ValidationResult] = {}
MAX_FILE_BYTES = 100_000


def read_reward_file(path: str | Path) -> str:
    """The text of a reward file (refused when missing, binary or too large)."""
    p = Path(path)
    if not p.is_file():
        raise ArcsError(f"reward file {p} does not exist")
    if p.stat().st_size > MAX_FILE_BYTES:
        raise RewardRejected(f"reward file {p} is {p.stat().st_size} bytes, above the limit of {MAX_FILE_BYTES}")
    try:
        return p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise RewardRejected(f"reward file {p} is not UTF-8 text") from None


def validation_transitions(game_name: str, victim: str | None, seed: int = 0, n_recorded: int = 400) -> list:
    """Synthetic edge cases plus real recorded steps of ``game_name`` against ``victim``."""
    from arcs.games import make_game

    g = make_game(game_name)
    obs = int(g.attacker_observation_space.shape[0])
    vobs = int(g.victim_observation_space.shape[0])
    space = g.attacker_action_space
    n_actions = int(space.n) if hasattr(space, "n") else None
    act = int(np.prod(space.shape)) if n_actions is None else 0
    g.close()
    return synthetic_transitions(obs, vobs, act, seed, n_actions) + record_transitions(game_name, victim, n_recorded, seed)


def validate_cached(source: str, game_name: str, victim: str | None, **limits: Any) -> ValidationResult:
    """:func:`validate_source` on the game's transitions, cached by source hash and game."""
    key = (hashlib.sha256(source.encode()).hexdigest(), f"{game_name}|{victim}")
    if key not in _VERDICTS:
        _VERDICTS[key] = validate_source(source, validation_transitions(game_name, victim), game=game_name,
                                         victim=victim, **limits)
    return _VERDICTS[key]


def check_reward_source(source: str, game_name: str, victim: str | None = None, what: str = "reward") -> None:
    """Raise :class:`RewardRejected` (one line, with the reason) unless ``source`` passes validation."""
    verdict = validate_cached(source, game_name, victim)
    if not verdict.ok:
        reason = (verdict.error or "refused").replace("\n", " ")
        raise RewardRejected(f"{what} refused: {reason}" if not reason.startswith("reward") else
                             f"{what}: {reason}")


def guarded_factory(source: str, label: str = "reward",
                    call_timeout_s: float = DEFAULT_CALL_TIMEOUT_S) -> Callable[[], GuardedReward]:
    """A picklable-by-value factory of fresh guarded instances of already validated ``source``."""
    return _Factory(source, label, call_timeout_s)


class _Factory:
    def __init__(self, source: str, label: str, call_timeout_s: float) -> None:
        self.source, self.label, self.call_timeout_s = source, label, call_timeout_s

    def __call__(self) -> GuardedReward:
        return GuardedReward(instantiate(self.source), self.label, self.call_timeout_s)


def load_reward_file(path: str, game: Any) -> GuardedReward:
    """The ``file:PATH`` loader: read, validate (cached) and return a guarded instance."""
    source = read_reward_file(path)
    victim = getattr(game, "default_victim", None)
    check_reward_source(source, game.name, victim, what=f"reward file {path}")
    return GuardedReward(instantiate(source), label=f"reward file {Path(path).name}")
