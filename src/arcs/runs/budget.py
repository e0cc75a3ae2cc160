"""A run's wall-clock budget (``--time-limit``), in force for the process while the run executes.

:func:`time_limit` opens the budget around a run; training checks it after
every step and the sandbox worker of generated reward code never waits past
it.  The deadline is absolute wall-clock time (``time.time()``), so it can be
handed to other processes.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

from arcs.errors import ArcsError

_DEADLINE: list[tuple[float, float]] = []  # (deadline, seconds) of the open budgets, innermost last


class TimeLimitReached(ArcsError):
    """The run's wall-clock budget is spent."""


@contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Run the block under a budget of ``seconds`` (None: no limit; an outer budget still holds)."""
    if seconds is None:
        yield
        return
    if seconds <= 0:
        raise ArcsError(f"--time-limit must be positive, got {seconds:g}")
    _DEADLINE.append((time.time() + float(seconds), float(seconds)))
    try:
        yield
    finally:
        _DEADLINE.pop()


def deadline() -> float | None:
    """The earliest deadline in force (wall-clock time), or None."""
    return min(d for d, _ in _DEADLINE) if _DEADLINE else None


def current() -> tuple[float, float] | None:
    """The earliest budget in force as ``(deadline, seconds)``, or None (for :func:`until`)."""
    return min(_DEADLINE) if _DEADLINE else None


def remaining() -> float | None:
    """Seconds left before the earliest deadline (may be negative), or None without a budget."""
    d = deadline()
    return None if d is None else d - time.time()


def check(what: str = "the run") -> None:
    """Raise :class:`TimeLimitReached` when the budget is spent."""
    d = deadline()
    if d is not None and time.time() >= d:
        seconds = min(s for dd, s in _DEADLINE if dd == d)
        raise TimeLimitReached(f"{what} ran past its time limit of {seconds:g} s and was stopped")


@contextmanager
def until(budget: tuple[float, float] | None) -> Iterator[None]:
    """Run the block under another process's budget (:func:`current` there, handed to a worker it
    starts): an absolute deadline (``time.time()``) and the seconds it was set for; None: no limit."""
    if budget is None:
        yield
        return
    _DEADLINE.append((float(budget[0]), float(budget[1])))
    try:
        yield
    finally:
        _DEADLINE.pop()
