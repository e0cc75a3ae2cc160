"""Where a run's time went: wall and CPU seconds of each phase, kept in the run folder.

Every timed phase appends one row to ``RUN/timings.jsonl`` when it ends, or when it is
interrupted (``"interrupted": true``), so a resumed run keeps the time its earlier sessions spent:

    {"phase": "search", "wall_s": 131.2, "cpu_s": 255.0, "load_start": 0.4, "load_end": 2.1, "time": ...}

``cpu_s`` is this process's CPU time and that of its finished children (the search's workers,
the shards, the evaluation's forked processes), so ``cpu_s / wall_s`` is about the cores the phase
kept busy. ``load_*`` are the machine's 1-minute load averages: a phase timed beside other jobs says
so. :func:`summarise` adds the rows up per phase; the whole run is the ``run`` phase.
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from arcs.runs.folder import RunFolder

TIMINGS = "timings.jsonl"
RUN_PHASE = "run"  # the whole of a run (every session of it), around its method


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its children that have ended."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _load() -> float | None:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # not every platform has it
        return None


@contextmanager
def timed(folder: Path, phase: str) -> Iterator[None]:
    """Time the block as ``phase`` of the run in ``folder``: a row in ``timings.jsonl`` when it ends."""
    wall0, cpu0, load0 = time.perf_counter(), cpu_seconds(), _load()
    interrupted = True
    try:
        yield
        interrupted = False
    finally:
        row: dict[str, Any] = {"phase": phase, "wall_s": round(time.perf_counter() - wall0, 3),
                               "cpu_s": round(cpu_seconds() - cpu0, 3), "load_start": load0,
                               "load_end": _load(), "time": time.time()}
        if interrupted:
            row["interrupted"] = True
        if folder.is_dir():
            RunFolder(folder).append_jsonl(TIMINGS, row)


def read_timings(folder: Path) -> list[dict[str, Any]]:
    """The rows of ``folder/timings.jsonl`` (a torn last line from a crash is dropped)."""
    return RunFolder(folder).read_jsonl(TIMINGS)


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per phase (in the order they first ran): wall and CPU seconds over every session, how many
    sessions ran it; ``wall_s`` of the whole run; ``sessions`` (more than 1: a resumed run, whose wall
    time is the sum of its sessions'); the highest load seen."""
    phases: dict[str, dict[str, Any]] = {}
    for r in rows:
        p = phases.setdefault(r["phase"], {"wall_s": 0.0, "cpu_s": 0.0, "sessions": 0})
        p["wall_s"] = round(p["wall_s"] + r["wall_s"], 3)
        p["cpu_s"] = round(p["cpu_s"] + r["cpu_s"], 3)
        p["sessions"] += 1
    whole = phases.pop(RUN_PHASE, None)
    loads = [x for r in rows for x in (r.get("load_start"), r.get("load_end")) if isinstance(x, int | float)]
    return {"wall_s": whole["wall_s"] if whole else round(sum(p["wall_s"] for p in phases.values()), 3),
            "sessions": whole["sessions"] if whole else 1, "max_load": max(loads, default=None),
            "phases": phases}


def describe(summary: dict[str, Any]) -> str:
    """One line: the run's wall time and each phase's share, e.g. for the end of ``arcs attack``."""
    parts = ", ".join(f"{name} {p['wall_s']:.0f}" for name, p in summary["phases"].items())
    text = f"wall time {summary['wall_s']:.0f} s" + (f" ({parts})" if parts else "")
    if summary["sessions"] > 1:
        text += f"; over {summary['sessions']} sessions (resumed)"
    if summary["max_load"] is not None:
        text += f"; load average up to {summary['max_load']:.1f}"
    return text
