"""Where jobs run: a local process pool (default) or a Ray cluster, for the reward search and the grids.

A job (:class:`Job`) is a picklable callable that does its work in a process of its own and
returns (and writes to ``result_path``) a result dict: one reward candidate's training
(``arcs.search.trainer.CandidateJob``) or one grid cell (``arcs.experiments.grid.CellJob``).
A job that hangs in C code or exhausts memory only costs that job: the executor kills it
after ``timeout_s`` of wall-clock time (a job stops itself at its own budget; the kill,
:data:`KILL_GRACE_S` later, is for a hang in trusted code) or notes that it died, and reports
``job.failed(...)`` for it.  An executor is anything with ``run(jobs, timeout_s, on_done)`` and
``close()``, registered in :data:`EXECUTORS`.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from arcs.errors import ArcsError
from arcs.registry import Registry
from arcs.runs.folder import read_json, write_json


@runtime_checkable
class Job(Protocol):
    """One unit of work for an executor (picklable: it travels to a worker process or a Ray node)."""

    key: str  # unique among the jobs of one run() call
    label: str  # names it in errors

    @property
    def result_path(self) -> Path:
        """Where the job leaves its result dict (read by the executor)."""
        ...

    def __call__(self, under_ray: bool = False) -> dict[str, Any]:
        """Do the work in this (worker) process; return and write the result."""
        ...

    def failed(self, error: str, wall_s: float = 0.0) -> dict[str, Any]:
        """The result of this job when it never reported (killed, crashed worker, timed out)."""
        ...

    def resources(self) -> dict[str, Any]:
        """What a Ray task of this job declares (``num_cpus``, optionally ``memory`` in bytes)."""
        ...


OnDone = Callable[[Any, dict[str, Any]], None]


@runtime_checkable
class Executor(Protocol):
    """Runs jobs, in parallel where it can."""

    name: str

    def run(self, jobs: list[Any], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        """The results of ``jobs`` (each a :class:`Job`), in order; ``on_done(job, result)`` as each finishes."""
        ...

    def close(self) -> None:
        ...


def _entry(job: Job) -> None:
    try:
        job()
    except KeyboardInterrupt:  # the run was interrupted, the job did not fail: no verdict, so a resume redoes it
        raise SystemExit(130) from None
    except BaseException as exc:  # noqa: BLE001 - leave a result behind whatever happened
        write_json(job.result_path, job.failed(f"{job.label}: worker failed: {type(exc).__name__}: {exc}"))


def interrupted(result: dict[str, Any] | None) -> bool:
    """Whether a job's ``result.json`` only records that its run was interrupted (written by versions before
    interrupted jobs left no verdict): such a job is to be run again, not counted as failed."""
    if not result:
        return False
    return result.get("status") == "failed" and "worker failed: KeyboardInterrupt" in str(result.get("error", ""))

KILL_GRACE_S = 30.0  # a candidate stops itself at its budget; the executor kills it this much later


class LocalExecutor:
    """Up to ``workers`` job processes at once on this machine (``spawn``ed)."""

    name = "local"

    def __init__(self, workers: int = 1, poll_s: float = 0.2) -> None:
        self.workers = max(1, int(workers))
        self.poll_s = poll_s

    def run(self, jobs: list[Any], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        ctx = mp.get_context("spawn")
        pending = list(jobs)
        running: dict[str, tuple[Any, Job, float]] = {}
        done: dict[str, dict[str, Any]] = {}
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    job = pending.pop(0)
                    job.result_path.parent.mkdir(parents=True, exist_ok=True)
                    job.result_path.unlink(missing_ok=True)
                    p = ctx.Process(target=_entry, args=(job,), name=f"arcs-job-{job.key}")
                    p.start()
                    running[job.key] = (p, job, time.time())
                for key, (p, job, t0) in list(running.items()):
                    if not p.is_alive():
                        p.join()
                        done[key] = _read_verdict(job, p.exitcode, time.time() - t0)
                        del running[key]
                        if on_done is not None:
                            on_done(job, done[key])
                    elif time.time() - t0 > timeout_s + KILL_GRACE_S:
                        p.kill()
                        p.join(10)
                        res = job.failed(f"{job.label}: training ran past its wall-clock limit of "
                                         f"{timeout_s:g} s and was killed", time.time() - t0)
                        write_json(job.result_path, res)
                        done[key] = res
                        del running[key]
                        if on_done is not None:
                            on_done(job, res)
                time.sleep(self.poll_s)
        finally:
            for p, _, _ in running.values():  # interrupted: stop our own children
                p.kill()
                p.join(10)
        return [done[j.key] for j in jobs]

    def close(self) -> None:
        return None


def _read_verdict(job: Job, exitcode: int | None, wall_s: float) -> dict[str, Any]:
    p = Path(job.result_path)
    if p.is_file():
        return read_json(p)
    if exitcode == 130:  # the job stopped on an interrupt (see _entry): so does the run
        raise KeyboardInterrupt
    why = f"exit code {exitcode}" if exitcode is None or exitcode >= 0 else f"signal {-exitcode}"
    res = job.failed(f"{job.label}: the training process died without a verdict ({why}; out of memory?)", wall_s)
    write_json(p, res)
    return res


def _ray_entry(job: Job) -> dict[str, Any]:
    return job(under_ray=True)


def start_ray(address: str | None, num_cpus: int) -> bool:
    """Connect to the Ray cluster at ``address``, or start a local instance with ``num_cpus`` CPUs, unless
    Ray is already running here; whether this call started it (and so should shut it down)."""
    try:
        import ray
    except ImportError:
        raise ArcsError("--executor ray needs ray: pip install 'arcs[ray]'") from None
    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "ignore_reinit_error": True}
    if address:
        kwargs["address"] = address
    else:
        kwargs["num_cpus"] = max(1, int(num_cpus))
    try:
        ray.init(**kwargs)
    except Exception as exc:  # noqa: BLE001
        raise ArcsError(f"cannot start or reach Ray ({address or 'local'}): {exc}") from None
    return True


class RayExecutor:
    """Jobs as Ray tasks declaring each job's ``resources()``; connects to ``address`` or starts a local
    instance with ``workers`` x ``cpus_per_job`` CPUs."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int = 1, cpus_per_job: int = 1) -> None:
        self._started = start_ray(address, workers * max(1, cpus_per_job))
        import ray

        self.ray = ray
        self._remote = ray.remote(max_retries=0)(_ray_entry)

    def run(self, jobs: list[Any], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        ray = self.ray
        for job in jobs:
            job.result_path.parent.mkdir(parents=True, exist_ok=True)
        refs = {job.key: self._remote.options(**job.resources()).remote(job) for job in jobs}
        t0 = time.time()
        results: dict[str, dict[str, Any]] = {}
        waiting = dict(refs)
        while waiting:
            left = timeout_s - (time.time() - t0)
            ready, _ = ray.wait(list(waiting.values()), num_returns=1,
                                timeout=None if math.isinf(left) else max(left, 0.0))
            if not ready:
                break
            for key, ref in list(waiting.items()):
                if ref in ready:
                    job = next(j for j in jobs if j.key == key)
                    try:
                        res = ray.get(ref)
                    except Exception as exc:  # noqa: BLE001 - worker died, task failed
                        res = job.failed(f"{job.label}: Ray task failed: {type(exc).__name__}: {str(exc)[:300]}")
                    write_json(job.result_path, res)  # the worker may be on another machine
                    results[key] = res
                    del waiting[key]
                    if on_done is not None:
                        on_done(job, res)
        for key, ref in waiting.items():
            ray.cancel(ref, force=True)
            job = next(j for j in jobs if j.key == key)
            res = job.failed(f"{job.label}: training ran past its wall-clock limit of {timeout_s:g} s and was "
                             "cancelled")
            write_json(job.result_path, res)
            results[key] = res
            if on_done is not None:
                on_done(job, res)
        return [results[j.key] for j in jobs]

    def close(self) -> None:
        if self._started:
            self.ray.shutdown()
            self._started = False


EXECUTORS: Registry[Callable[..., Executor]] = Registry("executor")
EXECUTORS.register("local", "a local process pool (--workers N)", lambda: LocalExecutor)
EXECUTORS.register("ray", "Ray tasks: --ray-address ADDR or a local instance", lambda: RayExecutor, extra="ray")


def make_executor(name: str, workers: int = 1, address: str | None = None, cpus_per_job: int = 1) -> Executor:
    """The executor registered as ``name`` (``address`` and ``cpus_per_job``: Ray's)."""
    cls = EXECUTORS.get(name)
    if name == "ray":
        return cls(address=address, workers=workers, cpus_per_job=cpus_per_job)
    return cls(workers=workers)
