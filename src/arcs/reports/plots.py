"""PNG plots of runs: attacker learning curves and the mask's training curves."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.runs.folder import RunFolder


def plot_learning_curves(folder: RunFolder, phases: list[tuple[str, Path, int]], path: Path) -> None:
    """Training win rate per rollout of each phase (offset so continuations follow pre-training)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, phase_dir, offset in phases:
        rows = [r for r in RunFolder(phase_dir).metrics() if "win_rate" in r]
        if rows:
            ax.plot([offset + r["timesteps"] for r in rows], [r["win_rate"] for r in rows], label=name)
    ax.set_xlabel("attacker training steps")
    ax.set_ylabel("training success rate (per rollout)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # tiny runs may have no finished episode to plot
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_mask(rows: list[dict[str, Any]], path: Path, c1: float, c2: float) -> None:
    """Perturbed steps per episode N and the dual variables during mask training."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if "mean_n" in r]
    if not rows:
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    x = list(range(1, len(rows) + 1))
    a.plot(x, [r["mean_n"] for r in rows], label="mean N")
    a.axhline(c1, color="r", ls="--", label="C1")
    a.axhline(c2, color="g", ls="--", label="C2")
    a.set_xlabel("mask update")
    a.set_ylabel("perturbed steps per episode")
    a.legend()
    b.plot(x, [r["nu1"] for r in rows], label="nu1")
    b.plot(x, [r["nu2"] for r in rows], label="nu2")
    b.set_xlabel("mask update")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
