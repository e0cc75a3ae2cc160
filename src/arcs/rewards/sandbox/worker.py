"""The sandbox worker: the only process where generated reward code ever runs.

Started by :class:`arcs.rewards.sandbox.client.RewardWorker` as
``python -I -c ...`` with an almost empty environment, in a new session, with
its pipe as the only extra descriptor and stdout/stderr going to a capped
file.  It imports numpy and the curated namespace, warms up what numpy would
otherwise load lazily, locks itself down (:func:`.lockdown.lock_down`), says
``ready``, and only then reads the reward source.

Messages from the trainer are length-prefixed pickles or compact calls
(:mod:`.wire`; the worker trusts its trainer); every answer is a length-prefixed
frame of raw float64s (a plain result under known names) or JSON (anything else);
the trainer trusts nothing the worker says, and checks each result itself.  The
answers to a batch of calls are written together when the worker would wait for
the next one (consecutive float answers in one frame).  Per operation:

- ``("load", source, n, gate)``: ``n`` instances of the ``RewardCalculator``, one per env;
- ``("reset", i)``: ``reset()`` of instance ``i`` when it has one;
- ``("compute", i, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp, outcome,
  episode_step, win_rate)``: one call, answered with the encoded result.

While a call runs, ``context.victim_query(obs)`` asks the trainer with a
``query`` message and waits for its ``answer``.
"""

from __future__ import annotations

import json
import os
import pickle
import struct
import sys
import time
from typing import Any

from arcs.rewards.sandbox.wire import COMPACT, FAST, JSON, PROGRESS, Unpacker, pack_result

_HEADER = struct.Struct(">I")
MAX_MESSAGE_BYTES = 1 << 20


class _Pipe:
    """Frames over one socket descriptor: blocking reads; the answers gathered so far are written
    when the worker would wait for input (the trainer reads them all when it collects)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = bytearray()
        self.pos = 0  # where the next unread frame starts in buf
        self.out = bytearray()
        self.fast = bytearray()  # the records of the FAST frame being gathered (the latest answers)
        self.pending: list[Any] = []  # operations that arrived while a victim query waited for its answer
        self.unpacker = Unpacker()

    def _need(self, n: int) -> None:
        """At least ``n`` unread bytes in buf (written answers first: the worker is about to wait)."""
        while len(self.buf) - self.pos < n:
            self.flush()
            if self.pos:
                del self.buf[:self.pos]
                self.pos = 0
            chunk = os.read(self.fd, max(1 << 16, n - len(self.buf)))
            if not chunk:
                os._exit(0)  # the trainer is gone
            self.buf += chunk

    def recv(self) -> Any:
        """The next operation (those queued during a victim query first)."""
        return self.pending.pop(0) if self.pending else self._frame()

    def answer(self) -> Any:
        """The trainer's answer to a victim query; operations sent meanwhile are kept for later."""
        while True:
            msg = self._frame()
            if msg[0] in ("answer", "refused"):
                return msg
            self.pending.append(msg)

    def _frame(self) -> Any:
        buf, pos = self.buf, self.pos
        if len(buf) - pos < 4 or len(buf) - pos < 4 + _HEADER.unpack_from(buf, pos)[0]:
            self._need(4)
            self._need(4 + _HEADER.unpack_from(self.buf, self.pos)[0])
            buf, pos = self.buf, self.pos
        start = pos + 4
        self.pos = end = start + _HEADER.unpack_from(buf, pos)[0]
        data = buf[start:end]
        if data[:1] == COMPACT:
            return self.unpacker.unpack(data)
        msg = pickle.loads(data[1:])  # noqa: S301 - from the trainer, which the worker trusts
        if msg[0] == "layout":
            self.unpacker.add_layout(msg[1], msg[2])
            return self._frame()
        return msg

    def send(self, obj: Any) -> None:
        """Queue one answer (written at the next :meth:`flush`): a result record
        (:func:`.wire.pack_result`, gathered with the records before it), or an object sent as JSON."""
        if type(obj) is bytes:
            self.fast += obj
            if len(self.fast) > MAX_MESSAGE_BYTES // 2:
                self._close_fast()
            return
        self._close_fast()
        data = JSON + json.dumps(obj, allow_nan=True).encode()
        if len(data) > MAX_MESSAGE_BYTES:
            query = type(obj) is dict and "query" in obj
            data = JSON + json.dumps({"error": "the victim query was too large to send" if query else
                                      "the answer was too large", "where": "compute",
                                      "kind": "QueryTooLarge" if query else "OutputTooLarge"}).encode()
        self.out += _HEADER.pack(len(data))
        self.out += data

    def _close_fast(self) -> None:
        if self.fast:
            self.out += _HEADER.pack(1 + len(self.fast))
            self.out += FAST
            self.out += self.fast
            self.fast = bytearray()

    def flush(self) -> None:
        self._close_fast()
        data, self.out = self.out, bytearray()
        view = memoryview(data)
        while view:
            view = view[os.write(self.fd, view):]


