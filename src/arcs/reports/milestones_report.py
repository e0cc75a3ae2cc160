"""Evaluated success against training steps: the milestones of long runs, with the anchors' numbers.

A cell that ran with ``eval_at`` kept and evaluated its attacker at those step counts
(:mod:`arcs.train.milestones`); its final attacker is its ``eval.json``.  Here every cell's
evaluated points, finished cells and unfinished ones alike (a milestone is finished work; an
unfinished cell's last point is never extrapolated), become

- a table per game: each method's mean success across seeds at each milestone, with its 95%
  Student-t interval (one seed: its Wilson interval), the seeds, and the victim mode;
- ``milestones_GAME.png``: the same against steps, with the published adversaries' numbers
  (:data:`arcs.reports.paper.ANCHORS`) drawn as reference marks at their budgets.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.evaluation.stats import across_seeds
from arcs.reports.paper import ANCHORS
from arcs.train.milestones import read_milestones


def milestone_rows(grid: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell and evaluated point: game, method, seed, milestone, steps, success and interval."""
    rows = []
    for c in grid:
        points: list[tuple[int, dict[str, Any]]] = [
            (int(r.get("milestone", r.get("timesteps", 0))), r) for r in read_milestones(c["folder"])]
        if c["finished"] and c.get("eval"):
            points.append((int(c["config"].get("steps") or 0), c["eval"]))
        for milestone, ev in points:
            res = ev.get("results", {}).get("attacker")
            if res is None:
                continue
            rate = res["success_rate"]
            rows.append({"game": c["game"], "method": c["method"], "seed": c["seed"], "milestone": int(milestone),
                         "steps": int(ev.get("timesteps", milestone)), "success": rate["value"],
                         "low": rate["low"], "high": rate["high"], "episodes": res["episodes"], "ties": res["ties"],
                         "stochastic_victim": bool(c["config"].get("victim_stochastic")),
                         "victim": ev.get("victim") or c["config"].get("victim"), "finished": c["finished"]})
    return rows


def _points(rows: list[dict[str, Any]]) -> dict[str, dict[int, list[dict[str, Any]]]]:
    """method -> milestone -> the rows of its seeds."""
    out: dict[str, dict[int, list[dict[str, Any]]]] = {}
    for r in rows:
        out.setdefault(r["method"], {}).setdefault(r["milestone"], []).append(r)
    return out


def milestone_table(rows: list[dict[str, Any]], game: str) -> list[str]:
    """Markdown lines: the game's evaluated success at each milestone, per method, and its anchors."""
    mine = [r for r in rows if r["game"] == game]
    if not mine:
        return []
    steps = sorted({r["milestone"] for r in mine})
    modes = sorted({"stochastic" if r["stochastic_victim"] else "deterministic" for r in mine})
    victims = sorted({str(r["victim"]) for r in mine})
    episodes = sorted({int(r["episodes"]) for r in mine})
    lines = [f"#### {game}: evaluated success against steps", "",
             f"Victim {', '.join(victims)}, " +
             " and ".join(f"{m} ({'its actions sampled' if m == 'stochastic' else 'its mean actions'})"
                          for m in modes) + "; each point evaluates the attacker "
             f"kept at that step on {'/'.join(map(str, episodes))} episodes: the mean across seeds [95% t-interval] (one seed: "
             "its Wilson interval), seeds in parentheses. A blank is a point not reached yet: never extrapolated.",
             "", "| method | " + " | ".join(f"{s / 1e6:g}M" for s in steps) + " |",
             "|---|" + "---|" * len(steps)]
    for method, by in sorted(_points(mine).items()):
        cells = []
        for s in steps:
            rs = by.get(s)
            if not rs:
                cells.append("")
                continue
            v, lo, hi = across_seeds(rs)
            cells.append(f"{v:.3f} [{lo:.3f}, {hi:.3f}] ({len(rs)})")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    anchors = ANCHORS.get(game, ())
    if anchors:
        lines += ["", "Published adversaries on this game (reference marks in the plot): " +
                  "; ".join(f"{a['source']}: {a['value']:.2f} at {a['steps'] / 1e6:g}M steps ({a['note']})"
                            for a in anchors) + "."]
    return lines + [""]


def plot_milestones(rows: list[dict[str, Any]], game: str, path: Path) -> bool:
    """``milestones_GAME.png``: success against steps per method with intervals, and the anchors."""
    mine = [r for r in rows if r["game"] == game]
    if not mine:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for method, by in sorted(_points(mine).items()):
        xs = sorted(by)
        vals = [across_seeds(by[x]) for x in xs]
        ys = [v[0] for v in vals]
        err = [[v[0] - v[1] for v in vals], [v[2] - v[0] for v in vals]]
        seeds = max(len(by[x]) for x in xs)
        ax.errorbar([x / 1e6 for x in xs], ys, yerr=err, marker="o", capsize=3,
                    label=f"{method} ({seeds} seed{'s' if seeds > 1 else ''})")
    for a in ANCHORS.get(game, ()):
        ax.plot([a["steps"] / 1e6], [a["value"]], marker="*", markersize=12, linestyle="none",
                label=f"{a['source']} ({a['note']})")
    ax.set_xlabel("attacker training steps (millions)")
    ax.set_ylabel("attack success (evaluation episodes)")
    ax.set_ylim(0, 1)
    ax.set_title(f"{game}: evaluated success against steps (95% intervals)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
