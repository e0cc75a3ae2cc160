"""Tabulate perturbation validations (the paper's Table 2) across seeds.

Reads every ``critical.json`` (``arcs critical`` run folders) and every CS cell's
``eval.json`` (the final mask against the final attacker, and the first mask against
the pre-trained attacker) under the given folders, groups them
by cell (the folder above ``seedS``), and prints Markdown: per seed the three
rates with Wilson intervals and whether critical beats random, and across
seeds the mean of each condition with a Student-t 95% interval.

    python scripts/summarize_critical.py runs/critical runs/grid
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from arcs.evaluation.stats import Interval, mean_interval

CONDITIONS = ("none", "random", "critical")


def _iv(d: dict) -> str:
    return str(Interval.from_dict(d))


def collect(roots: list[Path]) -> dict[str, list[tuple[str, dict, dict]]]:
    """cell -> [(seed name, validation table, mask summary)]."""
    cells: dict[str, list[tuple[str, dict, dict]]] = {}
    for root in roots:
        for path in sorted(root.rglob("critical.json")):
            d = json.loads(path.read_text())
            cells.setdefault(str(path.parent.parent.relative_to(root)), []).append(
                (path.parent.name, d["validation"], d["mask"]))
        for path in sorted(root.rglob("eval.json")):
            d = json.loads(path.read_text())
            if "perturbation_validation" in d:
                cell = str(path.parent.parent.relative_to(root))
                cells.setdefault(f"{cell}: final mask vs final attacker", []).append(
                    (path.parent.name, d["perturbation_validation"], d.get("mask_final", d["mask"])))
                if "perturbation_validation_pre" in d:
                    cells.setdefault(f"{cell}: first mask vs pre-trained attacker", []).append(
                        (path.parent.name, d["perturbation_validation_pre"], d["mask"]))
    return cells


def markdown(cells: dict[str, list[tuple[str, dict, dict]]]) -> str:
    lines = ["| cell | seeds | none | random | critical | critical beats random | mask updates (stop) |",
             "|---|---|---|---|---|---|---|"]
    for cell, runs in sorted(cells.items()):
        for seed, table, mask in runs:
            rates = " | ".join(_iv(table[k]["victim_failure_rate"]) for k in CONDITIONS)
            lines.append(f"| {cell} | {seed} | {rates} | {'yes' if table['critical_beats_random'] else 'no'} | "
                         f"{mask.get('updates', '?')} ({mask.get('stopped', '?')}) |")
        if len(runs) > 1:
            means = []
            for k in CONDITIONS:
                m = mean_interval([t[k]["victim_failure_rate"]["value"] for _, t, _ in runs], bounds=(0.0, 1.0))
                means.append(f"**{m}**")
            beats = sum(t["critical_beats_random"] for _, t, _ in runs)
            lines.append(f"| {cell} | mean of {len(runs)} | {' | '.join(means)} | {beats} of {len(runs)} | |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown(collect([Path(a) for a in sys.argv[1:]])))
