"""A vector env spread over the machine's cores: one shard of envs per core, stepped in parallel.

:class:`ShardedVecEnv` holds ``n`` envs in ``k`` shards.  Shard 0 lives in this
process; shards 1..k-1 each live in a worker process (started with ``spawn``).
Each shard is an ordinary vector env built by its picklable builder (a
``DummyVecEnv`` of attacker envs, or the generated-reward wrapper around one, with
its own sandbox worker), so the victims, the games and the rewards stay in the
shards and only actions, observations, rewards, dones and infos cross a pipe.

A step sends every remote shard its actions, steps shard 0 here meanwhile, then
collects the others: all cores simulate at once, and this process's core is not
idle while it waits.  Seeds, options, ``get_attr``/``set_attr``/``env_method`` go
to the shard holding each env, so the envs see exactly what a ``DummyVecEnv`` of
the same builders would give them, in the same order: the same training on the
same seed, faster.

An exception in a shard (a reward worker killed, a bad victim file) is raised
here with its own type and message; a shard process that dies is reported with
its exit code.  The run's ``--time-limit`` is handed to every shard.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
from collections.abc import Callable, Sequence
from copy import deepcopy
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from arcs.errors import ArcsError

ShardBuilder = Callable[[], VecEnv]


class ShardError(ArcsError):
    """A shard process died or could not be started."""


def usable_cores() -> int:
    """The CPU cores this process may use: those it may run on, at most ``$ARCS_CORES`` (the share a
    parent running several jobs at once gives each: ``arcs grid --workers``, the reward search)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        n = os.cpu_count() or 1
    budget = os.environ.get("ARCS_CORES", "").strip()
    if budget.isdigit() and int(budget) > 0:
        n = min(n, int(budget))
    return n


