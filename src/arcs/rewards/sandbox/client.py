"""The trainer's side of the sandbox worker: start it, send it calls, bound its time, check its answers.

:class:`RewardWorker` runs one reward source as ``n`` instances (one per env)
in a locked-down worker process (:mod:`.worker`, :mod:`.lockdown`).  Calls are
queued as the envs step (:meth:`RewardWorker.submit`: compact binary calls,
:mod:`.wire`) and sent in one write when they are collected, once per
vector-env step (:meth:`RewardWorker.collect`); the worker answers them in one
write too: one round trip per step.  Plain results come back as one block of
raw float64s under the names each instance sent before (checked here when they
change), anything else as JSON.  (Writing each call as its env steps would let
the worker compute meanwhile, but on a busy machine every write wakes the worker
on the trainer's core: measured slower, see docs/security.md.)

Time: every call (``compute``, ``reset``, the loading) must answer within
``call_timeout_s`` of the trainer starting to wait for it (victim queries it asks
meanwhile do not restart that clock); the trainer waits
at most ``episode_timeout_s`` in all on any env's episode, and never past the
run's ``--time-limit``.  Past a limit the worker is killed with SIGKILL
(whatever it is doing, a long C call included) and :class:`RewardCodeError`
names the reward, the env and the call.  Every answer is checked here
(:func:`.output.check_encoded`, or bounds on the raw floats); the worker's
output goes to a capped log file, never to the terminal.
"""

from __future__ import annotations

import json
import mmap
import os
import pickle
import select
import signal
import socket
import struct
import subprocess
import sys
import time
import weakref
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from arcs.errors import ArcsError
from arcs.rewards.base import MAX_QUERY_ROWS, RewardCall
from arcs.rewards.sandbox.gate import RewardRejected
from arcs.rewards.sandbox.output import (
    MAX_MAGNITUDE,
    RESTATED_TOTAL,
    RewardOutputError,
    check_encoded,
    check_output,
    drop_restated_total,
)
from arcs.rewards.sandbox.text import quote
from arcs.rewards.sandbox.wire import FAST, JSON, PICKLED, PROGRESS, Packer, unpack_results

_HEADER = struct.Struct(">I")
MAX_MESSAGE_BYTES = 1 << 20
_FAST_TAG = FAST[0]
_QUERY_DTYPES = frozenset({"<f4", "<f8", "<i4", "<i8"})
_MAX_QUERIES_PER_PUMP = 64  # victim queries pump() answers before it leaves the rest to collect()
_ANSWER_BYTES = 16 * 1024  # more than the JSON answer to one call can hold (32 names of 64 characters)


class RewardCodeError(ArcsError):
    """Generated reward code misbehaved (the candidate is stopped with this one-line reason)."""


class SandboxUnavailable(ArcsError):
    """This machine cannot put the OS boundary around generated code."""


@dataclass(frozen=True)
class Limits:
    """What generated code may spend (defaults suit training; validation passes its own)."""

    call_timeout_s: float = 1.0  # one compute or reset call
    episode_timeout_s: float = 60.0  # the trainer's total wait on reward code during one episode of an env
    start_timeout_s: float = 30.0  # the worker's start-up (interpreter, numpy, lockdown); loading: per call
    memory_mb: int = 1024  # address space above what the worker maps after its imports
    cpu_s: int = 86_400  # RLIMIT_CPU of the worker
    output_bytes: int = 64 * 1024  # the worker's stdout + stderr, kept in its log file
    deadline: float | None = None  # wall-clock time (time.time()) no wait goes past: the run's --time-limit


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # its own session: the worker and anything it could start
        except (ProcessLookupError, PermissionError):
            pass
        try:
            proc.kill()
        except ProcessLookupError:
            pass
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        pass


def _text(value: Any) -> str:
    return value if type(value) is str else "?"


