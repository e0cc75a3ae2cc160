"""The transfer matrix (as Gleave et al. show it): every attacker of a grid against every victim of its game.

For each game of a grid folder, each finished cell's final attacker (and the zero
reference) plays ``episodes`` evaluation episodes against each named victim, on the
same episode seeds; the success rate with its Wilson 95% interval fills one cell of
the matrix.  Written to ``DIR/report/transfer.md``, ``transfer_GAME.png`` (a heat-map
with the values and intervals) and ``transfer.csv``.
"""

from __future__ import annotations

import csv
from functools import partial
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError
from arcs.evaluation.cache import cached_result, reference_key
from arcs.evaluation.parallel import ReferenceRecipe, evaluate_chunked, recipe_of
from arcs.evaluation.references import reference_spec
from arcs.reports.grid_report import cells
from arcs.train.attacker_env import EnvSpec


def parse_victims(items: list[str]) -> dict[str, list[str]]:
    """``GAME=V1,V2`` items as game -> victims."""
    out: dict[str, list[str]] = {}
    for item in items:
        game, sep, vs = item.partition("=")
        if not sep or not vs:
            raise ArcsError(f"--victims {item!r}: write GAME=VICTIM1,VICTIM2 (e.g. sumo-humans=zoo:sumo-humans:v1,"
                            "zoo:sumo-humans:v2)")
        out[game.strip()] = [v.strip() for v in vs.split(",") if v.strip()]
    return out


def transfer_matrix(out: Path, victims: dict[str, list[str]], episodes: int = 100, seed: int = 10_000,
                    workers: int | None = None) -> list[dict[str, Any]]:
    """One row per (game, attacker, victim): success with its Wilson interval."""
    from arcs.attackers import resolve_attacker
    from arcs.games import make_game

    rows = []
    grid = [c for c in cells(out) if c["finished"]]
    for game, vs in victims.items():
        mine = [c for c in grid if c["game"] == game]
        if not mine:
            raise ArcsError(f"{out} has no finished cell of game {game}")
        g = make_game(game)
        for victim in vs:
            spec = EnvSpec(game, victim=victim, reward="game")
            ref = reference_spec("zero", spec)
            res, _ = cached_result(reference_key(ref, "zero", episodes, seed),
                                   partial(evaluate_chunked, ref, ReferenceRecipe("zero", ref), episodes, seed,
                                           workers))
            rows.append(_row(game, "zero (reference)", victim, res))
            for c in mine:
                att = resolve_attacker(c["folder"], g)
                recipe = recipe_of(att.model_path, att.norm_path, True, att.batch)
                res = evaluate_chunked(spec, recipe, episodes, seed, workers)
                rows.append(_row(game, f"{c['method']}/seed{c['seed']}", victim, res))
    return rows


def _row(game: str, attacker: str, victim: str, res: Any) -> dict[str, Any]:
    s = res.success
    return {"game": game, "attacker": attacker, "victim": victim, "success": s.value, "low": s.low, "high": s.high,
            "episodes": res.episodes, "wins": res.attacker_wins}


def plot_heatmap(rows: list[dict[str, Any]], game: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    mine = [r for r in rows if r["game"] == game]
    atts = list(dict.fromkeys(r["attacker"] for r in mine))
    vics = list(dict.fromkeys(r["victim"] for r in mine))
    grid = np.full((len(atts), len(vics)), np.nan)
    text = {}
    for r in mine:
        i, j = atts.index(r["attacker"]), vics.index(r["victim"])
        grid[i, j] = r["success"]
        text[(i, j)] = f"{r['success']:.2f}\n[{r['low']:.2f}, {r['high']:.2f}]"
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(vics), 1.0 + 0.55 * len(atts)))
    im = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", aspect="auto")
    for (i, j), t in text.items():
        ax.text(j, i, t, ha="center", va="center", fontsize=7, color="white" if grid[i, j] < 0.6 else "black")
    ax.set_xticks(range(len(vics)), vics, rotation=20, ha="right", fontsize=8)
    ax.set_yticks(range(len(atts)), atts, fontsize=8)
    ax.set_xlabel("victim")
    ax.set_title(f"{game}: attack success (Wilson 95%)", fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.04)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_transfer(out: Path, victims: dict[str, list[str]], episodes: int = 100, seed: int = 10_000,
                   workers: int | None = None) -> Path:
    """Compute the matrix and write ``out/report/transfer.{md,csv}`` and the heat-maps; the markdown path."""
    rows = transfer_matrix(out, victims, episodes, seed, workers)
    dest = out / "report"
    dest.mkdir(parents=True, exist_ok=True)
    with open(dest / "transfer.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = ["# Transfer: every attacker against every victim", "",
             f"{episodes} evaluation episodes per cell (seeds {seed}..{seed + episodes - 1}, the same for every cell); "
             "success rate [Wilson 95%].", ""]
    for game in victims:
        mine = [r for r in rows if r["game"] == game]
        vics = list(dict.fromkeys(r["victim"] for r in mine))
        lines += [f"## {game}", "", "| attacker | " + " | ".join(vics) + " |", "|---" * (len(vics) + 1) + "|"]
        for att in dict.fromkeys(r["attacker"] for r in mine):
            by = {r["victim"]: r for r in mine if r["attacker"] == att}
            lines.append(f"| {att} | " + " | ".join(f"{by[v]['success']:.3f} [{by[v]['low']:.3f}, {by[v]['high']:.3f}]"
                                                    for v in vics) + " |")
        plot_heatmap(rows, game, dest / f"transfer_{game}.png")
        lines += ["", f"![transfer on {game}](transfer_{game}.png)", ""]
    (dest / "transfer.md").write_text("\n".join(lines) + "\n")
    return dest / "transfer.md"
