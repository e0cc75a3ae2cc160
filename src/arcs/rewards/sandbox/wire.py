"""The compact encodings of ``compute`` calls (trainer -> worker) and of their results (worker -> trainer).

Calls (pickle is 5x slower on small arrays).  A call whose values have the usual types (numeric arrays, ``victory_status``
None/"win"/"loss", an :class:`~arcs.games.base.Outcome` value or None, game
rewards as ``float``/``numpy.float64``/small ``int``) is packed as a fixed
header plus the raw bytes of its four arrays.  The arrays' dtypes and shapes
(the *layout*) are sent once, as a ``("layout", id, spec)`` operation, and
referred to by id.  The worker rebuilds each array as a fresh C-ordered copy
of the same dtype, shape and values, and each scalar with its own type, so the
code computes exactly what it would in-process.  Anything else falls back to
pickle (the trainer is the only writer, the worker the only reader).

Results.  A result that is a float and a dict of plain numbers under the names
the instance returned last time is answered as raw float64s (:func:`pack_result`:
the instance, the number of names, the reward, the components in the order of
those names); consecutive such answers share one frame, which the trainer reads
in one call and checks itself (:func:`unpack_results`): no JSON, no names, no
dict on the worker's side.  Everything else (the first result of an instance,
new names, other types, errors) is a JSON answer.  Every frame is tagged:
:data:`FAST` or :data:`JSON`, then its bytes.
"""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

COMPACT = b"C"
PICKLED = b"P"
FAST = b"F"  # worker -> trainer: results as float64s (see the module docstring)
JSON = b"J"  # worker -> trainer: any other answer, as JSON
_STATUS = (None, "win", "loss")
_OUTCOMES = (None, "attacker_win", "victim_win", "tie")
# instance, layout, status, outcome, r_adv type, r_opp type, episode step, win rate, r_adv, r_opp
_HEAD = struct.Struct("<IHBBBBqddd")
_SCALAR_TYPES = (float, np.float64, int)
MAX_LAYOUTS = 1000
# the value types a fast result may hold: float() of each is what check_output would compute in-process
_PLAIN = frozenset({float, int, bool, np.float64, np.float32, np.int64, np.int32, np.bool_})
_VALUES: dict[int, struct.Struct] = {}
# the worker's progress, in a shared page: (instance, its call number, -1 for reset()) of the call it runs
PROGRESS = struct.Struct("<qq")


def _values(n: int) -> struct.Struct:
    s = _VALUES.get(n)
    if s is None:
        s = _VALUES[n] = struct.Struct(f"<{n}d")
    return s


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
        # per layout, for each array: dtype, element count, shape (None when 1-D), offset in the call's bytes
        self._layouts: dict[int, list[tuple[np.dtype, int, tuple[int, ...] | None, int]]] = {}

    def add_layout(self, lid: int, spec: tuple) -> None:
        arrays, off = [], 1 + _HEAD.size
        for d, shape in spec:
            dtype, count = np.dtype(d), math.prod(shape)
            arrays.append((dtype, count, None if tuple(shape) == (count,) else tuple(shape), off))
            off += count * dtype.itemsize
        self._layouts[lid] = arrays

    def unpack(self, data: bytes | bytearray) -> tuple:
        """The ``("compute", ...)`` operation from :meth:`Packer.pack`'s bytes."""
        i, lid, status, outcome, ta, to, step, win_rate, r_adv, r_opp = _HEAD.unpack_from(data, 1)
        (d1, n1, h1, o1), (d2, n2, h2, o2), (d3, n3, h3, o3), (d4, n4, h4, o4) = self._layouts[lid]
        s1, s2, a2, s_o = (np.frombuffer(data, d1, n1, o1), np.frombuffer(data, d2, n2, o2),
                           np.frombuffer(data, d3, n3, o3), np.frombuffer(data, d4, n4, o4))
        if h1 is not None or h2 is not None or h3 is not None or h4 is not None:  # not all 1-D
            s1, s2, a2, s_o = (a if h is None else a.reshape(h) for a, h in ((s1, h1), (s2, h2), (a2, h3), (s_o, h4)))
        s1, s2, a2, s_o = s1.copy(), s2.copy(), a2.copy(), s_o.copy()
        return ("compute", i, s1, s2, a2, _STATUS[status], s_o, _SCALAR_TYPES[ta](r_adv),
                _SCALAR_TYPES[to](r_opp), _OUTCOMES[outcome], step, win_rate)


def pack_result(i: int, r: Any, comps: dict, names: list[str] | None) -> bytes | None:
    """The record of instance ``i``'s result ``(r, comps)`` in a :data:`FAST` answer (runs in the worker):
    float64s ``i, len(names), r, *comps.values()``.

    None unless ``comps`` is a dict under exactly ``names`` (the names last sent to the trainer)
    and every value is a plain number that fits a float: the JSON answer handles the rest.
    """
    if type(comps) is not dict or names is None or type(r) not in _PLAIN or list(comps) != names:
        return None
    values = comps.values()
    if not _PLAIN.issuperset(map(type, values)):
        return None
    try:
        return _values(3 + len(names)).pack(i, len(names), r, *values)
    except (OverflowError, struct.error):  # an int too large for a float: the JSON answer says so
        return None


def unpack_results(data: bytes | bytearray, start: int, end: int) -> list[float] | None:
    """The float64s of the records of the :data:`FAST` answer in ``data[start:end]`` (after its tag);
    None when it is no whole number of floats.  The caller checks every record against its call."""
    if (end - start) % 8:
        return None
    return np.frombuffer(data, "<f8", (end - start) // 8, start).tolist()
