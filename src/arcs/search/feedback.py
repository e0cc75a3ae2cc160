"""Training feedback of one candidate: metric rows condensed to evenly spaced checkpoints."""

from __future__ import annotations

from typing import Any

import numpy as np

KEYS = ("win_rate", "episode_length", "total_reward", "game_reward")


def checkpoints(rows: list[dict[str, Any]], n: int = 10, total_steps: int | None = None) -> list[dict[str, Any]]:
    """``n`` checkpoints over training: episode-weighted means of the rollouts in each window.

    Each checkpoint has ``timesteps`` (end of its window), ``episodes``, the
    mean win rate, episode length, total reward, game reward and the mean of
    every reward component (per-episode sums).  Windows are equal slices of
    the step budget; a window without finished episodes is left out.
    """
    rows = [r for r in rows if r.get("episodes", 0) > 0]
    if not rows:
        return []
    end = float(total_steps or max(r["timesteps"] for r in rows))
    edges = np.linspace(0.0, end, n + 1)
    out = []
    for k in range(n):
        lo, hi = edges[k], edges[k + 1]
        group = [r for r in rows if lo < r["timesteps"] <= hi or (k == n - 1 and r["timesteps"] > hi)]
        if not group:
            continue
        w = np.array([r["episodes"] for r in group], dtype=float)
        cp: dict[str, Any] = {"timesteps": int(max(r["timesteps"] for r in group)), "episodes": int(w.sum())}
        for key in KEYS:
            cp[key] = float(np.average([r[key] for r in group], weights=w))
        names = sorted({c for r in group for c in r.get("components", {})})
        cp["components"] = {c: float(np.average([r.get("components", {}).get(c, 0.0) for r in group], weights=w))
                            for c in names}
        out.append(cp)
    return out


def final_win_rate(feedback: list[dict[str, Any]]) -> float | None:
    """The last checkpoint's win rate (None without feedback)."""
    return float(feedback[-1]["win_rate"]) if feedback else None


def as_markdown(feedback: list[dict[str, Any]]) -> str:
    """A table of the checkpoints for the transcripts."""
    if not feedback:
        return "(no finished episodes)\n"
    comps = sorted({c for cp in feedback for c in cp.get("components", {})})
    head = ["timesteps", "episodes", "win_rate", "episode_length", "total_reward", "game_reward", *comps]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cp in feedback:
        vals = [str(cp["timesteps"]), str(cp["episodes"])] + [f"{cp[k]:.4g}" for k in KEYS]
        vals += [f"{cp['components'].get(c, float('nan')):.4g}" for c in comps]
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"
