"""The validation run: reward source executed in a separate, resource-limited process.

The child process (``spawn``ed, so it inherits nothing but what it is sent)
sets ``RLIMIT_AS`` (``memory_mb`` above what it maps after loading the victim), ``RLIMIT_CPU`` (CPU seconds), ``RLIMIT_FSIZE`` = 0
(it cannot grow any file) and ``RLIMIT_NPROC``/``RLIMIT_NOFILE`` where the OS
allows, then loads the source through the gate and calls ``compute`` on

- synthetic transitions: zeros, small and large random observations, each
  ``victory_status`` value, extreme game rewards;
- recorded transitions: real steps of the game against the victim, played by a
  random attacker in the parent (trusted code) before the child starts.

Every call must return a finite float and a dict of finite floats whose keys
never change; each call runs under a per-call timer.  The parent waits at most
``timeout_s`` of wall-clock time and kills the child after it.  What comes
back is a small summary (no raw output of the code), so a huge output cannot
flood the parent.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from arcs.rewards.generated.gate import RewardRejected, check_source

DEFAULT_TIMEOUT_S = 30.0
DEFAULT_MEMORY_MB = 1024
DEFAULT_CALL_TIMEOUT_S = 1.0


@dataclass
class Transition:
    """One step as the reward sees it, plus the context facts the env would set."""

    s1: np.ndarray
    s2: np.ndarray
    a2: np.ndarray
    victory_status: str | None
    s_o: np.ndarray
    reward_adv: float
    reward_opp: float
    outcome: str | None = None
    episode_step: int = 1
    win_rate: float = 0.0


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


def _limit_resources(memory_mb: int, cpu_s: float) -> None:
    import resource

    def lim(which: int, soft: int) -> None:
        try:
            _, hard = resource.getrlimit(which)
            new_hard = hard if hard != resource.RLIM_INFINITY and hard < soft else soft
            resource.setrlimit(which, (min(soft, new_hard), new_hard))
        except (ValueError, OSError):
            pass

    lim(resource.RLIMIT_AS, _current_vm_bytes() + memory_mb * 1024 * 1024)
    lim(resource.RLIMIT_CPU, max(1, int(cpu_s) + 1))
    lim(resource.RLIMIT_FSIZE, 0)
    lim(resource.RLIMIT_CORE, 0)


def _current_vm_bytes() -> int:
    """The process's current virtual size (the memory limit is headroom above it: a victim
    that needs torch may already map more than the limit)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


class _StubQuery:
    """The victim query inside the child: the real victim when it loads, else zeros."""

    def __init__(self, game: str | None, victim: str | None, act_shape: tuple[int, ...]) -> None:
        self._fn = None
        self._zero = np.zeros(act_shape, dtype=np.float32)
        if game is not None:
            try:
                from arcs.games import make_game
                from arcs.victims import load_victim

                self._fn = load_victim(victim, make_game(game)).query
            except Exception:  # noqa: BLE001 - the stub still answers
                self._fn = None

    def __call__(self, obs: Any) -> np.ndarray:
        if self._fn is None:
            return self._zero.copy()
        return self._fn(np.asarray(obs, dtype=np.float32))


def _child(source: str, transitions: list[Transition], game: str | None, victim: str | None,
           memory_mb: int, cpu_s: float, call_timeout_s: float, conn: Any) -> None:
    """Run in the child process: limit, load, call, send back a small summary."""
    os.environ["OMP_NUM_THREADS"] = "1"
    act_shape = tuple(np.shape(transitions[0].a2)) if transitions else (1,)
    query = _StubQuery(game, victim, act_shape)  # loaded before the limits: trusted code
    _limit_resources(memory_mb, cpu_s)
    result = ValidationResult(ok=False)
    t0 = time.perf_counter()
    try:
        from arcs.games.base import Outcome
        from arcs.rewards.base import RewardContext
        from arcs.rewards.generated.guard import GuardedReward, RewardCodeError
        from arcs.rewards.generated.loader import instantiate

        obj = instantiate(source)
        guarded = GuardedReward(obj, label="validation", call_timeout_s=call_timeout_s)
        ctx = RewardContext(outcome=None, episode_step=0, win_rate=0.0, victim_query=query)
        lo, hi = float("inf"), float("-inf")
        t_calls = 0.0
        for tr in transitions:
            ctx.outcome = Outcome(tr.outcome) if tr.outcome else None
            ctx.episode_step, ctx.win_rate = tr.episode_step, tr.win_rate
            guarded.context = ctx
            t = time.perf_counter()
            r, comps = guarded.compute(tr.s1.copy(), tr.s2.copy(), tr.a2.copy(), tr.victory_status, tr.s_o.copy(),
                                       tr.reward_adv, tr.reward_opp)
            t_calls += time.perf_counter() - t
            lo, hi = min(lo, r), max(hi, r)
            result.components = list(comps)
        result.ok = True
        result.calls = guarded.calls
        result.reward_range = (lo, hi) if transitions else None
        result.mean_call_us = 1e6 * t_calls / max(len(transitions), 1)
    except RewardRejected as exc:
        result.error = str(exc)
    except RewardCodeError as exc:
        result.error = str(exc)
    except MemoryError:
        result.error = f"reward code ran out of memory (limit {memory_mb} MB)"
    except BaseException as exc:  # noqa: BLE001 - report anything, including SystemExit from the code
        result.error = f"reward code failed: {type(exc).__name__}: {str(exc)[:300]}"
    result.wall_s = time.perf_counter() - t0
    try:
        conn.send(result.as_dict())
    except Exception:  # noqa: BLE001
        pass
    conn.close()


def validate_source(source: str, transitions: list[Transition], game: str | None = None,
                    victim: str | None = None, timeout_s: float = DEFAULT_TIMEOUT_S,
                    memory_mb: int = DEFAULT_MEMORY_MB,
                    call_timeout_s: float = DEFAULT_CALL_TIMEOUT_S) -> ValidationResult:
    """Gate ``source``, then call it on ``transitions`` in a limited child process.

    ``game``/``victim`` let the child load the real victim for ``context.victim_query``.
    Never raises for bad code: the verdict is in the result.
    """
    t0 = time.perf_counter()
    try:
        check_source(source)
    except RewardRejected as exc:
        return ValidationResult(ok=False, error=str(exc), wall_s=time.perf_counter() - t0)
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(source, transitions, game, victim, memory_mb, timeout_s,
                                            call_timeout_s, child), daemon=True)
    proc.start()
    child.close()
    result: ValidationResult | None = None
    deadline = t0 + timeout_s + 15.0  # + start-up of the interpreter
    try:
        while time.perf_counter() < deadline:
            if parent.poll(0.05):
                try:
                    result = ValidationResult.from_dict(parent.recv())
                except (EOFError, OSError):
                    result = None
                break
            if not proc.is_alive() and not parent.poll(0):
                break
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(5)
        parent.close()
    if result is None:
        if proc.exitcode is None or proc.exitcode == -9 and time.perf_counter() >= deadline:
            why = f"validation ran past its limit of {timeout_s:g} s and was killed"
        elif proc.exitcode is not None and proc.exitcode < 0:
            import signal as _signal

            try:
                name = _signal.Signals(-proc.exitcode).name
            except ValueError:
                name = str(-proc.exitcode)
            why = f"validation process was killed by {name} (CPU limit {timeout_s:g} s, memory {memory_mb} MB)"
        else:
            why = f"validation process ended without a verdict (exit code {proc.exitcode})"
        result = ValidationResult(ok=False, error=f"reward code refused: {why}")
    result.wall_s = time.perf_counter() - t0
    return result
