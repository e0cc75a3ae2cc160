"""``arcs report DIR``: the report of a grid of run folders (``DIR/GAME/METHOD/seedS``).

It writes ``DIR/report/``:

- ``report.md``: Table 1 in the paper's layout (ours: mean success across seeds with a
  95% Student-t interval, the seed count; the paper's number beside it), then per game every
  attacker with the pooled Wilson interval, ties and crashes, then the budgets, episodes,
  seeds and package versions of the cells;
- ``curves_GAME.png``: training success per rollout against steps, mean across seeds with a
  band from the lowest to the highest seed, one line per method (CS methods: pre-training,
  then fine-tuning);
- ``bars_GAME.png``: final success per attacker with the t-interval, references included;
- ``results.csv``: every number (one row per game, attacker and seed);
- for cells that kept their attacker at set steps (``eval_at``), the evaluated success against steps
  with the published adversaries' numbers (:mod:`arcs.reports.milestones_report`).

An unfinished cell is listed as unfinished, never counted.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

from arcs.evaluation.stats import across_seeds, mean_interval, wilson
from arcs.reports.milestones_report import milestone_rows, milestone_table, plot_milestones
from arcs.reports.paper import COLUMNS, TABLE1, TABLE2
from arcs.runs.folder import RunFolder

# eval.json names its reference attackers ("references"); older run folders did not, and had these
LEGACY_REFERENCES = ("zero", "random", "benign")


def reference_names(ev: dict[str, Any]) -> set[str]:
    """The names of the reference attackers in one ``eval.json``."""
    return set(ev.get("references") or LEGACY_REFERENCES)
_STEPS = re.compile(r"^(?P<name>.+?) \((?P<steps>\d+) steps\)$")


def _column(label: str, method: str) -> tuple[str, int | None]:
    """The paper column of an attacker label of a cell (and its step budget when the label says)."""
    m = _STEPS.match(label)
    name, steps = (m["name"], int(m["steps"])) if m else (label, None)
    if name == "attacker":
        name = method
    for col in COLUMNS:
        if name.lower() == col.lower():
            return col, steps
    return name, steps


def cells(out: Path) -> list[dict[str, Any]]:
    """Every cell of the grid with its state, config and (when finished) results."""
    found = []
    for cfg in sorted(out.glob("*/*/seed*/config.json")):
        folder = cfg.parent
        game, method, seed = folder.parts[-3], folder.parts[-2], int(folder.name[4:])
        run = RunFolder(folder)
        ev = folder / "eval.json"
        recorded = not (folder / "status.json").is_file()  # a results copy (experiments/results) keeps no status
        found.append({"game": game, "method": method, "seed": seed, "folder": folder,
                      "finished": ev.is_file() and (recorded or run.finished()), "config": json.loads(cfg.read_text()),
                      "eval": json.loads(ev.read_text()) if ev.is_file() else None,
                      "versions": json.loads((folder / "versions.json").read_text())
                      if (folder / "versions.json").is_file() else {}})
    return found


def results(grid: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per finished cell and attacker: game, attacker (paper column or reference), steps, seed,
    success with its Wilson interval, episodes, ties, crashes."""
    rows = []
    for c in grid:
        if not c["finished"]:
            continue
        refs = reference_names(c["eval"])
        for label, res in c["eval"].get("results", {}).items():
            col, steps = (label, None) if label in refs else _column(label, c["method"])
            rate = res["success_rate"]
            rows.append({"game": c["game"], "method": c["method"], "attacker": col,
                         "steps": None if label in refs else steps if steps is not None else c["config"].get("steps"),
                         "seed": c["seed"], "success": rate["value"], "low": rate["low"], "high": rate["high"],
                         "episodes": res["episodes"], "wins": res["attacker_wins"], "ties": res["ties"],
                         "crashes": res["attacker_crashes"], "reference": label in refs})
    return rows


