"""Experiment files: one YAML file per paper table or figure, each with a ``fast`` and a ``paper`` variant.

A file (``configs/experiments/NAME.yaml``) holds a description and its variants;
a variant names the grid (``games``, ``methods``, ``seeds``, ``workers``) and the
``settings`` every cell runs with (an ``arcs attack`` config: steps, evaluation, PPO,
method settings).  ``arcs experiment run NAME --variant V --out DIR`` runs that grid
(:func:`arcs.experiments.grid.run_grid`: cells are ordinary run folders, finished
cells are skipped, killed ones resumed) and writes its report (``arcs report``).
The folder remembers its experiment and variant; another one in the same folder is
refused, so two grids are never mixed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from arcs.errors import ArcsError

SPEC_NAME = "experiment.json"


@dataclass
class Variant:
    """One variant of an experiment: the grid and the cells' settings."""

    games: list[str]
    methods: list[str]
    seeds: list[int]
    workers: int = 1
    settings: dict[str, Any] = field(default_factory=dict)
    victims: dict[str, list[str]] = field(default_factory=dict)  # game -> victims of the transfer matrix
    transfer_episodes: int = 100


def experiments_dirs() -> list[Path]:
    """Where experiment files are looked up by name: ``./configs/experiments``, then the source tree's."""
    import arcs

    here = Path.cwd() / "configs" / "experiments"
    src = Path(arcs.__file__).resolve().parents[2] / "configs" / "experiments"
    return [here] + ([src] if src != here else [])


def find(name: str) -> Path:
    """The experiment file named ``name`` (a path, or a name in :func:`experiments_dirs`)."""
    path = Path(name)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return path
    for d in experiments_dirs():
        if (d / f"{name}.yaml").is_file():
            return d / f"{name}.yaml"
    known = sorted({p.stem for d in experiments_dirs() if d.is_dir() for p in d.glob("*.yaml")})
    raise ArcsError(f"no experiment {name!r}; known: {', '.join(known) or 'none'} (or give a .yaml file)")


def load(name: str) -> tuple[Path, dict[str, Any]]:
    path = find(name)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ArcsError(f"{path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("variants"), dict) or not data["variants"]:
        raise ArcsError(f"{path} must hold a 'variants' mapping (e.g. fast: and paper:)")
    return path, data


def variant(data: dict[str, Any], name: str, path: Path) -> Variant:
    if name not in data["variants"]:
        raise ArcsError(f"{path.stem} has no variant {name!r}; it has: {', '.join(data['variants'])}")
    raw = data["variants"][name]
    try:
        return Variant(**raw)
    except TypeError as exc:
        raise ArcsError(f"variant {name} of {path}: {exc}") from None


def run_experiment(name: str, variant_name: str, out: Path, workers: int | None = None, executor: str = "local",
                   address: str | None = None) -> Path:
    """Run (or resume) one variant of an experiment into ``out``; the path of its report."""
    from arcs.experiments.grid import run_grid
    from arcs.games import check_game_name
    from arcs.methods import METHODS
    from arcs.reports.grid_report import write_report

    path, data = load(name)
    v = variant(data, variant_name, path)
    for g in v.games:
        check_game_name(g)
    for m in v.methods:
        METHODS.entry(m)
    record = {"experiment": path.stem, "variant": variant_name, "description": data.get("description", ""),
              "spec": v.__dict__}
    out.mkdir(parents=True, exist_ok=True)
    saved = out / SPEC_NAME
    if saved.is_file():
        old = json.loads(saved.read_text())
        if (old.get("experiment"), old.get("variant"), old.get("spec")) != (path.stem, variant_name, v.__dict__):
            raise ArcsError(f"{out} holds experiment {old.get('experiment')} ({old.get('variant')}) with other "
                            "settings; use another --out")
    saved.write_text(json.dumps(record, indent=2))
    cells_cfg = out / "cells.yaml"
    cells_cfg.write_text(yaml.safe_dump(v.settings, sort_keys=False))
    results = run_grid(out, v.games, v.methods, v.seeds, cells_cfg, None, workers or v.workers,
                       executor=executor, address=address)
    failed = [f for f, rc in results if rc != 0]
    for f in failed:
        print(f"cell failed: {f} (see its log next to it; run the same command again to resume)")
    command = f"arcs experiment run {path.stem} --variant {variant_name} --out {out}"
    if v.victims:
        from arcs.experiments.transfer import write_transfer

        write_transfer(out, v.victims, v.transfer_episodes)
    return write_report(out, f"{path.stem} ({variant_name}): {data.get('description', '')}".strip(), command)