def _clean(text: Any, limit: int = 300) -> str:
    """Untrusted text from the worker as one printable ASCII line (other characters escaped)."""
    s = "".join(c if c.isprintable() else " " for c in str(text)).encode("ascii", "backslashreplace").decode()
    return s if len(s) <= limit else s[:limit] + "..."


class RewardWorker:
    """``n`` instances of one reward source in a sandboxed worker process.

    ``label`` names the reward in errors; ``log_path`` receives the worker's
    captured output (else it is discarded); ``gate=False`` skips the AST gate
    inside the worker (tests only: the kernel filter must hold on its own);
    ``require_sandbox=False`` runs the worker even where it cannot lock itself
    down (``--unsafe-in-process`` validation), recording that in :attr:`layers`.
    """

    def __init__(self, source: str, n: int, label: str = "reward", limits: Limits = Limits(),
                 log_path: Path | None = None, gate: bool = True, require_sandbox: bool = True) -> None:
        self.label, self.n, self.limits = label, int(n), limits
        self.victim_queries: list[Callable[[np.ndarray], Any] | None] = [None] * self.n
        self.calls = [0] * self.n
        self._keys: list[tuple[str, ...] | None] = [None] * self.n
        self._episode_wait = [0.0] * self.n
        self._outstanding: deque[tuple[str, int, int]] = deque()
        self._results: list[tuple[int, float, dict[str, float]]] = []  # taken in, not yet collected
        self._buf = bytearray()  # what the worker sent; frames before _pos are read
        self._pos = 0
        self._out = bytearray()
        self._packer = Packer()
        self.layers: list[str] = []
        self._start(log_path, require_sandbox)
        self._finalizer = weakref.finalize(self, _kill, self.proc)
        self._send(("load", source, self.n, gate))
        self._outstanding.append(("load", 0, 0))
        self.collect()

    # -- process ---------------------------------------------------------------------------------
    def _start(self, log_path: Path | None, require: bool) -> None:
        import arcs

        mine, theirs = socket.socketpair()
        self._sock = mine
        mine.setblocking(False)
        self.fd = mine.fileno()
        # the call the worker is running, written by it before each call (wire.PROGRESS): errors name it
        progress_fd = os.memfd_create("arcs-reward-progress", os.MFD_CLOEXEC)
        os.ftruncate(progress_fd, PROGRESS.size)
        self._progress = mmap.mmap(progress_fd, PROGRESS.size)
        PROGRESS.pack_into(self._progress, 0, -1, 0)
        root = str(Path(arcs.__file__).resolve().parent.parent)
        cfg = {"fd": theirs.fileno(), "progress_fd": progress_fd, "memory_mb": self.limits.memory_mb, "cpu_s": int(self.limits.cpu_s),
               "flush_s": self.limits.call_timeout_s / 4,
               "output_bytes": self.limits.output_bytes, "parent": os.getpid(), "require": require}
        boot = (f"import sys; sys.path.insert(0, {root!r}); "
                "from arcs.rewards.sandbox.worker import main; main()")
        env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "NUMEXPR_NUM_THREADS": "1", "PYTHONDONTWRITEBYTECODE": "1"}
        out: Any = subprocess.DEVNULL
        if log_path is not None:
            log_path.parent.mkdir(parents=True, exist_ok=True)
            out = open(log_path, "wb")  # noqa: SIM115 - handed to the child, closed below
        try:
            self.proc = subprocess.Popen([sys.executable, "-I", "-c", boot, json.dumps(cfg)], env=env, cwd="/",
                                         stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                         pass_fds=(theirs.fileno(), progress_fd), close_fds=True,
                                         start_new_session=True)
        finally:
            theirs.close()
            os.close(progress_fd)
            if out is not subprocess.DEVNULL:
                out.close()
        hello = self._json(*self._frame(self.limits.start_timeout_s, "the worker's start-up"),
                           "the worker's start-up")
        if type(hello) is not dict or hello.get("ready") is not True:
            why = quote(hello.get("error") if type(hello) is dict else hello)
            self.close()
            raise SandboxUnavailable(f"generated reward code needs the OS sandbox, which this machine cannot "
                                     f"provide: {why}. Pass --unsafe-in-process to run it without an OS "
                                     "boundary (the run's report says so)")
        self.layers = [quote(x, 200)[1:-1] for x in hello.get("layers", [])][:10]

    @property
    def pid(self) -> int:
        return self.proc.pid

    def close(self) -> None:
        """Kill the worker (SIGKILL) and wait for it; idempotent."""
        _kill(self.proc)
        try:
            self._sock.close()
        except OSError:
            pass

    def _died(self, what: str) -> RewardCodeError:
        if what.startswith(("compute call", "reset()")):
            what = self._running() or what  # the call it was running (its answers before may be unsent)
        _kill(self.proc)
        code = self.proc.returncode
        how = (f"was killed by {signal.Signals(-code).name}" if code is not None and code < 0 and
               -code in signal.Signals._value2member_map_ else f"ended with exit code {code}")
        hint = _death_hint(code)
        return RewardCodeError(f"{self.label}: the reward worker {how} during {what}{hint}")

    def _running(self) -> str | None:
        """The call the worker said it started last (None before any): with deferred rewards the
        trainer may be waiting on an older call the worker has answered but not yet sent."""
        i, n = PROGRESS.unpack_from(self._progress, 0)
        if not 0 <= i < self.n or n < -1 or n == 0 or n > self.calls[i]:
            return None  # nothing yet, or a value no honest worker writes
        return _what("reset" if n == -1 else "compute", i, n)

    def _timeout(self, what: str, limit: float, kind: str) -> Exception:
        if what.startswith(("compute call", "reset()")):
            what = self._running() or what
        self.close()
        if kind == "run":
            from arcs.runs.budget import TimeLimitReached

            return TimeLimitReached(f"the run reached its time limit during {what} of {self.label}; "
                                    "the reward worker was killed")
        return RewardCodeError(f"{self.label}: {what} ran past its limit of {limit:g} s "
                               f"({kind}); the reward worker was killed")

    # -- frames ----------------------------------------------------------------------------------
    def _send(self, obj: Any, data: bytes | None = None) -> None:
        """Queue one operation (written at the next :meth:`_flush`: one write per vector-env step)."""
        if data is None:
            data = PICKLED + pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        self._out += _HEADER.pack(len(data))
        self._out += data
        if len(self._out) > MAX_MESSAGE_BYTES:
            self._flush()

    def _flush(self) -> None:
        data, self._out = self._out, bytearray()
        view = memoryview(data)
        blocked: list[float] = []  # [end, bytes buffered when the write first blocked]
        while view:
            try:
                view = view[os.write(self.fd, view):]
            except BlockingIOError:
                self._wait_writable(blocked)
            except (BrokenPipeError, ConnectionResetError):
                raise self._died("a call") from None

    def _wait_writable(self, blocked: list[float]) -> None:
        """Wait until the worker reads, taking in what it sends meanwhile (it may be writing too).

        A worker that reads nothing but keeps sending bytes cannot hold the trainer here: the write
        may last at most the limits of every call queued before it (each call has that long), never
        past the run's deadline, and the worker may send meanwhile no more than those calls' answers.
        """
        lim = self.limits
        if not blocked:
            total = lim.call_timeout_s * (len(self._outstanding) + 1)
            if lim.deadline is not None:
                total = min(total, max(lim.deadline - time.time(), 0.0))
            blocked += [time.monotonic() + total, float(len(self._buf) - self._pos)]
        # silence allowed while blocked: one call's limit plus the worker's batching of its answers
        # (it writes them at most every call_timeout_s / 4, :func:`.worker.main`) and a margin
        left = min(blocked[0] - time.monotonic(), 1.5 * lim.call_timeout_s)
        poller = select.poll()
        poller.register(self.fd, select.POLLOUT | select.POLLIN)
        t0 = time.monotonic()
        ready = left > 0 and poller.poll(max(1, int(1000 * left) + 1))
        if self._outstanding and self._outstanding[0][0] != "load":  # the wait is the oldest call's env's
            self._episode_wait[self._outstanding[0][1]] += time.monotonic() - t0
        if not ready:
            kind = "run" if lim.deadline is not None and time.time() >= lim.deadline else "the worker stopped reading"
            raise self._timeout("a call", lim.call_timeout_s, kind)
        self._drain()
        if len(self._buf) - self._pos - blocked[1] > _ANSWER_BYTES * (len(self._outstanding) + 1) + MAX_MESSAGE_BYTES:
            self.close()
            raise RewardCodeError(f"{self.label}: the reward worker sent more than the answers to its calls "
                                  "while it read none of them (protocol error); it was killed")

    def _drain(self) -> bool:
        """Read what has arrived (no waiting); False when the worker closed its end."""
        if self._pos:
            del self._buf[:self._pos]
            self._pos = 0
        try:
            chunk = os.read(self.fd, 1 << 16)
        except BlockingIOError:
            return True
        except ConnectionResetError:
            chunk = b""
        self._buf += chunk
        return bool(chunk)

    def _next(self, what: str) -> tuple[int, int] | None:
        """Where the next answer's bytes lie in ``_buf`` if it has fully arrived (None otherwise); no waiting.

        The bounds are valid until the next read (:meth:`_drain`)."""
        buf, pos = self._buf, self._pos
        if len(buf) - pos < 4 or len(buf) - pos < 4 + _HEADER.unpack_from(buf, pos)[0]:
            self._drain()
            buf, pos = self._buf, self._pos
        if len(buf) - pos < 4:
            return None
        (n,) = _HEADER.unpack_from(buf, pos)
        if n > MAX_MESSAGE_BYTES or n == 0:
            self.close()
            raise RewardCodeError(f"{self.label}: the reward worker sent a {n}-byte message during "
                                  f"{what} (protocol error); it was killed")
        if len(buf) - pos < 4 + n:
            return None
        self._pos = pos + 4 + n
        return pos + 4, pos + 4 + n

    def _frame(self, timeout: float, what: str, kind: str = "per call",
               shown: float | None = None) -> tuple[int, int]:
        """The bounds of the worker's next answer (see :meth:`_next`), waiting at most ``timeout`` seconds
        (``shown``: the limit the error names, when the wait is what is left of it)."""
        end = time.monotonic() + timeout
        poller = None
        while True:
            frame = self._next(what)
            if frame is not None:
                return frame
            left = end - time.monotonic()
            if left <= 0:
                raise self._timeout(what, timeout if shown is None else shown, kind)
            if poller is None:
                poller = select.poll()
                poller.register(self.fd, select.POLLIN)
            if poller.poll(max(1, int(1000 * left) + 1)) and not self._drain():
                raise self._died(what)

    def _json(self, start: int, end: int, what: str) -> Any:
        """The JSON answer in ``_buf[start:end]``."""
        data = bytes(self._buf[start:end])
        try:
            if data[:1] != JSON:
                raise ValueError("not a JSON answer")
            return json.loads(data[1:])
        except (ValueError, RecursionError):
            self.close()
            raise RewardCodeError(f"{self.label}: the reward worker sent an unreadable message "
                                  f"during {what}; it was killed") from None

    # -- calls -----------------------------------------------------------------------------------
    def submit_reset(self, i: int) -> None:
        """Queue ``reset()`` of instance ``i`` (sent and answered at the next :meth:`collect`)."""
        self._send(("reset", i))
        self._outstanding.append(("reset", i, 0))

    def submit(self, i: int, call: RewardCall) -> None:
        """Queue one ``compute`` of instance ``i`` (the worker gets copies of the arrays)."""
        self.calls[i] += 1
        data = self._packer.pack(i, call, self._send)
        self._send(None if data is not None else
                   ("compute", i, call.s1, call.s2, call.a2, call.victory_status, call.s_o, call.reward_adv,
                    call.reward_opp, call.outcome, call.episode_step, call.win_rate), data)
        self._outstanding.append(("compute", i, self.calls[i]))

    def pump(self, min_bytes: int = 0) -> None:
        """Without waiting: once at least ``min_bytes`` of calls are queued, send them and take in every
        answer that has arrived (victim queries answered); :meth:`collect` returns the results.
        Deferred rewards call this each step, so the worker computes while the envs step and the
        trainer never waits on it mid-rollout; sending in chunks wakes the worker less often."""
        if len(self._out) < min_bytes:
            return
        self._flush()
        queries = 0
        while self._outstanding:
            frame = self._next("an answer")
            if frame is None:
                return
            if not self._take(*frame):
                queries += 1
                if queries >= _MAX_QUERIES_PER_PUMP:  # the rest waits for collect(), under the call's limit
                    return

    def collect(self) -> list[tuple[int, float, dict[str, float]]]:
        """Wait for every queued call; ``(instance, reward, components)`` of the computes, in order
        (those :meth:`pump` took in first)."""
        self._flush()
        head: tuple[str, int, int] | None = None  # the call whose deadline is ``end``
        end, limit, what, why = 0.0, 0.0, "", ""
        while self._outstanding:
            top = self._outstanding[0]
            frame = self._next("an answer")
            if frame is None:
                if top is not head:
                    head, (limit, what, why) = top, self._limit(*top)
                    end = time.monotonic() + limit
                t0 = time.monotonic()
                try:
                    frame = self._frame(end - t0, what, why, limit)
                finally:
                    if top[0] != "load":
                        self._episode_wait[top[1]] += time.monotonic() - t0
            if not self._take(*frame):
                # a victim query: the call it came from is still running, and its time limit (from
                # the first wait or query on it) holds however many queries it sends
                if top is not head:
                    head, (limit, what, why) = top, self._limit(*top)
                    end = time.monotonic() + limit
                elif time.monotonic() > end:
                    raise self._timeout(what, limit, why)
        out, self._results = self._results, []
        if any(RESTATED_TOTAL in c for _, _, c in out):
            out = [self._restated(i, r, c) if RESTATED_TOTAL in c else (i, r, c) for i, r, c in out]
        return out

    def _restated(self, i: int, r: float, comps: dict[str, float]) -> tuple[int, float, dict[str, float]]:
        try:
            return i, r, drop_restated_total(r, comps)
        except RewardOutputError as exc:
            raise self._bad_value(f"compute call {self.calls[i]} of env {i}", exc) from None

    def _take(self, start: int, end: int) -> bool:
        """Handle the answer frame ``_buf[start:end]`` to the oldest outstanding call(s); False when it
        was a victim query (no call answered)."""
        out = self._results
        if self._buf[start] == _FAST_TAG:
            self._fast(start + 1, end, out)
            return True
        kind, i, n = self._outstanding[0]
        msg = self._json(start, end, "an answer")
        if type(msg) is dict and "query" in msg:
            self._answer(msg)
            return False
        self._outstanding.popleft()
        if kind == "compute" and type(msg) is list:
            try:
                r, comps = check_encoded(msg, self._keys[i])
            except RewardOutputError as exc:
                raise self._bad_value(_what(kind, i, n), exc) from None
            self._keys[i] = tuple(comps)
            out.append((i, r, comps))
            return True
        if type(msg) is dict and "error" in msg:
            raise self._error(msg, kind, _what(kind, i, n))
        if type(msg) is not dict or kind == "compute":
            self.close()
            raise RewardCodeError(f"{self.label}: the reward worker sent a malformed answer to "
                                  f"{_what(kind, i, n)}; it was killed")
        if kind == "reset":
            self._episode_wait[i] = 0.0  # a new episode: its waits count from here
        return True

    def _bad_value(self, what: str, exc: Exception) -> RewardCodeError:
        """The candidate's failure for a bad result: one printable line (the reason quotes what the
        worker sent, which a worker taken over by the code may have filled with escape codes)."""
        return RewardCodeError(f"{self.label}: {what} returned a bad value: {quote(exc, 400)}")

    def _fast(self, start: int, end: int, out: list[tuple[int, float, dict[str, float]]]) -> None:
        """The results in the :data:`.wire.FAST` frame ``_buf[start:end]``, checked against the calls they answer."""
        values = unpack_results(self._buf, start, end)
        if values is None or not values:
            self._malformed()
        bounded = all(-MAX_MAGNITUDE <= v <= MAX_MAGNITUDE for v in values)  # NaN is out of bounds too
        k = 0
        while k < len(values):
            kind, i, n = self._outstanding[0] if self._outstanding else ("none", 0, 0)
            keys = self._keys[i] if kind == "compute" else None
            if keys is None or k + 3 + len(keys) > len(values) or values[k] != i or values[k + 1] != len(keys):
                self._malformed(kind, i, n)
            r, comps = values[k + 2], dict(zip(keys, values[k + 3:k + 3 + len(keys)], strict=True))
            if not bounded:
                try:
                    check_output((r, comps), keys)
                except RewardOutputError as exc:
                    raise self._bad_value(_what(kind, i, n), exc) from None
            self._outstanding.popleft()
            out.append((i, r, comps))
            k += 3 + len(keys)

    def _malformed(self, kind: str = "", i: int = 0, n: int = 0) -> NoReturn:
        self.close()
        what = _what(kind, i, n) if kind in ("compute", "reset", "load") else "a call"
        raise RewardCodeError(f"{self.label}: the reward worker sent a malformed answer to {what}; it was killed")

    def _limit(self, kind: str, i: int, n: int) -> tuple[float, str, str]:
        """(seconds, what, which limit) for waiting on the answer to call ``n`` of instance ``i``: the
        per-call limit, what is left of its env's episode budget, and the run's deadline."""
        limit, why = self.limits.call_timeout_s * (self.n if kind == "load" else 1), "per call"
        ep_left = self.limits.episode_timeout_s - self._episode_wait[i] if kind != "load" else limit
        if ep_left < limit:
            limit, why = max(ep_left, 0.0), f"{self.limits.episode_timeout_s:g} s per episode"
        if self.limits.deadline is not None and self.limits.deadline - time.time() < limit:
            limit, why = max(self.limits.deadline - time.time(), 0.0), "run"
        return limit, _what(kind, i, n), why

    def _error(self, msg: dict[str, Any], kind: str, what: str) -> Exception:
        raw, exc_kind = _text(msg.get("error", "?")), _clean(msg.get("kind", ""), 60)
        if kind == "load":
            self.close()
            if exc_kind == "RewardRejected" and ": " in raw:  # the gate's own verdict, made in the worker
                return RewardRejected(_clean(raw.split(": ", 1)[1], 400))
            return RewardRejected(f"reward code failed while loading: {quote(raw)}")
        if exc_kind == "MemoryError":
            return RewardCodeError(f"{self.label}: {what} ran out of memory (limit {self.limits.memory_mb} MB)")
        if exc_kind == "QueryTooLarge":
            return RewardCodeError(f"{self.label}: {what} asked victim_query about an observation too large to "
                                   f"send (at most {MAX_QUERY_ROWS} rows of the victim's observation)")
        if exc_kind == "OutputTooLarge":
            return RewardCodeError(f"{self.label}: {what} returned a result too large to send")
        return RewardCodeError(f"{self.label}: {what} raised {quote(raw)}")

    def _answer(self, msg: dict[str, Any]) -> None:
        """Answer a victim query from the worker with the real victim (trusted code, checked input)."""
        i = msg.get("query")
        t0 = time.monotonic()
        try:
            query = self.victim_queries[i] if type(i) is int and 0 <= i < self.n else None
            if query is None:
                raise ValueError("no victim to query")
            dtype, shape, data = msg.get("dtype"), msg.get("shape"), msg.get("data")
            if dtype not in _QUERY_DTYPES or type(shape) is not list or not all(type(d) is int and d >= 1
                                                                                for d in shape):
                raise ValueError("the observation must be a non-empty float or int array")
            if len(shape) not in (1, 2) or (len(shape) == 2 and shape[0] > MAX_QUERY_ROWS):
                raise ValueError(f"the observation must have shape (D,) or (k, D) with k <= {MAX_QUERY_ROWS}")
            raw = bytes.fromhex(data) if type(data) is str else b""
            if len(raw) != int(np.prod(shape)) * np.dtype(dtype).itemsize:
                raise ValueError("the observation's data does not match its shape")
            obs = np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape).copy()
            reply: tuple[str, Any] = ("answer", np.asarray(query(obs)))
        except Exception as exc:  # noqa: BLE001 - a bad query fails inside the reward code, not here
            reply = ("refused", _clean(f"{type(exc).__name__}: {exc}", 200))
        if type(i) is int and 0 <= i < self.n:
            self._episode_wait[i] += time.monotonic() - t0  # the trainer's work for the code: its budget too
        self._send(reply)
        self._flush()


