"""Turn checked reward source into ``RewardCalculator`` instances (in the sandbox worker, or in-process
when the user asked for ``--unsafe-in-process``)."""

from __future__ import annotations

from typing import Any

from arcs.rewards.sandbox.gate import CLASS_NAME, RewardRejected, check_source
from arcs.rewards.sandbox.namespace import fresh_globals


def instantiate(source: str, check: bool = True) -> Any:
    """Execute ``source`` in the curated namespace and return ``RewardCalculator()``.

    ``check=False`` skips the AST gate; only the tests use it, to show what the
    run-time namespace and the worker's kernel filter contain on their own.
    """
    if check:
        check_source(source)
    glb = fresh_globals()
    try:
        code = compile(source, "<reward>", "exec")
        exec(code, glb)  # noqa: S102 - the source passed the gate; globals are the curated namespace
        cls = glb.get(CLASS_NAME)
        if not isinstance(cls, type):
            raise RewardRejected(f"reward code defines no class {CLASS_NAME}")
        obj = cls()
    except RewardRejected:
        raise
    except BaseException as exc:  # noqa: BLE001 - any failure of untrusted code (SystemExit too) is a refusal
        raise RewardRejected(f"reward code failed while loading: {type(exc).__name__}: {short(exc)}") from None
    if not callable(getattr(obj, "compute", None)):
        raise RewardRejected(f"{CLASS_NAME}.compute is not callable")
    return obj


def short(exc: BaseException, limit: int = 300) -> str:
    """An exception's message on one line, at most ``limit`` characters, control characters removed."""
    try:
        text = str(exc)
    except BaseException:  # noqa: BLE001 - a hostile __str__
        text = "?"
    text = "".join(c if c.isprintable() else " " for c in text)
    return text if len(text) <= limit else text[:limit] + "..."
