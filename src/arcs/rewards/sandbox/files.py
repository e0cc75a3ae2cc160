"""Reward files (``arcs attack --reward FILE``, ``file:PATH`` rewards) and generated sources: one safety path.

A reward file is plain Python holding one ``RewardCalculator`` class, generated
or hand-written.  Loading it always goes gate -> validation run in the sandbox
worker -> training with the code in the sandbox worker (:class:`GeneratedRewards`).
The validation verdict is cached per process by the source's SHA-256.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.rewards.sandbox.client import Limits, RewardWorker, WorkerReward, WorkerSlot
from arcs.rewards.sandbox.gate import RewardRejected
from arcs.rewards.sandbox.policy import in_process_allowed
from arcs.rewards.sandbox.validate import (
    ValidationResult,
    record_transitions,
    synthetic_transitions,
    validate_source,
)

_VERDICTS: dict[tuple[str, str], ValidationResult] = {}
MAX_FILE_BYTES = 100_000
WORKER_LOG = "reward_worker.log"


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


def validation_transitions(game_name: str, victim: str | None, seed: int = 0, n_recorded: int = 400,
                           game_kwargs: dict[str, Any] | None = None) -> list:
    """Synthetic edge cases plus real recorded steps of ``game_name`` (with its options ``game_kwargs``)
    against ``victim``."""
    from arcs.games import make_game

    g = make_game(game_name, **(game_kwargs or {}))
    obs = int(g.attacker_observation_space.shape[0])
    vobs = int(g.victim_observation_space.shape[0])
    space = g.attacker_action_space
    n_actions = int(space.n) if hasattr(space, "n") else None
    if n_actions is None:
        assert space.shape is not None, f"{space} has no shape"
        act = int(np.prod(space.shape))
    else:
        act = 0
    g.close()
    return synthetic_transitions(obs, vobs, act, seed, n_actions) + \
        record_transitions(game_name, victim, n_recorded, seed, game_kwargs=game_kwargs)


def validate_cached(source: str, game_name: str, victim: str | None, game_kwargs: dict[str, Any] | None = None,
                    **limits: Any) -> ValidationResult:
    """:func:`validate_source` on the game's transitions (the game made with ``game_kwargs``), cached by
    source hash and game."""
    kw = dict(game_kwargs or {})
    key = (hashlib.sha256(source.encode()).hexdigest(),
           f"{game_name}|{sorted(kw.items())!r}|{victim}|{in_process_allowed()}")
    if key not in _VERDICTS:
        _VERDICTS[key] = validate_source(source, validation_transitions(game_name, victim, game_kwargs=kw),
                                         game=game_name, victim=victim, game_kwargs=kw, **limits)
    return _VERDICTS[key]


def check_reward_source(source: str, game_name: str, victim: str | None = None, what: str = "reward",
                        game_kwargs: dict[str, Any] | None = None) -> None:
    """Raise :class:`RewardRejected` (one line, with the reason) unless ``source`` passes validation."""
    verdict = validate_cached(source, game_name, victim, game_kwargs)
    if not verdict.ok:
        reason = (verdict.error or "refused").replace("\n", " ")
        raise RewardRejected(f"{what} refused: {reason}" if not reason.startswith("reward") else
                             f"{what}: {reason}")


class GeneratedRewards:
    """The rewards of one (validated) generated source for training: a picklable reward factory.

    A vector env asks :meth:`vec_env` for one sandbox worker computing every env's
    reward (``batched``); calling the factory gives one env's reward: its own sandbox
    worker, or, under ``--unsafe-in-process``, the code in this process behind the
    in-process guard.  The run's ``--time-limit`` in force when a worker starts bounds it.
    """

    def __init__(self, source: str, label: str = "reward", call_timeout_s: float = Limits().call_timeout_s,
                 log_dir: Path | None = None, defer: bool = True) -> None:
        self.source, self.label, self.call_timeout_s, self.log_dir = source, label, call_timeout_s, log_dir
        self.defer = defer  # a vector env takes each rollout's rewards at its end (see .vec)
        self.unsafe = in_process_allowed()
        self.limits = Limits(call_timeout_s=call_timeout_s)

    def _worker_limits(self) -> Limits:
        """The limits of a worker starting now: the run's ``--time-limit`` deadline in force now."""
        from arcs.runs.budget import deadline

        return replace(self.limits, deadline=deadline())

    @property
    def batched(self) -> bool:
        return not self.unsafe

    def _log(self, name: str) -> Path | None:
        return self.log_dir / name if self.log_dir is not None else None

    def __call__(self) -> Any:
        if self.unsafe:
            from arcs.rewards.sandbox.guard import GuardedReward
            from arcs.rewards.sandbox.loader import instantiate

            return GuardedReward(instantiate(self.source), self.label, self.call_timeout_s, self.limits.episode_timeout_s)
        return WorkerReward(self.source, self.label, self._worker_limits(),
                            self._log(f"reward_worker_{os.getpid()}.log"))

    def vec_env(self, build: Callable[[list[Any]], Any], n: int, log_dir: Path | None = None, shard: int = 0) -> Any:
        """``build(rewards)`` (a vector env of ``n`` envs) around one worker, wrapped to collect its results
        (``shard``: which shard of a :class:`~arcs.train.shards.ShardedVecEnv` it is, naming its log)."""
        from arcs.rewards.sandbox.vec import BatchedRewardVecEnv

        log_dir = log_dir or self.log_dir
        worker = RewardWorker(self.source, n, self.label, self._worker_limits(),
                              log_dir / (WORKER_LOG if shard == 0 else f"reward_worker_shard{shard}.log")
                              if log_dir is not None else None)
        try:
            venv = build([WorkerSlot(worker, i) for i in range(n)])
        except BaseException:
            worker.close()
            raise
        return BatchedRewardVecEnv(venv, worker, defer=self.defer)
