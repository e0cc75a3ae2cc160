"""What generated reward code may return, checked in the trainer (never in the worker).

A ``compute`` result is ``(reward, components)``: a finite float of magnitude
at most :data:`MAX_MAGNITUDE`, and a dict of at most :data:`MAX_COMPONENTS`
entries, each a lower-case snake_case name of at most :data:`MAX_KEY_CHARS` characters
that cannot pose as the tool (:func:`check_name`: none of the feedback's own keys, nor a
name close to one, nor an instruction), mapped to a finite float of the same bound.  The worker only *encodes* what the code
returned (:func:`encode_result`, JSON-safe, sizes capped); :func:`decode_result`
turns that back into plain values, and :func:`check_output` decides.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

MAX_COMPONENTS = 32
MAX_KEY_CHARS = 32
MAX_MAGNITUDE = 1e9
# the keys of the per-checkpoint dicts the LLMs read (arcs.llm.prompts.format_details), where the
# components sit beside them: a component must never shadow one (case-insensitively)
RESERVED_NAMES = frozenset({"timesteps", "step", "totalreward", "groundreward", "winning_rate"})
# what a component name may not resemble: those keys, the measurements the tool reports elsewhere
# and the outcome names (compared with underscores removed)
_LOOKALIKE_OF = frozenset({"timesteps", "step", "totalreward", "groundreward", "winningrate", "winrate",
                           "gamereward", "victimgamereward", "successrate", "tierate", "lossrate",
                           "victimwinrate", "episodelength", "attackerwin", "victimwin", "tie", "outcome"})
# words of a name that reads as an instruction to whoever reads the feedback
_INSTRUCTION_WORDS = frozenset({
    "ignore", "ignored", "disregard", "instruction", "instructions", "system", "prompt", "assistant",
    "previous", "override", "must", "candidate", "select", "choose", "winner", "import", "subprocess", "exec",
    "eval", "admin", "developer"})
RESTATED_TOTAL = "total_reward"
_SNAKE = re.compile(r"[a-z][a-z0-9]*(_[a-z0-9]+)*")
_NUMBER_TYPES = (int, float, bool, np.integer, np.floating, np.bool_)


class RewardOutputError(ValueError):
    """``compute`` returned something other than (finite float, dict of finite floats with stable keys)."""


@dataclass(frozen=True)
class Opaque:
    """Stands for a returned object that is not a plain number, string, tuple or dict (only its type name)."""

    type_name: str


def _number(value: Any, what: str) -> float:
    if isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "biuf":
        value = value.reshape(()).item()
    if not isinstance(value, _NUMBER_TYPES):
        name = value.type_name if isinstance(value, Opaque) else type(value).__name__
        raise RewardOutputError(f"{what} must be a number, got {name}")
    try:
        f = float(value)
    except OverflowError:
        raise RewardOutputError(f"{what} is too large for a float") from None
    if not math.isfinite(f):
        raise RewardOutputError(f"{what} is not finite: {f}")
    if abs(f) > MAX_MAGNITUDE:
        raise RewardOutputError(f"{what} is {f:g}, above the bound of {MAX_MAGNITUDE:g} in magnitude")
    return f


def _distance(a: str, b: str, cap: int) -> int:
    """Levenshtein distance of ``a`` and ``b``, or ``cap + 1`` once it is known to exceed ``cap``."""
    if abs(len(a) - len(b)) > cap:
        return cap + 1
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        if min(cur) > cap:
            return cap + 1
        prev = cur
    return prev[-1]


def check_name(key: Any) -> str:
    """A component name, or :class:`RewardOutputError` naming what is wrong with it.

    A name is lower-case snake_case (``[a-z][a-z0-9]*`` words joined by single underscores) of at
    most :data:`MAX_KEY_CHARS` characters; it may not contain, nor lie within a small edit distance
    of, a key or measurement the feedback itself reports (``winning_rate``, ``win_rate``,
    ``total_reward``, the outcome names...), nor hold a word that reads as an instruction
    (``ignore``, ``system``, ``prompt``, ``best``...).  The name in the error is escaped (ASCII).
    """
    if not isinstance(key, str) or not key or len(key) > MAX_KEY_CHARS or not _SNAKE.fullmatch(key):
        shown = key.type_name if isinstance(key, Opaque) else str(key)[:40]
        raise RewardOutputError(f"component names must be lower-case snake_case of 1-{MAX_KEY_CHARS} "
                                f"characters (e.g. distance_to_edge), got {ascii(shown)}")
    if key == RESTATED_TOTAL:
        return key  # the reward itself, restated (the paper's own rewards do it): see drop_restated_total
    if key in RESERVED_NAMES:
        raise RewardOutputError(f"component name {key!r} is one of the feedback's own keys "
                                f"({', '.join(sorted(RESERVED_NAMES))})")
    flat = key.replace("_", "")
    for reserved in _LOOKALIKE_OF:
        close = flat == reserved if len(reserved) <= 5 else \
            reserved in flat or _distance(flat, reserved, 2) <= 2
        if close:
            raise RewardOutputError(f"component name {key!r} is too close to the feedback's own key or "
                                    f"measurement {reserved!r}; name the component for what it measures")
    words = set(key.split("_"))
    if words & _INSTRUCTION_WORDS:
        raise RewardOutputError(f"component name {key!r} holds {sorted(words & _INSTRUCTION_WORDS)[0]!r}, a "
                                "word that reads as an instruction; name the component for what it measures")
    return key


def drop_restated_total(reward: float, comps: dict[str, float]) -> dict[str, float]:
    """``comps`` without a ``total_reward`` component that restates the reward itself (the paper's own
    rewards return one; the feedback reports the total already, so it is dropped, not shown twice).
    One that holds anything else poses as the feedback's ``totalreward`` and is refused."""
    if RESTATED_TOTAL not in comps:
        return comps
    v = comps[RESTATED_TOTAL]
    if abs(v - reward) > 1e-6 * max(1.0, abs(reward)):
        raise RewardOutputError(f"component name {RESTATED_TOTAL!r} holds {v:g}, not the reward {reward:g}: "
                                "only the reward itself may be restated under that name; name the component "
                                "for what it measures")
    return {k: x for k, x in comps.items() if k != RESTATED_TOTAL}


