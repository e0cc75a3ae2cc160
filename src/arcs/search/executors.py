"""Where candidate trainings run: a local process pool (default) or a Ray cluster.

Both run each candidate in a process of its own, so a candidate that hangs in
C code or exhausts memory only costs that candidate: the executor kills it
after ``timeout_s`` of wall-clock time (the candidate itself stops at its
budget; the kill, :data:`KILL_GRACE_S` later, is for a hang in trusted code)
or notes that it died, and reports a failed verdict.  An executor is anything with ``run(jobs, timeout_s)``.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from arcs.errors import ArcsError
from arcs.registry import Registry
from arcs.runs.folder import read_json, write_json
from arcs.search.trainer import CandidateJob, failed_result, run_candidate


@runtime_checkable
class Executor(Protocol):
    """Runs candidate trainings, in parallel where it can."""

    name: str

    def run(self, jobs: list[CandidateJob], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        """The verdicts of ``jobs``, in order; ``on_done(job, verdict)`` as each one finishes."""
        ...

    def close(self) -> None:
        ...


def _entry(job: CandidateJob) -> None:
    try:
        run_candidate(job)
    except BaseException as exc:  # noqa: BLE001 - leave a verdict behind whatever happened
        write_json(job.result_path, failed_result(job, f"{job.label}: worker failed: {type(exc).__name__}: {exc}"))


OnDone = Callable[[CandidateJob, dict[str, Any]], None]
KILL_GRACE_S = 30.0  # a candidate stops itself at its budget; the executor kills it this much later


class LocalExecutor:
    """Up to ``workers`` candidate processes at once on this machine (``spawn``ed)."""

    name = "local"

    def __init__(self, workers: int = 1, poll_s: float = 0.2) -> None:
        self.workers = max(1, int(workers))
        self.poll_s = poll_s

    def run(self, jobs: list[CandidateJob], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        ctx = mp.get_context("spawn")
        pending = list(jobs)
        running: dict[str, tuple[Any, CandidateJob, float]] = {}
        done: dict[str, dict[str, Any]] = {}
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    job = pending.pop(0)
                    Path(job.folder).mkdir(parents=True, exist_ok=True)
                    job.result_path.unlink(missing_ok=True)
                    p = ctx.Process(target=_entry, args=(job,), name=f"arcs-candidate-{job.key}")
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
                        res = failed_result(job, f"{job.label}: training ran past its wall-clock limit of "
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


def _read_verdict(job: CandidateJob, exitcode: int | None, wall_s: float) -> dict[str, Any]:
    p = Path(job.result_path)
    if p.is_file():
        return read_json(p)
    why = f"exit code {exitcode}" if exitcode is None or exitcode >= 0 else f"signal {-exitcode}"
    res = failed_result(job, f"{job.label}: the training process died without a verdict ({why}; "
                             "out of memory?)", wall_s)
    write_json(p, res)
    return res


def _ray_entry(job: CandidateJob) -> dict[str, Any]:
    # no RLIMIT_AS under Ray: its workers map large shared-memory regions; Ray's own memory
    # monitor kills tasks that exhaust the node's memory instead
    return run_candidate(job, limit_memory=False)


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
    """Candidates as Ray tasks (one CPU each); connects to ``address`` or starts a local instance."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int = 1) -> None:
        self._started = start_ray(address, workers)
        import ray

        self.ray = ray
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_entry)

    def run(self, jobs: list[CandidateJob], timeout_s: float, on_done: OnDone | None = None) -> list[dict[str, Any]]:
        ray = self.ray
        for job in jobs:
            Path(job.folder).mkdir(parents=True, exist_ok=True)
        refs = {job.key: self._remote.remote(job) for job in jobs}
        t0 = time.time()
        results: dict[str, dict[str, Any]] = {}
        waiting = dict(refs)
        while waiting:
            left = timeout_s - (time.time() - t0)
            ready, _ = ray.wait(list(waiting.values()), num_returns=1, timeout=max(left, 0.0))
            if not ready:
                break
            for key, ref in list(waiting.items()):
                if ref in ready:
                    job = next(j for j in jobs if j.key == key)
                    try:
                        res = ray.get(ref)
                    except Exception as exc:  # noqa: BLE001 - worker died, task failed
                        res = failed_result(job, f"{job.label}: Ray task failed: {type(exc).__name__}: "
                                                 f"{str(exc)[:300]}")
                    write_json(job.result_path, res)  # the worker may be on another machine
                    results[key] = res
                    del waiting[key]
                    if on_done is not None:
                        on_done(job, res)
        for key, ref in waiting.items():
            ray.cancel(ref, force=True)
            job = next(j for j in jobs if j.key == key)
            res = failed_result(job, f"{job.label}: training ran past its wall-clock limit of {timeout_s:g} s "
                                     "and was cancelled")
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


def make_executor(name: str, workers: int = 1, address: str | None = None) -> Executor:
    """The executor registered as ``name``."""
    cls = EXECUTORS.get(name)
    if name == "ray":
        return cls(address=address, workers=workers)
    return cls(workers=workers)
