"""The checkpoint files of a run folder: which exist, which can be read, and the newest usable one.

Written by :func:`arcs.train.callbacks.save_checkpoint` (``ckpt_<steps>.zip``, its VecNormalize and
``latest.json``); read here without stable-baselines3, by resume, evaluation and every command that
takes an unfinished run as an attacker.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.runs.folder import read_json


def latest_checkpoint(folder: Path) -> dict[str, Any] | None:
    p = folder / "latest.json"
    return read_json(p) if p.is_file() else None


def checkpoints_newest_first(folder: Path) -> list[dict[str, Any]]:
    """Every checkpoint in ``folder`` as a ``latest.json``-style record, newest first."""
    out = []
    for p in folder.glob("ckpt_*.zip"):
        stem = p.name[:17]
        if ".tmp" in p.name or not stem[5:].isdigit():
            continue
        norm = folder / f"{stem}_vecnormalize.pkl"
        out.append({"timesteps": int(stem[5:]), "model": p.name, "vecnormalize": norm.name if norm.is_file() else None})
    return sorted(out, key=lambda c: -c["timesteps"])


def _readable(folder: Path, ckpt: dict[str, Any]) -> str | None:
    """Why the checkpoint cannot be loaded (None when it can)."""
    import pickle
    import zipfile

    try:
        with zipfile.ZipFile(folder / ckpt["model"]) as z:
            bad = z.testzip()
            if bad is not None:
                return f"{ckpt['model']} is corrupt ({bad})"
            z.read("data")
        if ckpt.get("vecnormalize"):
            with open(folder / ckpt["vecnormalize"], "rb") as f:
                pickle.load(f)  # noqa: S301 - our own checkpoint file
    except Exception as exc:  # noqa: BLE001 - any failure to read means: do not resume from it
        return f"{ckpt['model']} cannot be read ({type(exc).__name__}: {str(exc)[:120]})"
    return None


def usable_checkpoint(folder: Path, log: Any = print) -> dict[str, Any] | None:
    """The newest checkpoint that can be read, saying (through ``log``) when a newer one is skipped."""
    try:
        latest = latest_checkpoint(folder)
    except (OSError, ValueError):
        latest = None
        log(f"resume: {folder / 'latest.json'} is unreadable; looking at the checkpoint files")
    found = checkpoints_newest_first(folder) if folder.is_dir() else []
    if latest is not None:
        found = [latest] + [c for c in found if c["model"] != latest.get("model")]
    for k, ckpt in enumerate(found):
        why = _readable(folder, ckpt) if "model" in ckpt else "latest.json names no model"
        if why is None:
            if k:
                log(f"resume: falling back to the newest good checkpoint, {ckpt['model']} "
                    f"({ckpt['timesteps']} steps)")
            return ckpt
        log(f"resume: skipping checkpoint {why}")
    return None
