"""Train one candidate reward for a fixed budget, in its own process: a fresh attacker, or (``chain``)
the incumbent's attacker continued on the candidate's reward.

The candidate's final attacker is kept (``train/attacker.zip``, ``train/vecnormalize.pkl``): with
``continue_candidate`` the final training starts from the selected candidate's.

:func:`run_candidate` is what executors run.  It limits the process's memory,
trains through :func:`arcs.train.ppo.train` with the candidate's code behind
the sandbox worker, under its wall-clock budget, and writes ``result.json`` (status, error, feedback, metric rows)
atomically: its presence is what marks the training as finished on resume.
"""

from __future__ import annotations

import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.config import PPOConfig
from arcs.runs.folder import write_json
from arcs.train.attacker_env import EnvSpec


@dataclass
class CandidateJob:
    """Everything a worker needs to train one candidate (picklable)."""

    key: str  # e.g. "r2c1"
    label: str
    spec: EnvSpec  # its reward: file:FOLDER/reward.py, the candidate's (already validated) program
    ppo: PPOConfig
    steps: int
    seed: int
    folder: str  # the candidate's folder; training goes to folder/train, the verdict to folder/result.json
    n_checkpoints: int = 10
    call_timeout_s: float = 1.0
    memory_mb: int = 0
    time_limit_s: float | None = None  # the candidate's wall-clock budget (it fails past it)
    unsafe_in_process: bool = False  # --unsafe-in-process: generated code without the OS sandbox
    init_from: tuple[str, str] | None = None  # (model zip, vecnormalize) it continues; None: a fresh attacker
    lineage_steps: int = 0  # steps the attacker it continues was trained (on earlier candidates' rewards)

    @property
    def result_path(self) -> Path:
        return Path(self.folder) / "result.json"

    def __call__(self, under_ray: bool = False) -> dict[str, Any]:
        """Train the candidate here (an executor's job); under Ray without RLIMIT_AS: its workers map large
        shared-memory regions, and Ray's own memory monitor kills tasks that exhaust the node instead."""
        return run_candidate(self, limit_memory=not under_ray)

    def failed(self, error: str, wall_s: float = 0.0) -> dict[str, Any]:
        """The verdict of this candidate when its training never reported."""
        return failed_result(self, error, wall_s)

    def resources(self) -> dict[str, Any]:
        """One CPU per candidate on a Ray cluster."""
        return {"num_cpus": 1}


def _limit_memory(mb: int) -> None:
    if mb <= 0:
        return
    import resource

    try:
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        soft = mb * 1024 * 1024
        if hard != resource.RLIM_INFINITY:
            soft = min(soft, hard)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    except (ValueError, OSError):
        pass


def failed_result(job: CandidateJob, error: str, wall_s: float = 0.0) -> dict[str, Any]:
    """The verdict of a candidate whose training never reported (killed, crashed worker)."""
    return {"key": job.key, "label": job.label, "status": "failed", "error": error, "feedback": [],
            "metrics": [], "timesteps": 0, "wall_s": wall_s}


def run_candidate(job: CandidateJob, limit_memory: bool = True) -> dict[str, Any]:
    """Train the candidate and return (and write) its verdict; never raises for bad reward code."""
    import torch

    from arcs.rewards.resolve import resolve
    from arcs.rewards.sandbox import unsafe_in_process
    from arcs.runs.budget import time_limit
    from arcs.runs.folder import RunFolder
    from arcs.search.feedback import checkpoints
    from arcs.train.ppo import save_attacker, train

    t0 = time.time()
    torch.set_num_threads(1)
    if limit_memory:
        _limit_memory(job.memory_mb)
    train_dir = Path(job.folder) / "train"
    if train_dir.exists():  # an interrupted earlier attempt: start this candidate afresh
        shutil.rmtree(train_dir)
    run = RunFolder.create(train_dir, {"candidate": job.key, "steps": job.steps, "seed": job.seed,
                                       "game": job.spec.game, "victim": job.spec.victim})
    status, error, timesteps = "ok", None, 0
    try:
        with unsafe_in_process(job.unsafe_in_process), time_limit(job.time_limit_s):
            res = train(job.spec, job.ppo, job.steps, job.seed, run=run, checkpoint_every=job.steps + 1,
                        reward_factory=resolve(job.spec.reward, job.spec.game, job.spec.victim,
                                               game_kwargs=job.spec.game_kwargs, label=job.label,
                                               call_timeout_s=job.call_timeout_s, validated=True),
                        tb_name="candidate",
                        init_from=(Path(job.init_from[0]), Path(job.init_from[1])) if job.init_from else None)
        timesteps = res.timesteps
        save_attacker(res, train_dir)  # the final training can continue the selected candidate's attacker
        run.set_status("finished")
    except MemoryError:
        status, error = "failed", f"{job.label}: ran out of memory during training (limit {job.memory_mb} MB)"
    except Exception as exc:  # noqa: BLE001 - a failed candidate, not a failed search
        from arcs.rewards.sandbox import RewardCodeError, RewardRejected, SandboxUnavailable
        from arcs.runs.budget import TimeLimitReached

        status = "failed"
        if isinstance(exc, (RewardCodeError, RewardRejected, SandboxUnavailable)):
            error = str(exc)
        elif isinstance(exc, TimeLimitReached):
            error = f"{job.label}: {exc}"
        else:
            error = f"{job.label}: training failed: {type(exc).__name__}: {str(exc)[:300]}"
            (Path(job.folder) / "error.txt").write_text(traceback.format_exc())
    if status != "ok":
        run.set_status("failed", error=error)
    rows = run.metrics()
    if rows and not timesteps:
        timesteps = int(rows[-1]["timesteps"])
    result: dict[str, Any] = {"key": job.key, "label": job.label, "status": status, "error": error,
              "feedback": checkpoints(rows, job.n_checkpoints, job.steps), "metrics": rows,
              "timesteps": timesteps, "wall_s": round(time.time() - t0, 2)}
    if job.init_from:
        result["continued"] = {"attacker": job.init_from[0], "lineage_steps": job.lineage_steps + timesteps}
    write_json(job.result_path, result)
    return result
