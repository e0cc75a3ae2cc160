"""``arcs critical``: train the mask against an attacker and validate it (the paper's Table 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.attackers import resolve_attacker
from arcs.config import AttackConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.mask import train_mask
from arcs.critical.settings import MaskSettings
from arcs.critical.validate import default_doses, validate
from arcs.reports.critical_report import write_critical_report
from arcs.reports.plots import plot_dose_response, plot_mask
from arcs.runs.folder import RunFolder
from arcs.train.attacker_env import EnvSpec


def run_critical(cfg: AttackConfig, out: Path, attacker: str, episodes: int, settings: MaskSettings,
                 c1: int | None = None, c2: int | None = None, doses: bool = True) -> dict[str, Any]:
    """Train pi_M against ``attacker`` (any spec of :mod:`arcs.attackers`), then validate it."""
    spec = EnvSpec(cfg.game, cfg.victim, "game", cfg.victim_stochastic, game_kwargs=dict(cfg.game_kwargs))
    game = spec.make_game()
    c1 = c1 if c1 is not None else game.critical_defaults.c1
    c2 = c2 if c2 is not None else game.critical_defaults.c2
    att = resolve_attacker(attacker, game, seed=cfg.seed)
    duals = DualState(c1=c1, c2=c2, normalised=settings.normalised_penalty, nu_max=settings.nu_max)
    folder = RunFolder.create(out, {**cfg.to_dict(), "command": "critical", "attacker": att.label,
                                    "c1": c1, "c2": c2, "episodes": episodes, "mask": settings.__dict__})
    res = train_mask(spec, att.single, duals, cfg.ppo, settings, seed=cfg.seed, log=folder.append_metrics,
                     tensorboard=str(folder.tensorboard))
    res.policy.save(str(folder.path / "mask"))
    table = validate(spec, att.single, res.policy, episodes, seed=cfg.eval_seed,
                     doses=default_doses(c1, c2) if doses else None)
    summary = {"game": cfg.game, "victim": spec.victim or game.default_victim, "attacker": att.label,
               "seed": cfg.seed, "c1": c1, "c2": c2, "mask": res.summary(), "validation": table,
               "critical_beats_random": table["critical_beats_random"]}
    folder.write("critical.json", summary)
    title = f"{cfg.game}: mask against {att.label}"
    plot_mask(res.rows, folder.path / "mask_training.png", c1, c2, title)
    plot_dose_response(table["dose_response"], folder.path / "dose_response.png", c1, c2, title)
    write_critical_report(folder.path, summary)
    folder.set_status("finished")
    return summary
