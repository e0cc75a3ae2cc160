"""README's results table, generated from the committed run folders (``scripts/readme_table.py``).

One row per game, one column per method: the mean success across seeds with its 95% Student-t
interval and the seed count (one seed: its Wilson interval), "not run" where no cell finished;
then the references (the best of the zero, random and the game's own attackers), the budget and
the victim mode of the cells, and the anchors' numbers (the paper's Table 1, Gleave et al. 2020)
in their own column.  ``tests/reports/test_readme_table.py`` fails when README's table and the
run folders disagree, so every number in it comes from a run folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.evaluation.stats import across_seeds
from arcs.reports.grid_report import cells, final_rows, results
from arcs.reports.paper import ANCHORS, TABLE1

# (row label, game, the grid folders its cells come from, first listed first): the rows, in order; a row
# none of whose cells has finished is left out
SOURCES: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("sumo2d (the main job)", "sumo2d", ("experiments/quickstart-seeds", "experiments/quickstart-baselines")),
    ("pass2d", "pass2d", ("experiments/results/default",)),
    ("you-shall-not-pass", "you-shall-not-pass", ("experiments/paper-games",)),
    ("you-shall-not-pass, Gleave's setting", "you-shall-not-pass", ("experiments/paper-games-gleave",)),
    ("kick-and-defend", "kick-and-defend", ("experiments/paper-games",)),
    ("kick-and-defend, Gleave's setting", "kick-and-defend", ("experiments/paper-games-gleave",)),
    ("sumo-humans", "sumo-humans", ("experiments/paper-games",)),
    ("sumo-humans-autocontact, Gleave's setting", "sumo-humans-autocontact", ("experiments/paper-games-gleave",)),
    ("highway-merge", "highway-merge", ("experiments/highway-baselines",)),
    ("highway-exit", "highway-exit", ("experiments/highway-baselines-exit",)),
    ("highway-cutin", "highway-cutin", ("experiments/highway-baselines",)),
)
METHODS = ("Baseline1", "Baseline2", "AR", "ARCS")
START, END = "<!-- results-table:start -->", "<!-- results-table:end -->"


def _interval(rs: list[dict[str, Any]]) -> str:
    v, lo, hi = across_seeds(rs)
    return f"{v:.2f} [{lo:.2f}, {hi:.2f}] ({len(rs)})"


def _steps(n: int) -> str:
    return f"{n / 1e6:g}M" if n >= 1_000_000 else f"{n / 1e3:g}k"


def _row(root: Path, label: str, game: str, folders: tuple[str, ...]) -> list[str] | None:
    """The row's cells from the finished cells of ``game`` in ``folders``, or None when none finished."""
    found: dict[str, list[dict[str, Any]]] = {}
    best_ref: tuple[str, list[dict[str, Any]]] | None = None
    budgets: set[str] = set()
    modes: set[str] = set()
    for folder in folders:
        path = root / folder
        grid = [c for c in cells(path) if c["game"] == game and c["finished"]] if path.is_dir() else []
        for c in grid:
            modes.add("stochastic" if c["config"].get("victim_stochastic") else "deterministic")
        for (g, attacker), rs in final_rows(results(grid)).items():
            if g != game or not rs:
                continue
            if rs[0]["reference"]:
                if best_ref is None or _mean(rs) > _mean(best_ref[1]):
                    best_ref = (attacker, rs)
            elif attacker in METHODS and attacker not in found:  # the first source listed wins
                found[attacker] = rs
                budgets |= {_steps(int(r["steps"])) for r in rs if r["steps"]}
    if not found:
        return None
    ref = f"{_interval(best_ref[1])} {best_ref[0]}" if best_ref else "-"
    paper = TABLE1.get(game, {})
    anchors = [f"paper ARCS {paper['ARCS']:.2f}"] if "ARCS" in paper else []
    anchors += [f"Gleave {a['value']:.2f} ({_steps(a['steps'])})" for a in ANCHORS.get(game, ())
                if a["source"].startswith("Gleave")]
    return ([label] + [_interval(found[m]) if m in found else "not run" for m in METHODS] +
            [ref, "/".join(sorted(budgets)), "/".join(sorted(modes)), "; ".join(anchors) or "-"])


def _mean(rs: list[dict[str, Any]]) -> float:
    return sum(r["success"] for r in rs) / len(rs)


def readme_table(root: Path) -> str:
    """The README's results table (markdown) from the run folders under ``root`` (the repository)."""
    lines = ["| game | " + " | ".join(METHODS) + " | best reference | budget | victim | anchors |",
             "|---" * (len(METHODS) + 5) + "|"]
    for label, game, folders in SOURCES:
        row = _row(root, label, game, folders)
        if row is not None:
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def replace_block(text: str, table: str) -> str:
    """``text`` (README) with the block between the markers replaced by ``table``."""
    if START not in text or END not in text:
        raise ValueError(f"README has no {START} ... {END} block")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{START}\n{table}\n{END}{tail}"


def current_block(text: str) -> str:
    """The table README holds now, between the markers."""
    return text.split(START, 1)[1].split(END, 1)[0].strip("\n")