def _warm_up() -> None:
    """Run what numpy and the namespace load lazily, before the lockdown forbids opening files."""
    import numpy as np

    from arcs.rewards.sandbox.namespace import SAFE_MATH, SAFE_NP

    x = np.linspace(-1.0, 1.0, 7, dtype=np.float32)
    for name in ("median", "unique", "sort", "argsort", "interp", "cross", "std", "var", "average", "diff",
                 "cumsum", "percentile" if hasattr(SAFE_NP, "percentile") else "mean"):
        fn = getattr(SAFE_NP, name, None)
        if fn is None:
            continue
        try:
            fn(x, x) if name == "interp" else (fn(x[:3], x[3:6]) if name == "cross" else fn(x))
        except Exception:  # noqa: BLE001 - only the import side effects matter
            pass
    SAFE_NP.linalg.norm(x)
    SAFE_NP.round(x, 2)
    SAFE_NP.isclose(x, x).all()
    SAFE_MATH.erf(0.5)
    str(x), repr(np.float32(1.5)), f"{1.5:.3f}", f"{np.float64(2.0):g}"
    try:
        x.astype(np.int64) // 0
    except Exception:  # noqa: BLE001
        pass
    "é".encode(), b"\xc3\xa9".decode(), "%s %d" % ("a", 1)  # noqa: UP031 - warms the % formatter