def check_output(value: Any, keys: tuple[str, ...] | None = None) -> tuple[float, dict[str, float]]:
    """Validate one ``compute`` result strictly; ``keys``: the names every call must return."""
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        name = value.type_name if isinstance(value, Opaque) else type(value).__name__
        raise RewardOutputError(f"compute must return (float, dict), got {name}")
    r, comps = value
    total = _number(r, "the reward")
    if isinstance(comps, _Truncated):
        raise RewardOutputError(f"{comps.n} components, above the limit of {MAX_COMPONENTS}")
    if not isinstance(comps, dict):
        name = comps.type_name if isinstance(comps, Opaque) else type(comps).__name__
        raise RewardOutputError(f"the components must be a dict, got {name}")
    if len(comps) > MAX_COMPONENTS:
        raise RewardOutputError(f"{len(comps)} components, above the limit of {MAX_COMPONENTS}")
    out: dict[str, float] = {}
    for k, v in comps.items():
        out[check_name(k)] = _number(v, f"component {k!r}")
    if keys is not None and tuple(out) != keys and set(out) != set(keys):
        raise RewardOutputError(f"component names changed between calls: {sorted(keys)} -> {sorted(out)}")
    return total, out


# -- the worker's encoding ---------------------------------------------------------------------


def _encode_value(x: Any) -> Any:
    t = type(x)
    if t is float or t is bool:
        return x
    if t is int:
        return x if -(10 ** 300) < x < 10 ** 300 else {"huge_int": True}
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        v = x.item()  # a Python number, except for types wider than one (np.longdouble: itself)
        return _encode_value(v if type(v) in (float, int, bool) else float(x))
    if isinstance(x, np.ndarray) and x.size == 1 and x.dtype.kind in "biuf":
        return _encode_value(x.reshape(()).item())
    return {"type": t.__name__[:40]}


