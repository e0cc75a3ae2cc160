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


def plot_mask(rows: list[dict[str, Any]], path: Path, c1: float, c2: float, title: str = "") -> None:
    """The mask's learning curve per PPO update: victim failure rate, perturbed steps N, duals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if "mean_n" in r]
    if not rows:
        return
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.6))
    x = list(range(1, len(rows) + 1))
    a.plot(x, [r["victim_failure_rate"] for r in rows], color="C3")
    a.set_ylim(-0.02, 1.02)
    a.set_xlabel("mask update")
    a.set_ylabel("victim failure rate (training episodes)")
    b.plot(x, [r["mean_n"] for r in rows], label="mean N")
    b.axhline(c1, color="r", ls="--", label=f"C1 = {c1:g}")
    b.axhline(c2, color="g", ls="--", label=f"C2 = {c2:g}")
    b.set_xlabel("mask update")
    b.set_ylabel("perturbed steps per episode N")
    b.legend()
    c.plot(x, [r["nu1"] for r in rows], label="\u03bd1 (dual of N \u2264 C1)")
    c.plot(x, [r["nu2"] for r in rows], label="\u03bd2 (dual of N \u2265 C2)")
    c.set_xlabel("mask update")
    c.set_ylabel("dual variable")
    c.legend()
    for ax in (a, b, c):
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_dose_response(rows: list[dict[str, Any]], path: Path, c1: float, c2: float, title: str = "") -> None:
    """Victim failure rate against perturbed steps per episode, critical vs random, with 95% intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for key, colour in (("critical", "C3"), ("random", "C0")):
        xs = [r[key]["mean_perturbed_steps"] for r in rows]
        iv = [r[key]["victim_failure_rate"] for r in rows]
        ys = [v["value"] for v in iv]
        ax.errorbar(xs, ys, yerr=[[y - v["low"] for y, v in zip(ys, iv, strict=True)],
                                  [v["high"] - y for y, v in zip(ys, iv, strict=True)]],
                    marker="o", capsize=3, color=colour, label=key)
    ax.axvspan(c2, c1, color="grey", alpha=0.15, label="[C2, C1]")
    ax.set_xlabel("perturbed steps per episode (realised mean)")
    ax.set_ylabel("victim failure rate [95% CI]")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
