"""Which algorithm trains (and loads) an attacker: PPO, or sb3-contrib's MaskablePPO where the game has
legal-move masks (:mod:`arcs.games.masks`), both collecting their rollouts in the shards
(:mod:`arcs.train.collector`)."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from stable_baselines3 import PPO

from arcs.errors import ArcsError


def attacker_class(mask: int, collector: bool = True) -> Any:
    """The attacker's algorithm class: :class:`~arcs.train.collector.MaskedSnapshotPPO` for a game with
    masks of ``mask`` moves (sb3-contrib's MaskablePPO), else :class:`~arcs.train.collector.SnapshotPPO`
    (``collector``) or plain PPO."""
    from arcs.train import collector as c

    if not mask:
        return c.SnapshotPPO if collector else PPO
    cls = getattr(c, "MaskedSnapshotPPO", None)
    if cls is None:
        raise ArcsError("this game has legal-move masks, so its attacker is sb3-contrib's MaskablePPO, which "
                        "is not installed: pip install 'arcs[pettingzoo]' (or sb3-contrib)")
    return cls


def env_mask_size(venv: Any) -> int:
    """The legal-move mask size of a vector env of attacker envs (0: no masks)."""
    try:
        return int(venv.get_attr("mask_size", [0])[0] or 0)
    except (AttributeError, IndexError):
        return 0


def saved_mask_size(path: str | Path) -> int:
    """The legal-move mask size a saved attacker was trained with (0: an unmasked PPO attacker, or a
    file that does not say)."""
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return 0
    value = data.get("mask_size", 0)
    return int(value) if isinstance(value, int | float) else 0


def masked_predict(model: Any, x: Any, raw_obs: Any, deterministic: bool) -> Any:
    """``model.predict`` of a masked attacker: its legal moves read from the raw observations."""
    from arcs.games.masks import legal

    n = int(getattr(model, "mask_size", 0) or 0)
    if not n:
        return model.predict(x, deterministic=deterministic)[0]
    return model.predict(x, deterministic=deterministic, action_masks=legal(raw_obs, n))[0]