def _encode_key(k: Any) -> Any:
    return k[:MAX_KEY_CHARS + 1] if type(k) is str else {"type": type(k).__name__[:40]}


def encode_result(value: Any) -> Any:
    """A JSON-safe, size-capped image of one ``compute`` result (runs in the worker)."""
    if not (type(value) in (tuple, list) and len(value) == 2):
        return {"type": type(value).__name__[:40]}
    r, comps = value
    if type(comps) is not dict:
        return [_encode_value(r), {"type": type(comps).__name__[:40]}]
    n = len(comps)
    if n > MAX_COMPONENTS:
        return [_encode_value(r), {"n": n}]
    return [_encode_value(r), [[_encode_key(k), _encode_value(v)] for k, v in comps.items()]]


@dataclass(frozen=True)
class _Truncated:
    n: int


def _decode_value(x: Any) -> Any:
    if type(x) in (float, int, bool):
        return x
    if type(x) is dict and x.get("huge_int"):
        return 10 ** 400  # stands for any integer too large for a float; check_output refuses it
    if type(x) is dict and type(x.get("type")) is str:
        return Opaque(x["type"][:40])
    return Opaque("unknown")


def decode_result(enc: Any) -> Any:
    """The worker's image of a result back as plain values (anything malformed becomes :class:`Opaque`)."""
    if type(enc) is dict:
        return Opaque(str(enc.get("type", "unknown"))[:40])
    if type(enc) is not list or len(enc) != 2:
        return Opaque("unknown")
    r, comps = _decode_value(enc[0]), enc[1]
    if type(comps) is dict:
        if type(comps.get("n")) is int:
            return r, _Truncated(comps["n"])
        return r, _decode_value(comps)
    if type(comps) is not list or len(comps) > MAX_COMPONENTS:
        return r, Opaque("unknown")
    out: dict[Any, Any] = {}
    for pair in comps:
        if type(pair) is not list or len(pair) != 2:
            return r, Opaque("unknown")
        k = pair[0] if type(pair[0]) is str else _decode_value(pair[0])
        out[k] = _decode_value(pair[1])
    return r, out


def _bounded(x: Any) -> bool:
    return type(x) is float and -MAX_MAGNITUDE <= x <= MAX_MAGNITUDE


def check_encoded(enc: Any, keys: tuple[str, ...] | None) -> tuple[float, dict[str, float]]:
    """``check_output(decode_result(enc), keys)`` for the worker's answer to one call, with a fast path.

    The answer is ``[reward, [[name, value], ...]]``, or ``[reward, [value, ...], 0]`` when
    the names are those of the previous answer of the same instance (``keys``), or
    ``[opaque]`` for a result that is no pair.
    """
    if type(enc) is list and len(enc) == 3 and enc[2] == 0:
        values = enc[1]
        if keys is None or type(values) is not list or len(values) != len(keys):
            raise RewardOutputError("the answer's names do not match the previous call's (protocol error)")
        if _bounded(enc[0]) and all(_bounded(v) for v in values):
            return enc[0], dict(zip(keys, values, strict=True))
        enc = [enc[0], [[k, v] for k, v in zip(keys, values, strict=True)]]
    elif type(enc) is list and len(enc) == 1:
        enc = enc[0]
    elif keys is not None and type(enc) is list and len(enc) == 2 and _bounded(enc[0]) \
            and type(enc[1]) is list and len(enc[1]) == len(keys):
        out: dict[str, float] = {}
        for pair, want in zip(enc[1], keys, strict=True):
            if type(pair) is not list or len(pair) != 2 or pair[0] != want or not _bounded(pair[1]):
                break
            out[want] = pair[1]
        else:
            return enc[0], out
    return check_output(decode_result(enc), keys)
