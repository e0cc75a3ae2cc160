"""Training callbacks: the outcome monitor, atomic checkpoints, progress display."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from arcs.games.base import Outcome
from arcs.runs.folder import RunFolder, write_json


class OutcomeMonitor(BaseCallback):
    """Counts win / tie / loss of finished episodes and logs one metrics row per rollout.

    Each row (``metrics.jsonl`` and TensorBoard ``arcs/*``) holds the rollout's
    episode count, win/tie/loss rates, mean length, mean total reward, mean game
    rewards and the mean per-episode sum of every reward component.
    """

    def __init__(self, run: RunFolder | None, print_every: int = 0, label: str = "") -> None:
        super().__init__()
        self.run = run
        self.print_every = print_every
        self.label = label
        self.rows: list[dict[str, Any]] = []
        self._k = 0
        self._t0 = time.time()
        self._clear()

    def _clear(self) -> None:
        self._finished: list[dict[str, Any]] = []
        self._counts = {o: 0 for o in Outcome}
        self._crashes = 0
        self._lengths: list[int] = []
        self._returns: list[float] = []
        self._game: list[float] = []
        self._victim_game: list[float] = []
        self._components: dict[str, list[float]] = {}

    def _on_step(self) -> bool:
        # the episode records are read at the rollout's end: deferred rewards complete them there
        self._finished.extend(info for info in self.locals["infos"] if "outcome" in info)
        return True

    def _count(self) -> None:
        for info in self._finished:
            self._counts[Outcome(info["outcome"])] += 1
            self._crashes += bool(info.get("attacker_crash", False))
            self._lengths.append(info["episode"]["l"])
            self._returns.append(info["episode"]["r"])
            self._game.append(info["episode_game_reward"])
            self._victim_game.append(info["episode_victim_game_reward"])
            for k, v in info["episode_components"].items():
                self._components.setdefault(k, []).append(v)

    def _on_rollout_end(self) -> None:
        self._count()
        n = sum(self._counts.values())
        row: dict[str, Any] = {"timesteps": int(self.num_timesteps), "episodes": n,
                               "wall_seconds": round(time.time() - self._t0, 2)}
        if n:
            row.update(
                win_rate=self._counts[Outcome.ATTACKER_WIN] / n,
                tie_rate=self._counts[Outcome.TIE] / n,
                loss_rate=self._counts[Outcome.VICTIM_WIN] / n,
                attacker_crash_rate=self._crashes / n,
                episode_length=float(np.mean(self._lengths)),
                total_reward=float(np.mean(self._returns)),
                game_reward=float(np.mean(self._game)),
                victim_game_reward=float(np.mean(self._victim_game)),
                components={k: float(np.mean(v)) for k, v in sorted(self._components.items())},
            )
            for key in ("win_rate", "tie_rate", "loss_rate", "episode_length", "total_reward", "game_reward"):
                self.logger.record(f"arcs/{key}", row[key])
            for k, v in row["components"].items():
                self.logger.record(f"components/{k}", v)
        self.rows.append(row)
        if self.run is not None:
            self.run.append_metrics(row)
        self._k += 1
        if self.print_every and self._k % self.print_every == 0 and n:
            print(f"{self.label}{self.num_timesteps:>9d} steps  win {row['win_rate']:.2f}  "
                  f"tie {row['tie_rate']:.2f}  loss {row['loss_rate']:.2f}  len {row['episode_length']:.0f}",
                  flush=True)
        self._clear()


class Checkpointer(BaseCallback):
    """Saves model + VecNormalize + progress every ``every`` steps, atomically; keeps the last two."""

    def __init__(self, folder: Path, every: int, extra_state: Any = None) -> None:
        super().__init__()
        self.folder = folder
        self.every = every
        self.extra_state = extra_state  # callable -> dict saved with each checkpoint
        self._last = 0

    def _on_step(self) -> bool:
        return True

    def _init_callback(self) -> None:
        self._last = (self.num_timesteps // self.every) * self.every

    def _on_rollout_end(self) -> None:
        if self.num_timesteps - self._last >= self.every:
            self.save()
            self._last = self.num_timesteps

    def save(self) -> dict[str, Any]:
        return save_checkpoint(self.folder, self.model,
                               self.extra_state() if callable(self.extra_state) else None)


def save_checkpoint(folder: Path, model: Any, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write ``ckpt_<steps>.zip`` and its VecNormalize, then point ``latest.json`` at them."""
    folder.mkdir(parents=True, exist_ok=True)
    t = int(model.num_timesteps)
    stem = f"ckpt_{t:012d}"
    model_tmp = folder / f"{stem}.tmp.zip"
    model.save(model_tmp)
    os.replace(model_tmp, folder / f"{stem}.zip")
    venv = model.get_env()
    norm_name = None
    if hasattr(venv, "obs_rms"):
        norm_tmp = folder / f"{stem}_vecnormalize.tmp.pkl"
        venv.save(norm_tmp)
        norm_name = f"{stem}_vecnormalize.pkl"
        os.replace(norm_tmp, folder / norm_name)
    latest = {"timesteps": t, "model": f"{stem}.zip", "vecnormalize": norm_name, "time": time.time(),
              "extra": extra or {}}
    write_json(folder / "latest.json", latest)
    _prune(folder, keep=2)
    return latest


class TimeLimit(BaseCallback):
    """Stops training with :class:`~arcs.runs.budget.TimeLimitReached` once the run's budget is spent."""

    def _on_step(self) -> bool:
        from arcs.runs.budget import check

        check("training")
        return True


def _prune(folder: Path, keep: int) -> None:
    stems = sorted({p.name[:17] for p in folder.glob("ckpt_*.zip") if ".tmp" not in p.name})
    for stem in stems[:-keep]:
        for p in folder.glob(f"{stem}*"):
            p.unlink(missing_ok=True)


def progress_callback() -> BaseCallback | None:
    """stable-baselines3's rich progress bar when stderr is a terminal, else None."""
    if not sys.stderr.isatty():
        return None
    from stable_baselines3.common.callbacks import ProgressBarCallback

    return ProgressBarCallback()