def _death_hint(code: int | None) -> str:
    """What a worker's exit status says about why it died."""
    if code is None or code >= 0:
        return ""
    sig = -code
    if sig in (signal.SIGSEGV, signal.SIGBUS, signal.SIGILL, signal.SIGFPE, signal.SIGABRT):
        return " (it crashed: a fault in native code, not a limit)"
    if sig == signal.SIGXCPU:
        return " (its CPU-time limit)"
    if sig == signal.SIGSYS:
        return " (it made a system call the sandbox forbids)"
    if sig == signal.SIGKILL:
        return " (killed: its memory limit, or by another process)"
    return ""


def _what(kind: str, i: int, n: int) -> str:
    return (f"compute call {n} of env {i}" if kind == "compute" else
            f"reset() of env {i}" if kind == "reset" else "the loading of the reward code")


class WorkerSlot:
    """The reward of env ``i`` of a vector env: its calls are queued for the shared worker (``deferred``)."""

    deferred = True

    def __init__(self, worker: RewardWorker, i: int) -> None:
        self.worker, self.i = worker, i

    @property
    def context(self) -> Any:
        return None

    @context.setter
    def context(self, ctx: Any) -> None:
        self.worker.victim_queries[self.i] = ctx.victim_query

    def submit(self, call: RewardCall) -> None:
        self.worker.submit(self.i, call)

    def reset(self) -> None:
        self.worker.submit_reset(self.i)


class WorkerReward:
    """A reward function for one env whose code runs in its own sandbox worker (one round trip a call)."""

    def __init__(self, source: str, label: str = "reward", limits: Limits = Limits(),
                 log_path: Path | None = None) -> None:
        self.worker = RewardWorker(source, 1, label, limits, log_path)
        self._ctx: Any = None

    @property
    def context(self) -> Any:
        return self._ctx

    @context.setter
    def context(self, ctx: Any) -> None:
        self._ctx = ctx
        self.worker.victim_queries[0] = ctx.victim_query

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        ctx = self._ctx
        facts = (ctx.outcome.value if ctx.outcome else None, ctx.episode_step, ctx.win_rate) if ctx else (None, 1, 0.0)
        self.worker.submit(0, RewardCall(s1, s2, a2, victory_status, s_o, reward_adv, reward_opp, *facts))
        _, r, comps = self.worker.collect()[0]
        return r, comps

    def reset(self) -> None:
        self.worker.submit_reset(0)
        self.worker.collect()

    def close(self) -> None:
        self.worker.close()
