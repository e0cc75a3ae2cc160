"""Turn checked reward source into a ``RewardCalculator`` instance, and check what it returns."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from arcs.rewards.generated.gate import CLASS_NAME, RewardRejected, check_source
from arcs.rewards.generated.namespace import fresh_globals

MAX_COMPONENTS = 64
MAX_KEY_CHARS = 64
_NUMBER_TYPES = (int, float, bool, np.integer, np.floating, np.bool_)


class RewardOutputError(ValueError):
    """``compute`` returned something other than (finite float, dict of finite floats with stable keys)."""


def instantiate(source: str, check: bool = True) -> Any:
    """Execute ``source`` in the curated namespace and return ``RewardCalculator()``.

    ``check=False`` skips the AST gate; only the tests use it, to show what the
    run-time namespace alone contains.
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
    except Exception as exc:  # noqa: BLE001 - any failure of untrusted code is a refusal
        raise RewardRejected(f"reward code failed while loading: {type(exc).__name__}: {_short(exc)}") from None
    if not callable(getattr(obj, "compute", None)):
        raise RewardRejected(f"{CLASS_NAME}.compute is not callable")
    return obj


def _short(exc: BaseException, limit: int = 300) -> str:
    text = str(exc).replace("\n", " ")
    return text if len(text) <= limit else text[:limit] + "..."


def _number(value: Any, what: str) -> float:
    if isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "biuf":
        value = value.reshape(()).item()
    if not isinstance(value, _NUMBER_TYPES):
        raise RewardOutputError(f"{what} must be a number, got {type(value).__name__}")
    f = float(value)
    if not math.isfinite(f):
        raise RewardOutputError(f"{what} is not finite: {f}")
    return f


def check_output(value: Any, keys: tuple[str, ...] | None = None) -> tuple[float, dict[str, float]]:
    """Validate one ``compute`` result strictly.

    It must be a 2-tuple (or list) of a finite number and a dict of at most
    :data:`MAX_COMPONENTS` short string keys mapped to finite numbers; when
    ``keys`` is given the dict's keys must be exactly those (stable keys).
    """
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        raise RewardOutputError(f"compute must return (float, dict), got {type(value).__name__}")
    r, comps = value
    total = _number(r, "the reward")
    if not isinstance(comps, dict):
        raise RewardOutputError(f"the components must be a dict, got {type(comps).__name__}")
    if len(comps) > MAX_COMPONENTS:
        raise RewardOutputError(f"{len(comps)} components, above the limit of {MAX_COMPONENTS}")
    out: dict[str, float] = {}
    for k, v in comps.items():
        if not isinstance(k, str) or not k or len(k) > MAX_KEY_CHARS:
            raise RewardOutputError(f"component names must be strings of 1-{MAX_KEY_CHARS} characters, "
                                    f"got {str(k)[:80]!r}")
        out[k] = _number(v, f"component {k!r}")
    if keys is not None and tuple(out) != keys and set(out) != set(keys):
        raise RewardOutputError(f"component names changed between calls: {sorted(keys)} -> {sorted(out)}")
    return total, out
