"""Methods x games x seeds grids: run every cell as its own ``arcs attack``, then tabulate.

Each cell is a run folder ``OUT/GAME/METHOD/seedS``; finished cells are skipped and
interrupted ones resumed, so a grid can be re-run after a crash.  ``summarize``
reads every ``eval.json`` and reports, per game and attacker, the mean success
rate across seeds with a Student-t 95% interval and the pooled Wilson interval.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arcs.errors import ArcsError
from arcs.evaluation.stats import mean_interval, wilson
from arcs.reports.grid_report import reference_names
from arcs.runs.folder import RunFolder, write_json


def cell_dir(out: Path, game: str, method: str, seed: int) -> Path:
    return out / game / method / f"seed{seed}"


def _die_with_parent() -> None:
    """In a cell's ``arcs attack`` process: end with the job process that started it (Linux), so a
    killed or interrupted grid leaves no cell running."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


@dataclass(frozen=True)
class CellJob:
    """One grid cell as an executor job (:class:`~arcs.runs.executors.Job`): an ``arcs attack`` process for
    ``out/GAME/METHOD/seedS`` (resumed if its folder exists, skipped if finished), its output in
    ``seedS.log``; ``cores`` is its share of a local machine (``$ARCS_CORES``), ``cpus`` and ``memory_mb``
    what it declares as a Ray task."""

    out: Path
    game: str
    method: str
    seed: int
    config: Path | None = None
    steps: int | None = None
    extra_args: tuple[str, ...] = ()
    cores: int | None = None
    cpus: int = 1
    memory_mb: int = 4096

    @property
    def key(self) -> str:
        return f"{self.game}/{self.method}/seed{self.seed}"

    @property
    def label(self) -> str:
        return f"cell {self.key}"

    @property
    def folder(self) -> Path:
        return cell_dir(self.out, self.game, self.method, self.seed)

    @property
    def result_path(self) -> Path:
        return self.folder.parent / f"seed{self.seed}.result.json"

    def command(self) -> list[str]:
        """The ``arcs attack`` command line of this cell."""
        cmd = [sys.executable, "-m", "arcs", "attack"]
        if (self.folder / "config.json").is_file():
            return cmd + ["--resume", "--out", str(self.folder)]
        cmd += ["--game", self.game, "--method", self.method, "--seed", str(self.seed), "--out", str(self.folder),
                *self.extra_args]
        if self.config is not None:
            cmd += ["--config", str(self.config)]
        if self.steps is not None:
            cmd += ["--steps", str(self.steps)]
        return cmd

    def __call__(self, under_ray: bool = False) -> dict[str, Any]:
        """Run the cell (unless finished) and return ``{"folder", "rc"}``."""
        rc = 0
        if not RunFolder(self.folder).finished():
            cmd = self.command()
            self.folder.parent.mkdir(parents=True, exist_ok=True)
            with open(self.folder.parent / f"seed{self.seed}.log", "a") as log:
                env = {**os.environ, "ARCS_CORES": str(self.cores)} if self.cores else None
                rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    preexec_fn=_die_with_parent).returncode
        res = {"key": self.key, "folder": str(self.folder), "rc": rc}
        write_json(self.result_path, res)
        return res

    def failed(self, error: str, wall_s: float = 0.0) -> dict[str, Any]:
        """The result of a cell whose job process never reported."""
        return {"key": self.key, "folder": str(self.folder), "rc": -1, "error": error}

    def resources(self) -> dict[str, Any]:
        return {"num_cpus": self.cpus, "memory": self.memory_mb * 2**20}


def run_grid(out: Path, games: list[str], methods: list[str], seeds: list[int], config: Path | None = None,
             steps: int | None = None, workers: int = 1, extra_args: list[str] | None = None,
             executor: str = "local", address: str | None = None, cell_cpus: int = 1,
             cell_memory_mb: int = 4096) -> list[tuple[str, int]]:
    """Run (or resume) every cell, each in its own ``arcs attack`` process, through the executor
    registered as ``executor`` (:data:`~arcs.runs.executors.EXECUTORS`, the same as the reward search's).

    ``local``: ``workers`` cells at a time on this machine, each with its share of the cores
    (``$ARCS_CORES``): on a small machine, cells side by side use the cores better than one
    cell sharded over them (benchmarks/bench_training.py).  ``ray``: every cell is a Ray task
    declaring ``cell_cpus`` CPUs and ``cell_memory_mb`` of memory, on the cluster at ``address``
    (default: a local Ray instance with ``workers`` x ``cell_cpus`` CPUs); the grid folder must be
    on a file system every node sees.  Both run the same command per cell, so they give the same table.
    """
    from arcs.runs.executors import EXECUTORS, make_executor
    from arcs.train.shards import usable_cores

    if executor not in EXECUTORS:
        raise ArcsError(f"unknown grid executor {executor!r}: {', '.join(EXECUTORS.names())}")
    workers = max(1, workers)
    ray = executor == "ray"
    # each cell's share of the cores: its declared CPUs on a Ray node, else this machine's cores over workers
    cores = cell_cpus if ray else max(1, usable_cores() // workers) if workers > 1 else None
    root, cfg = (out.resolve(), config.resolve() if config else None) if ray else (out, config)
    jobs = [CellJob(root, g, m, s, cfg, steps, tuple(extra_args or ()), cores, cell_cpus, cell_memory_mb)
            for g in games for m in methods for s in seeds]
    ex = make_executor(executor, workers, address, cpus_per_job=cell_cpus)
    try:
        results = ex.run(jobs, timeout_s=math.inf)
    finally:
        ex.close()
    return [(r["folder"], int(r["rc"])) for r in results]


def collect(out: Path) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """game -> attacker label -> per-seed result dicts, from every finished cell."""
    table: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for ev in sorted(out.glob("*/*/seed*/eval.json")):
        game, method = ev.parts[-4], ev.parts[-3]
        summary = json.loads(ev.read_text())
        refs = reference_names(summary)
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
