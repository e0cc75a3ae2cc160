"""The run folder: every run's config, seeds, versions, metrics, checkpoints and results.

Layout::

    RUN/
      config.json        resolved configuration (what was asked, with defaults filled in)
      versions.json      python, platform and package versions, arcs git commit if known
      status.json        state of the run: running / finished / failed, with timestamps
      metrics.jsonl      one JSON object per PPO rollout (win rate, lengths, reward components)
      tb/                TensorBoard event files
      checkpoints/       model + VecNormalize + progress, written atomically
      attacker.zip       the final attacker (stable-baselines3 PPO)
      vecnormalize.pkl   its observation-normalisation statistics
      eval.json          evaluation of the final attacker and the reference attackers

An existing folder is never overwritten: starting a run in one raises unless
``resume`` is asked for, and resuming checks the saved config.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from arcs.errors import RunFolderError

_PACKAGES = ("arcs", "numpy", "torch", "stable-baselines3", "gymnasium", "mujoco", "highway-env", "openai", "ray")


def write_json(path: Path, obj: Any) -> None:
    """Write JSON atomically (temp file + rename), so a crash never leaves half a file."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2, sort_keys=False, default=_default)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_json(path: Path) -> Any:
    with open(path) as f:
        return json.load(f)


def _default(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "value"):
        return o.value
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def package_versions() -> dict[str, str]:
    """Versions of the packages that decide a run's numbers."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    try:
        here = Path(__file__).resolve().parent
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        if commit.returncode == 0:
            out["arcs_commit"] = commit.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return out


@dataclass
class RunFolder:
    """A run's folder on disk."""

    path: Path

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def tensorboard(self) -> Path:
        return self.path / "tb"

    @property
    def metrics_path(self) -> Path:
        return self.path / "metrics.jsonl"

    @classmethod
    def create(cls, path: str | Path, config: dict[str, Any]) -> RunFolder:
        """Make a new run folder; refuse one that already holds anything."""
        path = Path(path)
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise RunFolderError(
                f"run folder {path} already exists; pass --resume to continue it or choose another --out"
            )
        path.mkdir(parents=True, exist_ok=True)
        run = cls(path)
        run.checkpoints.mkdir()
        write_json(path / "config.json", config)
        write_json(path / "versions.json", package_versions())
        run.set_status("running")
        return run

    @classmethod
    def open(cls, path: str | Path) -> RunFolder:
        """Open an existing run folder (for resume, eval or reports)."""
        path = Path(path)
        if not (path / "config.json").is_file():
            raise RunFolderError(f"{path} is not an arcs run folder (no config.json)")
        return cls(path)

    def config(self) -> dict[str, Any]:
        """The run's resolved configuration; an unreadable file is a one-line :class:`RunFolderError`."""
        path = self.path / "config.json"
        try:
            data = read_json(path)
        except (OSError, ValueError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else f"not valid JSON ({exc})"
            raise RunFolderError(f"{path} cannot be read: {why}. The folder's checkpoints and results are "
                                 "kept; restore config.json (e.g. from a copy of the run) to use it") from None
        if not isinstance(data, dict):
            raise RunFolderError(f"{path} does not hold a configuration (a JSON object)")
        return data

    def set_status(self, state: str, **extra: Any) -> None:
        """Record the folder's state (``running``, ``finished``, ``failed``, ...) with its details
        (e.g. ``error``); the details of an earlier state are dropped, its history is kept."""
        status_path = self.path / "status.json"
        old: dict[str, Any] = read_json(status_path) if status_path.is_file() else {}
        now = time.time()
        history = [*old.get("history", []), {"state": state, "time": now}]
        write_json(status_path, {"created": old.get("created", now), "state": state, "updated": now, **extra,
                                 "history": history})

    def status(self) -> dict[str, Any]:
        p = self.path / "status.json"
        return read_json(p) if p.is_file() else {}

    def finished(self) -> bool:
        """Whether the run finished and wrote its evaluation (``--resume`` then only re-reports it)."""
        return self.status().get("state") == "finished" and (self.path / "eval.json").is_file()

    def write(self, name: str, obj: Any) -> Path:
        p = self.path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        write_json(p, obj)
        return p

    def read(self, name: str) -> Any:
        return read_json(self.path / name)

    def append_metrics(self, row: dict[str, Any]) -> None:
        self.append_jsonl("metrics.jsonl", row)

    def append_jsonl(self, name: str, row: dict[str, Any]) -> None:
        """Append one JSON row to ``name`` and flush it to disk."""
        with open(self.path / name, "a") as f:
            f.write(json.dumps(row, default=_default) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def metrics(self) -> list[dict[str, Any]]:
        return self.read_jsonl("metrics.jsonl")

    def read_jsonl(self, name: str) -> list[dict[str, Any]]:
        """The rows of ``name`` (none if it does not exist); a torn last line from a crash is dropped."""
        path = self.path / name
        if not path.is_file():
            return []
        rows = []
        with open(path) as f:
            for line in f:
                line = line.strip()
                if line:
                    try:
                        rows.append(json.loads(line))
                    except json.JSONDecodeError:
                        break  # a torn last line from a crash
        return rows

    def truncate_metrics(self, max_timesteps: int) -> None:
        """Keep only the metric rows at or before ``max_timesteps`` (used on resume)."""
        rows = [r for r in self.metrics() if r.get("timesteps", 0) <= max_timesteps]
        tmp = self.metrics_path.with_name("metrics.jsonl.tmp")
        with open(tmp, "w") as f:
            for r in rows:
                f.write(json.dumps(r, default=_default) + "\n")
        os.replace(tmp, self.metrics_path)
