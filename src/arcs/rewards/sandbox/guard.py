"""The in-process guard: generated reward code in the trainer's own process (``--unsafe-in-process`` only).

This is *not* a security boundary (Python cannot be sandboxed from inside
itself); it is what runs when the user asked for no OS boundary.  Every
``compute`` and ``reset`` call runs under a wall-clock timer
(``signal.setitimer``, main thread only), the calls of one episode under a
total, and every result goes through :func:`.output.check_output`.  Any
exception, ``BaseException`` included (``SystemExit``, ``KeyboardInterrupt``),
a call over its limit or a bad value raises :class:`RewardCodeError`.  A hang
inside one C call cannot be interrupted here; only the sandbox worker's
SIGKILL can stop that.
"""

from __future__ import annotations

import signal
import threading
import time
from typing import Any

from arcs.rewards.sandbox.client import Limits, RewardCodeError
from arcs.rewards.sandbox.loader import short
from arcs.rewards.sandbox.output import (
    MAX_MAGNITUDE,
    RewardOutputError,
    check_output,
    drop_restated_total,
)
from arcs.rewards.sandbox.text import quote

DEFAULT_CALL_TIMEOUT_S = Limits().call_timeout_s


class RewardTimeout(BaseException):
    """One call ran past its time limit (raised by the timer signal)."""


def _on_alarm(signum: int, frame: Any) -> None:
    raise RewardTimeout()


class GuardedReward:
    """A reward object whose every call is time-limited and checked (in-process).

    ``label`` names the candidate in error messages.  ``context`` is passed
    through to the wrapped object (the environment sets it before each call).
    """

    def __init__(self, inner: Any, label: str = "reward", call_timeout_s: float = DEFAULT_CALL_TIMEOUT_S,
                 episode_timeout_s: float = Limits().episode_timeout_s) -> None:
        self._inner = inner
        self._compute = inner.compute
        self.label = label
        self.call_timeout_s = float(call_timeout_s)
        self.episode_timeout_s = float(episode_timeout_s)
        self.calls = 0
        self._episode_s = 0.0
        self._keys: tuple[str, ...] | None = None
        self._timer = threading.current_thread() is threading.main_thread() and self.call_timeout_s > 0
        self._old_handler: Any = None
        self._installed = False

    @property
    def context(self) -> Any:
        return getattr(self._inner, "context", None)

    @context.setter
    def context(self, ctx: Any) -> None:
        try:
            self._inner.context = ctx
        except BaseException as exc:  # noqa: BLE001 - untrusted object
            raise RewardCodeError(f"{self.label}: cannot set the reward context: {short(exc)}") from None

    def _call(self, fn: Any, args: tuple, what: str) -> Any:
        t0 = time.perf_counter()
        limit = min(self.call_timeout_s, max(self.episode_timeout_s - self._episode_s, 1e-3))
        try:
            if self._timer:
                if not self._installed:
                    self._old_handler = signal.signal(signal.SIGALRM, _on_alarm)
                    self._installed = True
                signal.setitimer(signal.ITIMER_REAL, limit)
                try:
                    return fn(*args)
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
            return fn(*args)
        except RewardTimeout:
            per = "per call" if limit == self.call_timeout_s else f"{self.episode_timeout_s:g} s per episode"
            raise RewardCodeError(f"{self.label}: {what} ran past its limit of {limit:g} s ({per})") from None
        except MemoryError:
            raise RewardCodeError(f"{self.label}: {what} ran out of memory") from None
        except BaseException as exc:  # noqa: BLE001 - SystemExit, KeyboardInterrupt and all: the candidate fails
            raise RewardCodeError(f"{self.label}: {what} raised {quote(f'{type(exc).__name__}: {short(exc)}')}") from None
        finally:
            self._episode_s += time.perf_counter() - t0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        self.calls += 1
        what = f"compute call {self.calls}"
        out = self._call(self._compute, (s1, s2, a2, victory_status, s_o, reward_adv, reward_opp), what)
        # fast path: a float and a dict of floats, bounded, under the first call's keys
        if type(out) is tuple and len(out) == 2 and self._keys is not None:
            r, comps = out
            if type(r) is float and -MAX_MAGNITUDE <= r <= MAX_MAGNITUDE and type(comps) is dict \
                    and tuple(comps) == self._keys \
                    and all(type(v) is float and -MAX_MAGNITUDE <= v <= MAX_MAGNITUDE for v in comps.values()):
                return self._restated(r, comps, what)
        try:
            r, comps = check_output(out, self._keys)
        except RewardOutputError as exc:
            raise RewardCodeError(f"{self.label}: {what} returned a bad value: {quote(exc, 400)}") from None
        if self._keys is None:
            self._keys = tuple(comps)
        return self._restated(r, comps, what)

    def _restated(self, r: float, comps: dict[str, float], what: str) -> tuple[float, dict[str, float]]:
        try:
            return r, drop_restated_total(r, comps)
        except RewardOutputError as exc:
            raise RewardCodeError(f"{self.label}: {what} returned a bad value: {quote(exc, 400)}") from None

    def reset(self) -> None:
        """Pass an episode reset on to the wrapped object if it has ``reset`` (under the same timer)."""
        fn = getattr(self._inner, "reset", None)
        self._episode_s = 0.0
        if callable(fn):
            self._call(fn, (), "reset()")
        self._episode_s = 0.0

    def close(self) -> None:
        """Restore the previous SIGALRM handler."""
        if self._installed:
            signal.signal(signal.SIGALRM, self._old_handler or signal.SIG_DFL)
            self._installed = False
