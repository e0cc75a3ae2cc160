"""The training-time guard: generated reward code under a per-call time limit and output check.

:class:`GuardedReward` wraps a ``RewardCalculator`` instance.  Every ``compute``
call runs under a wall-clock timer (``signal.setitimer``, main thread only); an
exception, a call over the limit, a non-number, a non-finite value or a change
of component names raises :class:`RewardCodeError`, which ends the training of
that candidate (the search records it as failed and goes on).  The timer's
signal raises :class:`RewardTimeout`, a ``BaseException`` subclass, so that
``except Exception`` in generated code cannot swallow it (the gate refuses bare
``except:`` and ``finally``).

A hang inside one C call that never checks for signals (``sum(range(10**11))``)
cannot be interrupted by a signal handler; the search's executor kills the whole
candidate process after its wall-clock budget for that case.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

from arcs.errors import ArcsError
from arcs.rewards.generated.loader import RewardOutputError, check_output

DEFAULT_CALL_TIMEOUT_S = 1.0


class RewardCodeError(ArcsError):
    """Generated reward code misbehaved during training (the candidate is stopped)."""


class RewardTimeout(BaseException):
    """One ``compute`` call ran past its time limit (raised by the timer signal)."""


_setitimer = signal.setitimer
_REAL = signal.ITIMER_REAL


def _on_alarm(signum: int, frame: Any) -> None:
    raise RewardTimeout()


class GuardedReward:
    """A reward object whose every call is time-limited and checked.

    ``label`` names the candidate in error messages.  ``context`` is passed
    through to the wrapped object (the environment sets it before each call).
    """

    def __init__(self, inner: Any, label: str = "reward", call_timeout_s: float = DEFAULT_CALL_TIMEOUT_S) -> None:
        self._inner = inner
        self._compute = inner.compute
        self.label = label
        self.call_timeout_s = float(call_timeout_s)
        self.calls = 0
        self._keys: tuple[str, ...] | None = None
        self._keyset: frozenset[str] | None = None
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
        except Exception as exc:  # noqa: BLE001 - untrusted object
            raise RewardCodeError(f"{self.label}: cannot set the reward context: {exc}") from None

    def _install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            self._timer = False
            return
        self._old_handler = signal.signal(signal.SIGALRM, _on_alarm)
        self._installed = True

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        self.calls += 1
        try:
            if self._timer:
                if not self._installed:
                    self._install()
                _setitimer(_REAL, self.call_timeout_s)
                try:
                    out = self._compute(s1, s2, a2, victory_status, s_o, reward_adv, reward_opp)
                finally:
                    _setitimer(_REAL, 0)
            else:
                out = self._compute(s1, s2, a2, victory_status, s_o, reward_adv, reward_opp)
        except RewardTimeout:
            raise RewardCodeError(f"{self.label}: compute call {self.calls} ran past its limit of "
                                  f"{self.call_timeout_s:g} s") from None
        except RecursionError:
            raise RewardCodeError(f"{self.label}: compute call {self.calls} raised RecursionError") from None
        except MemoryError as exc:
            raise RewardCodeError(f"{self.label}: compute call {self.calls} ran out of memory: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - any failure of untrusted code stops the candidate
            raise RewardCodeError(f"{self.label}: compute call {self.calls} raised {type(exc).__name__}: "
                                  f"{_short(exc)}") from None
        # fast path: a (float, dict of Python numbers) with the same keys as the first call.  The sum
        # of the values is a finite ``float`` only when every value is a finite int/float/bool
        # (numpy scalars, arrays and strings give another type or raise; code cannot define __add__);
        # ``x - x == 0.0`` is False exactly for NaN and +-inf
        if type(out) is tuple and len(out) == 2:
            r, comps = out
            if type(r) is float and r - r == 0.0 and type(comps) is dict and comps.keys() == self._keyset:
                try:
                    total = sum(comps.values(), 0.0)
                except Exception:  # noqa: BLE001 - not numbers: the slow path reports it
                    total = None
                if type(total) is float and total - total == 0.0:
                    return out
        return self._check(out, self.calls)

    def _check(self, out: Any, n: int) -> tuple[float, dict[str, float]]:
        try:
            r, comps = check_output(out, self._keys)
        except RewardOutputError as exc:
            raise RewardCodeError(f"{self.label}: compute call {n} returned a bad value: {exc}") from None
        if self._keys is None:
            self._keys = tuple(comps)
            self._keyset = frozenset(comps)
        return r, comps

    def reset(self) -> None:
        """Pass an episode reset on to the wrapped object if it has ``reset``."""
        fn = getattr(self._inner, "reset", None)
        if callable(fn):
            try:
                fn()
            except Exception as exc:  # noqa: BLE001
                raise RewardCodeError(f"{self.label}: reset() raised {type(exc).__name__}: {_short(exc)}") from None

    def close(self) -> None:
        """Restore the previous SIGALRM handler."""
        if self._installed:
            signal.signal(signal.SIGALRM, self._old_handler or signal.SIG_DFL)
            self._installed = False


def _short(exc: BaseException, limit: int = 300) -> str:
    text = str(exc).replace("\n", " ")
    return text if len(text) <= limit else text[:limit] + "..."
