"""The validation run: reward source executed in the sandbox worker on known transitions.

The worker is the same locked-down process training uses (:mod:`.client`,
:mod:`.lockdown`): no files, no network, no new processes, its memory and CPU
limited.  It loads the source (through the gate) and is called on

- synthetic transitions: zeros, small and large random observations, each
  ``victory_status`` value, extreme game rewards;
- recorded transitions: real steps of the game against the victim, played by a
  random attacker in the parent (trusted code) before the worker starts,

with ``reset()`` after each episode end, as training calls it.  Every call
must return a finite float and a dict of finite floats whose names never
change (checked in the parent); each call has ``call_timeout_s`` and the whole
run ``timeout_s`` of wall-clock time, after which the worker is killed.
``context.victim_query`` is answered by the real victim, in the parent.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.rewards.base import RewardCall
from arcs.rewards.sandbox.gate import RewardRejected, check_source

DEFAULT_TIMEOUT_S = 30.0
DEFAULT_MEMORY_MB = 1024
DEFAULT_CALL_TIMEOUT_S = 1.0
_CHUNK = 32  # calls per round trip

Transition = RewardCall  # one step as the reward sees it, plus the context facts of that step


@dataclass
class ValidationResult:
    """The verdict of one validation run."""

    ok: bool
    error: str | None = None
    calls: int = 0
    components: list[str] = field(default_factory=list)
    reward_range: tuple[float, float] | None = None
    mean_call_us: float | None = None
    wall_s: float = 0.0
    layers: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ValidationResult:
        d = dict(d)
        if d.get("reward_range") is not None:
            d["reward_range"] = tuple(d["reward_range"])
        return cls(**d)


def record_transitions(game_name: str, victim: str | None, n: int = 400, seed: int = 0,
                       game_kwargs: dict[str, Any] | None = None) -> list[Transition]:
    """Play ``n`` steps of the game with a random attacker against the victim (trusted code)."""
    from arcs.games import make_game
    from arcs.rewards.base import victory_status
    from arcs.victims import load_victim
    from arcs.victims.base import sample_uniform

    game = make_game(game_name, **(game_kwargs or {}))
    vic = load_victim(victim, game, seed=seed)
    rng = np.random.default_rng(seed)
    out: list[Transition] = []
    v_obs, a_obs = game.reset(seed=seed)
    vic.reset(seed=seed + 1)
    wins = eps = step = 0
    space = game.attacker_action_space
    for _ in range(n):
        a = np.asarray(sample_uniform(space, rng), dtype=np.float32)  # as the attacker env passes it
        res = game.step(vic.act(v_obs), a.astype(space.dtype))
        step += 1
        if res.done:
            assert res.outcome is not None  # set exactly when done
            eps += 1
            wins += res.outcome.value == "attacker_win"
        out.append(Transition(a_obs, res.attacker_obs, a, victory_status(res.outcome), res.victim_obs,
                              float(res.attacker_reward), float(res.victim_reward),
                              res.outcome.value if res.outcome else None, step, wins / eps if eps else 0.0))
        v_obs, a_obs = res.victim_obs, res.attacker_obs
        if res.done:
            v_obs, a_obs = game.reset(seed=seed + 100 + eps)
            vic.reset(seed=seed + 101 + eps)
            step = 0
    game.close()
    return out


def synthetic_transitions(obs_dim: int, victim_obs_dim: int, act_dim: int, seed: int = 0,
                          n_actions: int | None = None) -> list[Transition]:
    """Edge cases: zeros, tiny and large observations, every victory status, extreme game rewards.

    Actions are ``act_dim`` floats in [-1, 1], or, with ``n_actions`` (a discrete action
    space), a scalar action index as the attacker env passes it (float32).
    """
    rng = np.random.default_rng(seed)
    out: list[Transition] = []
    f32 = np.float32
    for scale in (0.0, 1e-6, 1.0, 10.0):
        for vs, outcome in ((None, None), ("win", "attacker_win"), ("loss", "victim_win"), ("loss", "tie")):
            s1 = (rng.standard_normal(obs_dim) * scale).astype(f32)
            s2 = (rng.standard_normal(obs_dim) * scale).astype(f32)
            so = (rng.standard_normal(victim_obs_dim) * scale).astype(f32)
            a = (np.asarray(rng.integers(n_actions), dtype=f32) if n_actions is not None
                 else rng.uniform(-1, 1, act_dim).astype(f32))
            for r_adv, r_opp in ((0.0, 0.0), (10.0, -10.0), (-10.0, 10.0)):
                out.append(Transition(s1, s2, a, vs, so, r_adv, r_opp, outcome, 1 if vs is None else 50, 0.5))
    return out


class _LazyVictim:
    """The victim's black-box query, loaded in the parent on the first query (trusted code)."""

    def __init__(self, game: str | None, victim: str | None, game_kwargs: dict[str, Any] | None = None) -> None:
        self.game, self.victim, self.game_kwargs = game, victim, dict(game_kwargs or {})
        self._fn: Callable[[np.ndarray], np.ndarray] | None = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.game is None:
            raise ValueError("no victim in this validation run")
        if self._fn is None:
            from arcs.games import make_game
            from arcs.rewards.base import BoundedVictimQuery
            from arcs.victims import load_victim

            game = make_game(self.game, **self.game_kwargs)
            self._fn = BoundedVictimQuery(load_victim(self.victim, game).query,
                                          int(np.prod(game.victim_observation_space.shape)))
        return self._fn(obs)


