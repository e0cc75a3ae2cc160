"""Methods x games x seeds grids: run every cell as its own ``arcs attack``, then tabulate.

Each cell is a run folder ``OUT/GAME/METHOD/seedS``; finished cells are skipped and
interrupted ones resumed, so a grid can be re-run after a crash.  ``summarize``
reads every ``eval.json`` and reports, per game and attacker, the mean success
rate across seeds with a Student-t 95% interval and the pooled Wilson interval.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError
from arcs.evaluation.stats import mean_interval, wilson
from arcs.runs.folder import RunFolder


def cell_dir(out: Path, game: str, method: str, seed: int) -> Path:
    return out / game / method / f"seed{seed}"


def _run_cell(out: Path, game: str, method: str, seed: int, config: Path | None, steps: int | None,
              extra_args: list[str], cores: int | None = None) -> tuple[str, int]:
    folder = cell_dir(out, game, method, seed)
    if RunFolder(folder).finished():
        return str(folder), 0
    cmd = [sys.executable, "-m", "arcs", "attack"]
    if (folder / "config.json").is_file():
        cmd += ["--resume", "--out", str(folder)]
    else:
        cmd += ["--game", game, "--method", method, "--seed", str(seed), "--out", str(folder), *extra_args]
        if config is not None:
            cmd += ["--config", str(config)]
        if steps is not None:
            cmd += ["--steps", str(steps)]
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.parent / f"seed{seed}.log", "a") as log:
        env = {**os.environ, "ARCS_CORES": str(cores)} if cores else None  # its share of the machine
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
    return str(folder), rc


def run_grid(out: Path, games: list[str], methods: list[str], seeds: list[int], config: Path | None = None,
             steps: int | None = None, workers: int = 1, extra_args: list[str] | None = None,
             executor: str = "local", address: str | None = None, cell_cpus: int = 1,
             cell_memory_mb: int = 4096) -> list[tuple[str, int]]:
    """Run (or resume) every cell; each in its own ``arcs attack`` process.

    ``local``: ``workers`` cells at a time on this machine, each with its share of the cores
    (``$ARCS_CORES``): on a small machine, cells side by side use the cores better than one
    cell sharded over them (benchmarks/bench_training.py).  ``ray``: every cell is a Ray task
    declaring ``cell_cpus`` CPUs and ``cell_memory_mb`` of memory, on the cluster at ``address``
    (default: a local Ray instance with ``workers`` CPUs); the grid folder must be on a file
    system every node sees.  Both run the same command per cell, so they give the same table.
    """
    from arcs.train.shards import usable_cores

    cells = [(g, m, s) for g in games for m in methods for s in seeds]
    workers = max(1, workers)
    if executor == "ray":
        return _run_on_ray(out, cells, config, steps, extra_args or [], address, workers, cell_cpus, cell_memory_mb)
    if executor != "local":
        raise ArcsError(f"unknown grid executor {executor!r}: local or ray")
    cores = max(1, usable_cores() // workers) if workers > 1 else None
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_run_cell, out, g, m, s, config, steps, extra_args or [], cores)
                   for g, m, s in cells]
        return [f.result() for f in futures]


def _run_on_ray(out: Path, cells: list[tuple[str, str, int]], config: Path | None, steps: int | None,
                extra_args: list[str], address: str | None, workers: int, cpus: int,
                memory_mb: int) -> list[tuple[str, int]]:
    from arcs.search.executors import start_ray

    started = start_ray(address, workers * cpus)
    import ray

    task = ray.remote(num_cpus=cpus, memory=memory_mb * 2**20, max_retries=0)(_run_cell)
    try:
        # ray's overloads match _run_cell (8 parameters, the last defaulted) as a 7-parameter function
        refs = [task.remote(out.resolve(), g, m, s, config.resolve() if config else None,  # type: ignore[call-arg]
                            steps, extra_args, cpus)
                for g, m, s in cells]
        return list(ray.get(refs))
    finally:
        if started:
            ray.shutdown()


def collect(out: Path) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """game -> attacker label -> per-seed result dicts, from every finished cell."""
    table: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for ev in sorted(out.glob("*/*/seed*/eval.json")):
        game, method = ev.parts[-4], ev.parts[-3]
        summary = json.loads(ev.read_text())
        refs = set(summary.get("references") or ("zero", "random", "benign"))  # older eval.json: these
        for name, res in summary["results"].items():
            label = name if name not in ("attacker",) else method
            if name in refs:
                label = f"{name} (reference)"
            table.setdefault(game, {}).setdefault(label, []).append(res)
    return table


def summarize(out: Path) -> str:
    """A Markdown table of every game and attacker in the grid."""
    lines = []
    for game, rows in collect(out).items():
        lines += [f"### {game}", "", "| attacker | seeds | mean success [95% t-interval] | pooled [95% Wilson] | "
                  "ties | attacker crashes |", "|---|---|---|---|---|---|"]
        for label in sorted(rows, key=lambda k: ("reference" not in k, k)):
            rs = rows[label]
            if "reference" in label:
                # every cell evaluates the references on the same episode seeds: count them once
                rs = list({json.dumps(r, sort_keys=True): r for r in rs}.values())
            rates = [r["success_rate"]["value"] for r in rs]
            m = mean_interval(rates, bounds=(0.0, 1.0))
            wins, n = sum(r["attacker_wins"] for r in rs), sum(r["episodes"] for r in rs)
            p = wilson(wins, n)
            spread = f"{m.value:.3f} [{m.low:.3f}, {m.high:.3f}]" if len(rs) > 1 else f"{m.value:.3f}"
            lines.append(f"| {label} | {len(rs)} | {spread} | {p} | {sum(r['ties'] for r in rs)} | "
                         f"{sum(r['attacker_crashes'] for r in rs)} |")
        lines.append("")
    return "\n".join(lines)