class _Worker:
    def __init__(self, pipe: _Pipe, progress: Any = None) -> None:
        from arcs.games.base import Outcome
        from arcs.rewards.base import MAX_QUERY_ROWS, RewardContext
        from arcs.rewards.sandbox.loader import instantiate, short
        from arcs.rewards.sandbox.output import encode_result

        self.pipe = pipe
        self.progress = progress  # shared with the trainer: the call being run (wire.PROGRESS)
        self.instances: list[Any] = []
        # outcomes by value in a table of the worker's own (not the enum's shared lookup, which code that
        # got past the gate could rewrite for every env of the worker)
        outcomes = {o.value: o for o in Outcome}
        self._outcome, self._context, self._instantiate = outcomes.__getitem__, RewardContext, instantiate
        self._short, self._encode = short, encode_result
        self._max_rows = MAX_QUERY_ROWS  # imported before the lockdown, like everything the worker uses

    def _query(self, i: int) -> Any:
        import numpy as np

        max_rows = self._max_rows

        def victim_query(obs: Any) -> Any:
            a = np.asarray(obs)
            if a.dtype.kind not in "biuf" or a.ndim not in (1, 2) or a.size == 0 or a.size > 100_000 or \
                    (a.ndim == 2 and a.shape[0] > max_rows):
                raise ValueError(f"victim_query takes one observation (D,) or 1-{max_rows} rows of them (k, D)")
            a = a.astype(np.float32)
            self.pipe.send({"query": i, "dtype": a.dtype.str, "shape": list(a.shape), "data": a.tobytes().hex()})
            self.pipe.flush()
            kind, value = self.pipe.answer()
            if kind != "answer":
                raise ValueError(f"victim_query refused: {value}")
            return value

        return victim_query

    def _result(self, i: int, out: Any) -> Any:
        """The answer to a call: raw floats when the names are those last sent (:func:`.wire.pack_result`),
        else the JSON-safe image (:meth:`_compact`)."""
        if type(out) in (tuple, list) and len(out) == 2:
            fast = pack_result(i, out[0], out[1], self._last_keys[i])
            if fast is not None:
                return fast
        return self._compact(i, self._encode(out))

    def _compact(self, i: int, enc: Any) -> list:
        """A JSON answer: the names left out when they are those of the previous answer."""
        if type(enc) is dict:
            return [enc]
        pairs = enc[1]
        if type(pairs) is list:
            keys = [p[0] for p in pairs]
            if keys == self._last_keys[i]:
                return [enc[0], [p[1] for p in pairs], 0]
            self._last_keys[i] = keys
        return enc

    def _fail(self, exc: BaseException, where: str) -> dict[str, str]:
        kind = "MemoryError" if isinstance(exc, MemoryError) else type(exc).__name__[:60]
        return {"error": f"{type(exc).__name__}: {self._short(exc)}", "kind": kind, "where": where}

    def handle(self, msg: tuple) -> Any:
        op = msg[0]
        if op == "compute":
            _, i, s1, s2, a2, vs, s_o, r_adv, r_opp, outcome, step, win_rate = msg
            obj = self.instances[i]
            self._calls[i] += 1
            if self.progress is not None:
                PROGRESS.pack_into(self.progress, 0, i, self._calls[i])
            try:
                obj.context = self._context(self._outcome(outcome) if outcome else None, step, win_rate,
                                            self._queries[i])
                return self._result(i, obj.compute(s1, s2, a2, vs, s_o, r_adv, r_opp))
            except BaseException as exc:  # noqa: BLE001 - SystemExit and KeyboardInterrupt fail the candidate
                return self._fail(exc, "compute")
        if op == "reset":
            fn = getattr(self.instances[msg[1]], "reset", None)
            if self.progress is not None:
                PROGRESS.pack_into(self.progress, 0, msg[1], -1)
            try:
                if callable(fn):
                    fn()
                return {"ok": True}
            except BaseException as exc:  # noqa: BLE001
                return self._fail(exc, "reset")
        if op == "load":
            _, source, n, gate = msg
            try:
                self.instances = [self._instantiate(source, check=gate) for _ in range(n)]
            except BaseException as exc:  # noqa: BLE001 - RewardRejected carries the loading error
                return self._fail(exc, "load")
            self._queries: list[Any] = [self._query(i) for i in range(n)]
            self._calls: list[int] = [0] * n
            self._last_keys: list[Any] = [None] * n
            return {"loaded": n}
        return {"error": f"unknown operation {op!r}", "kind": "Protocol", "where": "protocol"}


def main(argv: list[str] | None = None) -> None:
    """The worker process's entry point: ``argv[0]`` is its JSON configuration."""
    cfg = json.loads((argv or sys.argv[1:])[0])
    pipe = _Pipe(cfg["fd"])
    import numpy  # noqa: F401  (BLAS threads are limited by the environment the trainer gave)

    from arcs.rewards.sandbox.lockdown import LockdownError, lock_down

    _warm_up()
    import mmap

    progress = None
    if "progress_fd" in cfg:
        progress = mmap.mmap(cfg["progress_fd"], PROGRESS.size)  # the descriptor is closed by the lockdown
    worker = _Worker(pipe, progress)
    try:
        layers = lock_down((cfg["fd"],), cfg["memory_mb"], cfg["cpu_s"], cfg["output_bytes"], cfg["parent"])
    except (LockdownError, OSError) as exc:
        if cfg["require"]:
            pipe.send({"ready": False, "error": str(exc)})
            pipe.flush()
            return
        layers = [f"none ({exc})"]
    pipe.send({"ready": True, "layers": layers})
    flush_s, last = cfg["flush_s"], time.monotonic()
    while True:
        msg = pipe.recv()
        if msg[0] == "exit":
            return
        pipe.send(worker.handle(msg))
        now = time.monotonic()
        if now - last > flush_s:  # a slow batch: show progress, so every call gets its own time limit
            pipe.flush()
            last = now
