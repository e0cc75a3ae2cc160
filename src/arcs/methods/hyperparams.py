"""Per-game defaults of each method, in the rl-baselines3-zoo style: ``hyperparams/METHOD.yaml`` keyed by game.

Each file maps a game name (or ``default``) to a partial ``arcs attack`` config
(``steps``, ``ppo``, ``extra``, ...).  They sit between the typed defaults and the
user's own settings: typed defaults < ``hyperparams[game]`` < ``--config`` file < flags
< ``--set``.  ``$ARCS_HYPERPARAMS`` names a folder of files that replace the shipped ones
(method by method).  Keys are checked as strictly as a config file's.
"""

from __future__ import annotations

import copy
import os
from importlib import resources
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError


def hyperparams_dirs() -> list[Path]:
    """Where the files are looked up: ``$ARCS_HYPERPARAMS`` first, then the shipped ones."""
    shipped = Path(str(resources.files("arcs.methods") / "hyperparams"))
    own = os.environ.get("ARCS_HYPERPARAMS")
    return ([Path(own).expanduser()] if own else []) + [shipped]


def file_for(method: str) -> Path | None:
    for d in hyperparams_dirs():
        if (d / f"{method}.yaml").is_file():
            return d / f"{method}.yaml"
    return None


def defaults_for(method: str, game: str) -> tuple[dict[str, Any], str | None]:
    """The per-game defaults of ``method`` on ``game`` and where they came from (``FILE[game]``)."""
    import yaml

    from arcs.config import AttackConfig

    path = file_for(method)
    if path is None:
        return {}, None
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ArcsError(f"hyperparameter file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ArcsError(f"hyperparameter file {path} must map game names to settings")
    key = game if game in data else "default" if "default" in data else None
    if key is None:
        return {}, None
    entry = copy.deepcopy(data[key] or {})
    if not isinstance(entry, dict):
        raise ArcsError(f"{path}[{key}] must be a mapping of settings")
    AttackConfig.from_dict(entry)  # unknown keys fail here, naming the file
    return entry, f"{path}[{key}]"


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` on top of ``base``; the ``ppo``, ``extra`` and ``game_kwargs`` sections merge key by key."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if k in ("ppo", "extra", "game_kwargs") and isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = {**out[k], **v}
        else:
            out[k] = copy.deepcopy(v)
    return out