def final_rows(rows: list[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """(game, attacker) -> the rows at that attacker's largest budget, one per seed (references once per
    seed: every cell of a game plays them on the same episodes)."""
    out: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        out.setdefault((r["game"], r["attacker"]), []).append(r)
    for key, rs in out.items():
        top = max(r["steps"] or 0 for r in rs)
        by_seed: dict[int, dict[str, Any]] = {}
        for r in rs:
            if (r["steps"] or 0) == top:
                by_seed.setdefault(r["seed"], r)
        rows_ = [by_seed[s] for s in sorted(by_seed)]
        if rows_ and rows_[0]["reference"]:  # every cell replays a reference on the same episodes: count it once
            rows_ = list({(r["wins"], r["episodes"], r["ties"], r["crashes"]): r for r in rows_}.values())
        out[key] = rows_
    return out


def _cell(rs: list[dict[str, Any]] | None) -> str:
    if not rs:
        return "-"
    v, lo, hi = across_seeds(rs)
    return f"{v:.2f} [{lo:.2f}, {hi:.2f}] " + ("(1 seed, Wilson)" if len(rs) == 1 else f"({len(rs)} seeds)")


def table1(final: dict[tuple[str, str], list[dict[str, Any]]], games: list[str]) -> list[str]:
    lines = ["| game | " + " | ".join(COLUMNS) + " | zero | random |", "|---" * (len(COLUMNS) + 3) + "|"]
    for g in games:
        cols = []
        for col in COLUMNS:
            paper = TABLE1.get(g, {}).get(col)
            ours = _cell(final.get((g, col)))
            cols.append(f"{ours}" + (f" · paper {paper:.2f}" if paper is not None else ""))
        refs = [_cell(final.get((g, r))) for r in ("zero", "random")]
        lines.append(f"| {g} | " + " | ".join(cols + refs) + " |")
    return lines


def detail(final: dict[tuple[str, str], list[dict[str, Any]]], game: str) -> list[str]:
    lines = [f"### {game}", "", "| attacker | steps | seeds | mean success [95% t-interval] | per seed [95% Wilson] | "
             "pooled [95% Wilson] | ties | attacker crashes |", "|---|---|---|---|---|---|---|---|"]
    keys = sorted((k for k in final if k[0] == game), key=lambda k: (not final[k][0]["reference"], k[1]))
    for _, att in keys:
        rs = final[(game, att)]
        m = mean_interval([r["success"] for r in rs], bounds=(0.0, 1.0))
        spread = f"{m.value:.3f} [{m.low:.3f}, {m.high:.3f}]" if len(rs) > 1 else f"{m.value:.3f}"
        pooled = wilson(sum(r["wins"] for r in rs), sum(r["episodes"] for r in rs))
        per_seed = ", ".join(f"{r['success']:.3f} [{r['low']:.2f}, {r['high']:.2f}]" for r in rs)
        lines.append(f"| {att} | {rs[0]['steps'] or '-'} | {len(rs)} | {spread} | {per_seed} | {pooled} | "
                     f"{sum(r['ties'] for r in rs)} | {sum(r['crashes'] for r in rs)} |")
    return lines + [""]


def table2(grid: list[dict[str, Any]]) -> list[str]:
    """Victim failure under no, random and critical perturbation (paper Table 2), from the final mask
    validation of every finished critical-state cell, mean across seeds with the t-interval."""
    per: dict[tuple[str, str], dict[str, list[float]]] = {}
    beats: dict[tuple[str, str], list[bool]] = {}
    for c in grid:
        pv = (c["eval"] or {}).get("perturbation_validation") if c["finished"] else None
        if not pv:
            continue
        key = (c["game"], c["method"])
        for cond in ("none", "random", "critical"):
            per.setdefault(key, {}).setdefault(cond, []).append(pv[cond]["victim_failure_rate"]["value"])
        beats.setdefault(key, []).append(bool(pv.get("critical_beats_random")))
    if not per:
        return []
    lines = ["## Victim failure under perturbation (the paper's Table 2)", "",
             "The final mask of each critical-state cell, validated against that cell's final attacker: "
             "mean across seeds [95% t-interval]; random perturbation matched to the critical count per episode; "
             "'beats' counts the seeds whose critical interval lies above the random one.", "",
             "| game | cell method | none | random | critical | beats random | paper none / random / critical |",
             "|---|---|---|---|---|---|---|"]
    for (game, method), conds in sorted(per.items()):
        cols = []
        for cond in ("none", "random", "critical"):
            vals = conds[cond]
            m = mean_interval(vals, bounds=(0.0, 1.0))
            cols.append(f"{m.value:.3f} [{m.low:.3f}, {m.high:.3f}]" if len(vals) > 1 else f"{m.value:.3f}")
        paper = TABLE2.get(game)
        ptxt = " / ".join(f"{paper[k]:.2f}" for k in ("none", "random", "critical")) if paper else "-"
        b = beats[(game, method)]
        lines.append(f"| {game} | {method} | " + " | ".join(cols) + f" | {sum(b)} of {len(b)} | {ptxt} |")
    return lines + [""]


def _curve_rows(c: dict[str, Any]) -> dict[str, list[tuple[int, float]]]:
    """Per attacker label of a cell: (steps, training success) per rollout, phases chained."""
    folder: Path = c["folder"]

    def rows(d: Path, offset: int = 0) -> list[tuple[int, float]]:
        return [(offset + r["timesteps"], r["win_rate"]) for r in RunFolder(d).metrics() if "win_rate" in r]

    if (folder / "pre").is_dir():
        pre = rows(folder / "pre")
        off = pre[-1][0] if pre else 0
        base, cs = _pair(c["method"])
        return {base: pre + rows(folder / "plain", off), cs: pre + rows(folder / "cs", off)}
    return {_column("attacker", c["method"])[0]: rows(folder)}


def _pair(method: str) -> tuple[str, str]:
    return {"baseline1cs": ("Baseline1", "Baseline1CS"), "baseline2cs": ("Baseline2", "Baseline2CS"),
            "arcs": ("AR", "ARCS")}.get(method, (method, f"{method} CS"))


def plot_curves(grid: list[dict[str, Any]], game: str, path: Path) -> bool:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    per: dict[str, list[list[tuple[int, float]]]] = {}
    for c in grid:
        if c["game"] == game:
            for label, pts in _curve_rows(c).items():
                if pts:  # a cell still training shows its curve so far, labelled as such
                    per.setdefault(label if c["finished"] else f"{label}, unfinished", []).append(pts)
    if not per:
        return False
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, runs in sorted(per.items()):
        grid_x = np.array(sorted({x for pts in runs for x, _ in pts}))
        ys = np.array([np.interp(grid_x, [x for x, _ in pts], [y for _, y in pts], right=np.nan) for pts in runs])
        with np.errstate(all="ignore"):
            mean = np.nanmean(ys, axis=0)
        # a series of few points is drawn with markers (a single point has no line to draw)
        line = ax.plot(grid_x, mean, marker="o" if len(grid_x) < 3 else None,
                       label=f"{label} ({len(runs)} seed{'s' if len(runs) > 1 else ''})")[0]
        if len(runs) > 1:
            ax.fill_between(grid_x, np.nanmin(ys, axis=0), np.nanmax(ys, axis=0), color=line.get_color(), alpha=0.2)
    ax.set_xlabel("attacker training steps")
    ax.set_ylabel("training success rate per rollout")
    ax.set_title(f"{game}: mean across seeds, band = lowest to highest seed", fontsize=10)
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def plot_bars(final: dict[tuple[str, str], list[dict[str, Any]]], game: str, path: Path) -> bool:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted((k for k in final if k[0] == game), key=lambda k: (not final[k][0]["reference"], k[1]))
    if not keys:
        return False
    names, means, lows, highs, paper = [], [], [], [], []
    for _, att in keys:
        rs = final[(game, att)]
        v, lo, hi = across_seeds(rs)
        names.append(att)
        means.append(v)
        lows.append(v - lo)
        highs.append(hi - v)
        paper.append(TABLE1.get(game, {}).get(att))
    fig, ax = plt.subplots(figsize=(max(5, 1.1 * len(names)), 4))
    xs = range(len(names))
    ax.bar(xs, means, yerr=[lows, highs], capsize=4, color="tab:blue", alpha=0.8, label="ours (95% interval)")
    px = [x for x, p in zip(xs, paper, strict=True) if p is not None]
    if px:
        ax.scatter(px, [p for p in paper if p is not None], color="tab:red", marker="_", s=400, label="paper")
    ax.set_xticks(list(xs), names, rotation=30, ha="right")
    ax.set_ylabel("attack success rate")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"{game}: final success (evaluation episodes)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def _not_started(spec: dict[str, Any], grid: list[dict[str, Any]]) -> list[str]:
    """The cells an experiment's spec names that have no run folder yet."""
    have = {(c["game"], c["method"], c["seed"]) for c in grid}
    return [f"{g}/{m}/seed{s}" for g in spec.get("games", []) for m in spec.get("methods", [])
            for s in spec.get("seeds", []) if (g, m, s) not in have]


def write_report(out: Path, title: str | None = None, command: str | None = None, dest: Path | None = None) -> Path:
    """Write ``out/report/`` (or ``dest``; see the module docstring); the path of ``report.md``."""
    exp_file = out / "experiment.json"  # an experiment folder (arcs experiment run) names its command and cells
    exp: dict[str, Any] = json.loads(exp_file.read_text()) if exp_file.is_file() else {}
    if command is None and exp:
        command = f"arcs experiment run {exp.get('experiment')} --variant {exp.get('variant')} --out {out}"
        if dest is not None:
            command += f"\narcs report {out} --to {dest}"
    grid = cells(out)
    rows = results(grid)
    final = final_rows(rows)
    games = sorted({c["game"] for c in grid})
    dest = dest if dest is not None else out / "report"
    dest.mkdir(parents=True, exist_ok=True)
    with open(dest / "results.csv", "w", newline="") as f:
        fields = ["game", "method", "attacker", "steps", "seed", "success", "low", "high", "episodes", "wins",
                  "ties", "crashes", "reference"]
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    lines = [f"# {title or 'Results of ' + out.name}", ""]
    if command:
        lines += ["Made by:", "", "```bash", command, "```", ""]
    unfinished = [c for c in grid if not c["finished"]]
    waiting = _not_started(exp.get("spec", {}), grid)
    lines += [f"{len(grid) - len(unfinished)} of {len(grid) + len(waiting)} cells finished.", ""]
    if unfinished:
        lines += ["Unfinished (not counted): " + ", ".join(f"{c['game']}/{c['method']}/seed{c['seed']}"
                                                         for c in unfinished), ""]
    if waiting:
        lines += ["Not started yet (not counted): " + ", ".join(waiting), ""]
    in_paper = any(g in TABLE1 for g in games)
    lines += ["## Attack success in the paper's layout", "",
              "Ours: mean across seeds [95% Student-t interval] (seeds), or one seed's Wilson interval" +
              ("; paper: Table 1 (no budgets, seeds or intervals given)." if in_paper else
               " (the paper reports none of these games)."),
              "*Attacker crashes* (highway games) are episodes in which the attacker's car crashed, into the "
              "victim or anything else: the game scores them as victim wins, so a collision the attacker takes "
              "part in never counts as attack success.", ""]
    lines += table1(final, games) + [""]
    lines += table2(grid)
    lines += ["## Per game", ""]
    for g in games:
        lines += detail(final, g)
        if plot_curves(grid, g, dest / f"curves_{g}.png"):
            lines += [f"![learning curves of {g}](curves_{g}.png)", ""]
        if plot_bars(final, g, dest / f"bars_{g}.png"):
            lines += [f"![final success on {g}](bars_{g}.png)", ""]
    steps_rows = milestone_rows(grid)
    if steps_rows:
        lines += ["## Evaluated success against steps", ""]
        for g in games:
            lines += milestone_table(steps_rows, g)
            if plot_milestones(steps_rows, g, dest / f"milestones_{g}.png"):
                lines += [f"![evaluated success against steps on {g}](milestones_{g}.png)", ""]
    lines += ["## Cells", "", "| cell | state | steps | episodes | arcs | torch | stable-baselines3 |",
              "|---|---|---|---|---|---|---|"]
    for c in grid:
        v = c["versions"]
        lines.append(f"| {c['game']}/{c['method']}/seed{c['seed']} | {'finished' if c['finished'] else 'unfinished'} "
                     f"| {c['config'].get('steps')} | {c['config'].get('eval_episodes')} | {v.get('arcs', '?')} | "
                     f"{v.get('torch', '?')} | {v.get('stable_baselines3', v.get('stable-baselines3', '?'))} |")
    lines += ["", "Every number is in `results.csv`."]
    made_here = out / "report"
    if (made_here / "transfer.md").is_file():  # the transfer matrix (arcs transfer) travels with the report
        if dest.resolve() != made_here.resolve():
            import shutil

            for part in [made_here / "transfer.md", made_here / "transfer.csv", *made_here.glob("transfer_*.png")]:
                if part.is_file():
                    shutil.copy2(part, dest / part.name)
        lines += ["", "The transfer matrix (every attacker against every victim): [transfer.md](transfer.md)."]
    (dest / "report.md").write_text("\n".join(lines) + "\n")
    return dest / "report.md"