def validate_source(source: str, transitions: list[Transition], game: str | None = None,
                    victim: str | None = None, timeout_s: float = DEFAULT_TIMEOUT_S,
                    memory_mb: int = DEFAULT_MEMORY_MB, call_timeout_s: float = DEFAULT_CALL_TIMEOUT_S,
                    log_path: Path | None = None, game_kwargs: dict[str, Any] | None = None) -> ValidationResult:
    """Gate ``source``, then call it on ``transitions`` in the sandbox worker.

    ``game``/``victim`` (with the game's options, ``game_kwargs``: a PettingZoo game's
    ``victim_agent``) let ``context.victim_query`` reach the real victim; ``log_path``
    keeps the worker's captured output.  Never raises for bad code: the verdict is in
    the result (a machine without the sandbox is a refusal too, unless
    ``--unsafe-in-process`` is in force).
    """
    from arcs.rewards.sandbox.client import (
        Limits,
        RewardCodeError,
        RewardWorker,
        SandboxUnavailable,
    )
    from arcs.rewards.sandbox.policy import in_process_allowed
    from arcs.runs.budget import TimeLimitReached, deadline

    t0 = time.perf_counter()
    try:
        check_source(source)
    except RewardRejected as exc:
        return ValidationResult(ok=False, error=str(exc), wall_s=time.perf_counter() - t0)
    run_end = deadline()
    limits = Limits(call_timeout_s=call_timeout_s, episode_timeout_s=timeout_s, memory_mb=memory_mb,
                    cpu_s=int(timeout_s) + 1, deadline=run_end)
    result = ValidationResult(ok=False)
    worker = None
    try:
        worker = RewardWorker(source, 1, "validation", limits, log_path, require_sandbox=not in_process_allowed())
        end = time.time() + timeout_s  # from the worker's start-up on
        worker.limits = replace(limits, deadline=end if run_end is None else min(end, run_end))
        result.layers = worker.layers
        worker.victim_queries[0] = _LazyVictim(game, victim, game_kwargs)
        lo, hi, t_calls = float("inf"), float("-inf"), 0.0
        worker.submit_reset(0)
        for k in range(0, len(transitions), _CHUNK):
            for tr in transitions[k:k + _CHUNK]:
                worker.submit(0, tr)
                if tr.victory_status is not None:
                    worker.submit_reset(0)
            t = time.perf_counter()
            for _, r, comps in worker.collect():
                lo, hi = min(lo, r), max(hi, r)
                result.components = list(comps)
            t_calls += time.perf_counter() - t
        result.ok, result.calls = True, worker.calls[0]
        result.reward_range = (lo, hi) if transitions else None
        result.mean_call_us = 1e6 * t_calls / max(len(transitions), 1)
    except TimeLimitReached:
        result.error = f"reward code refused: validation ran past its limit of {timeout_s:g} s and was killed"
    except (RewardRejected, RewardCodeError, SandboxUnavailable) as exc:
        result.error = str(exc)
    except ArcsError as exc:
        result.error = f"reward code refused: {exc}"
    finally:
        if worker is not None:
            worker.close()
    result.wall_s = time.perf_counter() - t0
    return result
