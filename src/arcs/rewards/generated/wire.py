"""The compact encoding of ``compute`` calls, trainer -> worker (pickle is 5x slower on small arrays).

A call whose values have the usual types (numeric arrays, ``victory_status``
None/"win"/"loss", an :class:`~arcs.games.base.Outcome` value or None, game
rewards as ``float``/``numpy.float64``/small ``int``) is packed as a fixed
header plus the raw bytes of its four arrays.  The arrays' dtypes and shapes
(the *layout*) are sent once, as a ``("layout", id, spec)`` operation, and
referred to by id.  The worker rebuilds each array as a fresh C-ordered copy
of the same dtype, shape and values, and each scalar with its own type, so the
code computes exactly what it would in-process.  Anything else falls back to
pickle (the trainer is the only writer, the worker the only reader).
"""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

COMPACT = b"C"
PICKLED = b"P"
_STATUS = (None, "win", "loss")
_OUTCOMES = (None, "attacker_win", "victim_win", "tie")
# instance, layout, status, outcome, r_adv type, r_opp type, episode step, win rate, r_adv, r_opp
_HEAD = struct.Struct("<IHBBBBqddd")
_SCALAR_TYPES = (float, np.float64, int)
MAX_LAYOUTS = 1000


def _scalar_code(x: Any) -> int:
    t = type(x)
    if t is float:
        return 0
    if t is np.float64:
        return 1
    return 2 if t is int and -2**53 <= x <= 2**53 else -1


class Packer:
    """The trainer's side: packs calls, announcing each new layout once (``send_layout``)."""

    def __init__(self) -> None:
        self._layouts: dict[tuple, int] = {}

    def pack(self, i: int, call: Any, send_layout: Any) -> bytes | None:
        """The compact bytes of one call to instance ``i`` (None: send it pickled)."""
        s1, s2, a2, s_o = call.s1, call.s2, call.a2, call.s_o
        if not (type(s1) is np.ndarray and type(s2) is np.ndarray and type(a2) is np.ndarray
                and type(s_o) is np.ndarray):
            return None
        key = (s1.dtype, s1.shape, s2.dtype, s2.shape, a2.dtype, a2.shape, s_o.dtype, s_o.shape)
        lid = self._layouts.get(key)
        if lid is None:
            if len(self._layouts) >= MAX_LAYOUTS or any(a.dtype.kind not in "biuf" for a in (s1, s2, a2, s_o)):
                return None
            lid = self._layouts[key] = len(self._layouts)
            send_layout(("layout", lid, tuple((a.dtype.str, a.shape) for a in (s1, s2, a2, s_o))))
        vs, oc = call.victory_status, call.outcome
        if vs not in _STATUS or oc not in _OUTCOMES:
            return None
        ta, to = _scalar_code(call.reward_adv), _scalar_code(call.reward_opp)
        if ta < 0 or to < 0 or type(call.episode_step) is not int or type(call.win_rate) is not float:
            return None
        head = _HEAD.pack(i, lid, _STATUS.index(vs), _OUTCOMES.index(oc), ta, to, call.episode_step,
                          call.win_rate, float(call.reward_adv), float(call.reward_opp))
        return b"".join((COMPACT, head, s1.tobytes(), s2.tobytes(), a2.tobytes(), s_o.tobytes()))


class Unpacker:
    """The worker's side: the layouts announced so far, and the calls rebuilt from them."""

    def __init__(self) -> None:
        self._layouts: dict[int, list[tuple[np.dtype, int, tuple[int, ...]]]] = {}

    def add_layout(self, lid: int, spec: tuple) -> None:
        self._layouts[lid] = [(np.dtype(d), math.prod(shape), tuple(shape)) for d, shape in spec]

    def unpack(self, data: bytes) -> tuple:
        """The ``("compute", ...)`` operation from :meth:`Packer.pack`'s bytes."""
        i, lid, status, outcome, ta, to, step, win_rate, r_adv, r_opp = _HEAD.unpack_from(data, 1)
        off = 1 + _HEAD.size
        arrays = []
        for dtype, count, shape in self._layouts[lid]:
            arrays.append(np.frombuffer(data, dtype, count, off).reshape(shape).copy())
            off += count * dtype.itemsize
        s1, s2, a2, s_o = arrays
        return ("compute", i, s1, s2, a2, _STATUS[status], s_o, _SCALAR_TYPES[ta](r_adv),
                _SCALAR_TYPES[to](r_opp), _OUTCOMES[outcome], step, win_rate)
