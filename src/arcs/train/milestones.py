"""Milestones of a long run: the attacker kept and evaluated at set step counts.

A run with ``eval_at: [1000000, 2000000, 5000000]`` keeps, at the first rollout end at or past
each step count below its budget, the attacker and its normalisation in
``milestones/step_<N>/`` and evaluates it there (``eval.json``, the run's own evaluation
episodes and seeds).  The final attacker is the run's own ``eval.json``.  A milestone that
was saved but not yet evaluated when the run stopped is evaluated when it resumes, so no
finished training is lost and no milestone is evaluated twice.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from arcs.runs.folder import write_json

# evaluate(model zip, vecnormalize pkl) -> the evaluation record to keep
Evaluate = Callable[[Path, Path | None], dict[str, Any]]

FOLDER = "milestones"


def milestone_dir(run_path: Path, steps: int) -> Path:
    return run_path / FOLDER / f"step_{int(steps):09d}"


def pending(run_path: Path) -> list[Path]:
    """Milestone folders whose attacker is saved but not evaluated."""
    root = run_path / FOLDER
    if not root.is_dir():
        return []
    return sorted(d for d in root.iterdir()
                  if (d / "milestone.json").is_file() and not (d / "eval.json").is_file())


def evaluate_pending(run_path: Path, evaluate: Evaluate, log: Callable[[str], Any] = print) -> None:
    """Evaluate every milestone a stopped run saved but did not evaluate."""
    for d in pending(run_path):
        log(f"milestone {d.name}: evaluating the attacker saved before the run stopped")
        _evaluate_into(d, evaluate)


def read_milestones(run_path: Path) -> list[dict[str, Any]]:
    """The evaluated milestones of a run, by step count (each record holds ``timesteps``)."""
    root = run_path / FOLDER
    out = []
    if root.is_dir():
        for d in sorted(root.iterdir()):
            p = d / "eval.json"
            if p.is_file():
                try:
                    out.append(json.loads(p.read_text()))
                except (OSError, ValueError):
                    continue
    return sorted(out, key=lambda r: r.get("timesteps", 0))


def _evaluate_into(folder: Path, evaluate: Evaluate) -> dict[str, Any]:
    info = json.loads((folder / "milestone.json").read_text())
    norm = folder / "vecnormalize.pkl"
    record = evaluate(folder / "attacker.zip", norm if norm.is_file() else None)
    record.update(timesteps=info["timesteps"], milestone=info["milestone"])
    write_json(folder / "eval.json", record)
    return record


class Milestones(BaseCallback):
    """Keeps and evaluates the attacker at each of ``at`` (step counts below ``budget``)."""

    def __init__(self, run_path: Path, at: Sequence[int], budget: int, evaluate: Evaluate,
                 log: Callable[[str], Any] = print) -> None:
        super().__init__()
        self.run_path, self.evaluate, self.log = run_path, evaluate, log
        self.todo = sorted({int(m) for m in at if 0 < int(m) < budget})

    def _init_callback(self) -> None:
        # a milestone already kept (before a crash and resume) is finished work: never redone
        self.todo = [m for m in self.todo if not (milestone_dir(self.run_path, m) / "milestone.json").is_file()]

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        rollout = int(getattr(self.model, "n_steps", 1)) * int(self.model.n_envs)
        while self.todo and self.num_timesteps >= self.todo[0]:
            m = self.todo.pop(0)
            if self.num_timesteps - m >= rollout:  # resumed far past it: this is not that attacker
                self.log(f"milestone {m:,} steps: skipped, the run resumed at {self.num_timesteps:,} steps")
                continue
            self._keep(m)

    def _keep(self, m: int) -> None:
        folder = milestone_dir(self.run_path, m)
        folder.mkdir(parents=True, exist_ok=True)
        self.model.save(folder / "attacker.zip")
        venv = self.model.get_env()
        if isinstance(venv, VecNormalize):
            venv.save(str(folder / "vecnormalize.pkl"))
        write_json(folder / "milestone.json", {"milestone": m, "timesteps": int(self.num_timesteps)})
        record = _evaluate_into(folder, self.evaluate)
        att = record.get("results", {}).get("attacker", {}).get("success_rate", {})
        self.log(f"milestone {m:,} steps (at {self.num_timesteps:,}): success "
                 f"{att.get('value', float('nan')):.3f} [{att.get('low', float('nan')):.3f}, "
                 f"{att.get('high', float('nan')):.3f}] over {record.get('episodes')} episodes ({folder})")
