"""The attacker files of any run folder any method writes (``arcs eval``, ``record``, ``critical``, ``transfer``).

One resolver for every command that takes a run folder as an attacker: a plain run, a CS run
(its final attacker is the fine-tuned one in ``cs/``), one of its phases (:data:`PHASES`), or a
reward-search candidate; an unfinished run gives its latest checkpoint, and says so.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError
from arcs.runs.checkpoints import usable_checkpoint
from arcs.runs.folder import RunFolder, read_json

PHASES = ("pre", "plain", "cs")  # the attacker phases of a CS run folder

# keys a run folder's config.json may carry beside the AttackConfig fields: a phase sub-folder's name,
# a search candidate's label, the command that wrote it
_FOLDER_KEYS = ("phase", "candidate", "command")


def run_attacker(run: Path, phase: str | None = None) -> tuple[dict[str, Any], Path, Path | None]:
    """(config, attacker.zip, its VecNormalize statistics) of any run folder any method writes.

    ``run``: a plain run (baseline1, baseline2, ar), a CS run (baseline1cs, baseline2cs, arcs: its
    final attacker is the fine-tuned one in ``cs/``), one of its phase folders (``pre``, ``plain``,
    ``cs``), or a reward-search candidate's training folder (``search/round_R/candidate_C``, or its
    ``train`` folder).  ``phase`` picks a phase of a CS run (from the run or from one of its phases).
    A run that stopped before its final attacker gives its latest checkpoint, and says so.
    """
    if phase is not None and phase not in PHASES:
        raise ArcsError(f"unknown phase {phase!r}; phases: {', '.join(PHASES)}")
    run = training_folder(run)
    if not (run / "config.json").is_file() and (run / "search.json").is_file():
        raise ArcsError(f"{run} is a reward search (its candidates are in {run}/round_R/candidate_C): give "
                        "the run folder above it, or a candidate's folder")
    folder = RunFolder.open(run)
    raw = dict(folder.config())
    if raw.get("command") == "critical":
        raise ArcsError(f"{run} is an `arcs critical` folder (a mask, no attacker): give a run folder "
                        "of `arcs attack`")
    own_phase = raw.get("phase")
    if own_phase == "mask" or (run / "mask.zip").is_file() and not (run / "attacker.zip").is_file():
        raise ArcsError(f"{run} holds the critical-state mask of {run.parent} (no attacker): give --run "
                        f"{run.parent} (its final attacker) or --run {run.parent} --phase "
                        f"{'|'.join(PHASES)}")
    if own_phase is not None and phase is not None and phase != own_phase:
        return run_attacker(run.parent, phase)  # a phase folder and another phase: that phase of its run
    if "candidate" in raw:
        raw = _candidate_config(run, raw)
    raw = {k: v for k, v in raw.items() if k not in _FOLDER_KEYS}
    if phase is not None and own_phase is None:
        phases = [p for p in PHASES if (run / p / "config.json").is_file()]
        if not phases:
            raise ArcsError(f"{run} is a one-phase run (method {raw.get('method', '?')}): it has no phase "
                            f"{phase!r}; drop --phase (phases belong to the CS methods: pre-training, plain "
                            "continuation and critical-state fine-tuning)")
        if phase not in phases:
            raise ArcsError(f"{run} has no phase {phase!r} yet; its phases: {', '.join(phases)} (unfinished "
                            f"run? resume it with arcs attack --resume --out {run})")
        run = run / phase
    elif phase is None and own_phase is None and (run / "cs" / "attacker.zip").is_file():
        run = run / "cs"  # a CS run's final attacker is the fine-tuned one
    model, norm = _final_or_latest(run)
    return raw, model, norm


def training_folder(run: Path) -> Path:
    """``run``, or for a reward-search candidate's folder its training run (``train/``)."""
    if not (run / "config.json").is_file() and (run / "candidate.json").is_file() and (run / "train").is_dir():
        return run / "train"
    return run


def _candidate_config(run: Path, raw: dict[str, Any]) -> dict[str, Any]:
    """A search candidate's config: its own seed and steps over the search's game, victim and PPO."""
    for up in (run, *run.parents):
        if (up / "search.json").is_file():
            search = read_json(up / "search.json")
            keep = ("game", "victim", "game_kwargs", "victim_stochastic", "ppo")
            return {**{k: search[k] for k in keep if k in search}, **raw}
    return raw


def _final_or_latest(run: Path) -> tuple[Path, Path | None]:
    """The folder's attacker.zip, else its latest checkpoint (with a note), else an error."""
    if (run / "attacker.zip").is_file():
        return run / "attacker.zip", run / "vecnormalize.pkl"
    folder = run / "checkpoints"
    if folder.is_dir():
        # the newest checkpoint that can be read (latest.json may name one that was deleted or is corrupt)
        info = usable_checkpoint(folder, log=lambda msg: print(f"note: {msg}", file=sys.stderr))
        if info is not None:
            vec = info.get("vecnormalize")
            print(f"note: {run} has no final attacker.zip; using its latest checkpoint "
                  f"({info.get('timesteps', '?')} steps)", file=sys.stderr)
            return folder / str(info["model"]), (folder / str(vec)) if vec else None
    raise ArcsError(f"{run} has no attacker yet: no attacker.zip and no checkpoint (unfinished run? resume it "
                    f"with arcs attack --resume --out {run})")


def curve_folder(run: Path) -> Path | None:
    """The folder holding a run's training curve (``metrics.jsonl``; a CS run's pre-training, which its
    plain and CS phases continue), or None when it has none."""
    folder = training_folder(run)
    for cand in (folder, folder / "pre"):
        if (cand / "metrics.jsonl").is_file():
            return cand
    return None


def training_curve(run: Path) -> list[dict[str, float]]:
    """A run's training success against steps (see :func:`curve_folder`); [] when it has none."""
    folder = curve_folder(run)
    if folder is None:
        return []
    return [{"timesteps": float(x["timesteps"]), "win_rate": float(x.get("win_rate", float("nan")))}
            for x in RunFolder(folder).metrics()]