def one_blas_thread() -> None:
    """Ask processes started from now on for one BLAS thread each (one process per core: BLAS threads of
    several processes busy-waiting on the same cores slow every step; the ``arcs`` command sets the same
    before numpy is imported)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def split(n: int, k: int) -> list[range]:
    """``n`` env indices in ``k`` contiguous shards, as even as possible (the first ones one larger)."""
    k = max(1, min(k, n))
    out, start = [], 0
    for j in range(k):
        size = n // k + (j < n % k)
        out.append(range(start, start + size))
        start += size
    return out


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a :class:`ShardError` with its type and message."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - any unpicklable exception
        return ShardError(f"{type(exc).__name__}: {exc}")


def _serve(conn: Any, build: ShardBuilder, budget: tuple[float, float] | None) -> None:
    """A shard process: build the shard, then answer commands until ``close``."""
    import torch

    from arcs.runs.budget import until

    torch.set_num_threads(1)
    with until(budget):
        try:
            venv = build()
        except BaseException as exc:  # noqa: BLE001 - reported to the trainer, which raises it
            conn.send(("error", _portable(exc)))
            return
        conn.send(("ok", (venv.observation_space, venv.action_space, venv.num_envs)))
        while True:
            try:
                cmd, data = conn.recv()
            except (EOFError, OSError):  # the trainer is gone
                venv.close()
                return
            try:
                out = _command(venv, cmd, data)
            except BaseException as exc:  # noqa: BLE001
                conn.send(("error", _portable(exc)))
                continue
            conn.send(("ok", out))
            if cmd == "close":
                return


def _command(venv: VecEnv, cmd: str, data: Any) -> Any:
    if cmd == "step":
        return venv.step(data)
    if cmd == "reset":
        obs = venv.reset()
        return obs, list(getattr(venv, "reset_infos", [{}] * venv.num_envs))
    if cmd == "seed":
        return venv.seed(data)
    if cmd == "options":
        return venv.set_options(data)
    if cmd == "get_attr":
        return venv.get_attr(*data)
    if cmd == "set_attr":
        return venv.set_attr(*data)
    if cmd == "env_method":
        name, args, kwargs, indices = data
        return venv.env_method(name, *args, indices=indices, **kwargs)
    if cmd == "is_wrapped":
        return venv.env_is_wrapped(*data)
    if cmd == "collect":
        from arcs.train.collector import collect

        return collect(venv, *data)
    if cmd == "resolve":
        return venv.resolve()  # type: ignore[attr-defined]
    if cmd == "deferring":
        return bool(getattr(venv, "deferring", False))
    if cmd == "close_rewards":
        fn = getattr(venv, "close_rewards", None)
        return fn() if callable(fn) else None
    if cmd == "close":
        return venv.close()
    raise ShardError(f"unknown shard command {cmd!r}")


class _Remote:
    """One shard in a worker process."""

    def __init__(self, ctx: Any, build: ShardBuilder, index: int, budget: tuple[float, float] | None) -> None:
        self.index = index
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child, build, budget), daemon=True,
                                name=f"arcs-shard-{index}")
        self.proc.start()
        child.close()

    def send(self, cmd: str, data: Any = None) -> None:
        try:
            self.conn.send((cmd, data))
        except (BrokenPipeError, OSError):
            raise self._died() from None

    def recv(self) -> Any:
        try:
            status, out = self.conn.recv()
        except (EOFError, OSError):
            raise self._died() from None
        if status == "error":
            raise out
        return out

    def call(self, cmd: str, data: Any = None) -> Any:
        self.send(cmd, data)
        return self.recv()

    def _died(self) -> ShardError:
        self.proc.join(5)
        return ShardError(f"env shard {self.index} (process {self.proc.pid}) ended with exit code "
                          f"{self.proc.exitcode}; see the messages above")

    def stop(self) -> None:
        if self.proc.is_alive():
            try:
                self.call("close")
            except Exception:  # noqa: BLE001 - closing anyway
                pass
        self.proc.join(10)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5)
        self.conn.close()


class _Local:
    """One shard in this process, behind the same send/recv interface as :class:`_Remote`: the command
    runs when its answer is asked for, so it runs while the remote shards work on theirs."""

    def __init__(self, build: ShardBuilder) -> None:
        self.venv = build()
        self._cmd: tuple[str, Any] | None = None

    def send(self, cmd: str, data: Any = None) -> None:
        self._cmd = (cmd, data)

    def recv(self) -> Any:
        assert self._cmd is not None
        (cmd, data), self._cmd = self._cmd, None
        return _command(self.venv, cmd, data)

    def call(self, cmd: str, data: Any = None) -> Any:
        self.send(cmd, data)
        return self.recv()

    def stop(self) -> None:
        self.venv.close()


class ShardedVecEnv(VecEnv):
    """The envs of ``builders`` (one per shard, in env order) as one vector env.

    With ``local`` (the default), shard 0 runs in this process and steps while the others do;
    without, every shard has a process of its own and this one only waits for them (better where
    the policy's forward pass and the update would otherwise slow the local shard down)."""

    def __init__(self, builders: Sequence[ShardBuilder], local: bool = True) -> None:
        from arcs.runs.budget import current

        if not builders:
            raise ShardError("a sharded vector env needs at least one shard")
        one_blas_thread()  # inherited by the shard processes
        ctx = mp.get_context("spawn")
        remote = builders[1:] if local else builders
        self._shards: list[_Local | _Remote] = [_Remote(ctx, b, j, current()) for j, b in
                                                 enumerate(remote, start=1 if local else 0)]
        try:
            spaces = []
            if local:
                first = _Local(builders[0])
                self._shards.insert(0, first)
                spaces.append((first.venv.observation_space, first.venv.action_space, first.venv.num_envs))
            spaces += [r.recv() for r in self._shards if isinstance(r, _Remote)]
        except BaseException:
            self._stop_all()
            raise
        self._ranges, start = [], 0
        for _, _, size in spaces:
            self._ranges.append(range(start, start + size))
            start += size
        super().__init__(start, spaces[0][0], spaces[0][1])
        self._pending: list[list[dict[str, Any]]] = []  # the infos of each step whose rewards are deferred
        self._deferring = bool(self._shards[0].call("deferring"))
        self.closed = False

    def _all(self, cmd: str, data: Callable[[range], Any] | None = None) -> list[Any]:
        """Send ``cmd`` to every shard (``data(its env range)``), then collect the answers in shard order
        (the local shard works while the remote ones do)."""
        for sh, idx in zip(self._shards, self._ranges, strict=True):
            sh.send(cmd, data(idx) if data is not None else None)
        return [sh.recv() for sh in self._shards]

    # -- stepping -------------------------------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        for sh, idx in zip(self._shards, self._ranges, strict=True):
            sh.send("step", actions[idx.start:idx.stop])

    def step_wait(self) -> Any:
        parts = [sh.recv() for sh in self._shards]
        obs = _concat([p[0] for p in parts])
        rews = np.concatenate([p[1] for p in parts])
        dones = np.concatenate([p[2] for p in parts])
        infos = [info for p in parts for info in p[3]]
        if self._deferring:
            self._pending.append(infos)
        return obs, rews, dones, infos

    def collect(self, snap: Any, obs0: np.ndarray, rngs: list[np.random.Generator], n_steps: int) -> Any:
        """A whole rollout of every shard's envs at once (:func:`arcs.train.collector.collect` in each
        shard's process, the local shard here meanwhile), in env order."""
        from arcs.train.collector import Rollout

        parts = self._all("collect", lambda idx: (snap, obs0[idx.start:idx.stop], rngs[idx.start:idx.stop],
                                                   n_steps))
        rollout = Rollout.concat(parts)
        if self._deferring:
            self._pending.extend(rollout.infos)
        return rollout

    @property
    def deferring(self) -> bool:
        """Whether the shards' rewards arrive late (:meth:`resolve`; generated rewards in training)."""
        return self._deferring

    def resolve(self) -> Any:
        """Every shard's deferred rewards since the last call (see
        :meth:`~arcs.rewards.sandbox.vec.BatchedRewardVecEnv.resolve`), in env order; the episode
        records are written into the infos this env returned."""
        parts = self._all("resolve")
        infos, self._pending = self._pending, []
        records = []
        for (_, _, recs), idx in zip(parts, self._ranges, strict=True):
            for t, i, rec in recs:
                infos[t][idx.start + i].update(rec)
                records.append((t, idx.start + i, rec))
        records.sort(key=lambda x: (x[0], x[1]))
        return (np.concatenate([p[0] for p in parts], axis=1), np.concatenate([p[1] for p in parts], axis=1),
                records)

    def reset(self) -> Any:
        parts = self._all("reset")
        self.reset_infos = [info for _, infos in parts for info in infos]
        self._reset_seeds()
        self._reset_options()
        return _concat([obs for obs, _ in parts])

    # -- seeds, options, attributes ---------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed env ``i`` with ``seed + i``, as one ``DummyVecEnv`` would (a random base when None)."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        base = seed
        return [s for part in self._all("seed", lambda idx: base + idx.start) for s in part]

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        per_env = deepcopy([options or {}] * self.num_envs) if not isinstance(options, list) else options
        self._all("options", lambda idx: per_env[idx.start:idx.stop])

    def _shards_of(self, indices: Any) -> list[tuple[int, list[int]]]:
        """``(shard, local indices)`` for the global ``indices``, in the order given."""
        wanted = self._get_indices(indices)
        out: list[tuple[int, list[int]]] = []
        for i in wanted:
            j = next(j for j, rng in enumerate(self._ranges) if i in rng)
            if out and out[-1][0] == j:
                out[-1][1].append(i - self._ranges[j].start)
            else:
                out.append((j, [i - self._ranges[j].start]))
        return out

    def _each(self, indices: Any, cmd: str, data: Callable[[list[int]], Any]) -> list[Any]:
        out: list[Any] = []
        for j, idx in self._shards_of(indices):
            out += self._shards[j].call(cmd, data(idx)) or []
        return out

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self._each(indices, "get_attr", lambda idx: (attr_name, idx))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self._each(indices, "set_attr", lambda idx: (attr_name, value, idx))

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        return self._each(indices, "env_method", lambda idx: (method_name, method_args, method_kwargs, idx))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return self._each(indices, "is_wrapped", lambda idx: (wrapper_class, idx))

    # -- shutting down ----------------------------------------------------------------------------
    def close_rewards(self) -> None:
        """Stop every shard's reward worker (see :class:`~arcs.rewards.sandbox.vec.BatchedRewardVecEnv`)."""
        for sh in self._shards:
            if not isinstance(sh, _Remote) or sh.proc.is_alive():
                sh.call("close_rewards")

    def _stop_all(self) -> None:
        for sh in self._shards:
            sh.stop()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self._stop_all()

    @property
    def shard_sizes(self) -> list[int]:
        return [len(r) for r in self._ranges]

    @property
    def _remotes(self) -> list[_Remote]:
        return [sh for sh in self._shards if isinstance(sh, _Remote)]


def _concat(parts: list[Any]) -> Any:
    if isinstance(parts[0], dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    if isinstance(parts[0], tuple):
        return tuple(np.concatenate([p[i] for p in parts]) for i in range(len(parts[0])))
    return np.concatenate(parts)
