"""``arcs critical``: train the mask against an attacker and validate it (the paper's Table 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.critical.lagrangian import DualState
from arcs.critical.mask import train_mask
from arcs.critical.validate import validate
from arcs.runs.folder import RunFolder
from arcs.train.attacker_env import EnvSpec
from arcs.train.policies import attacker_function
from arcs.train.ppo import load_attacker


def run_critical(cfg: AttackConfig, out: Path, attacker: Path | None, episodes: int,
                 c1: int | None = None, c2: int | None = None) -> dict[str, Any]:
    """Train pi_M for ``cfg.steps`` against ``attacker`` (zero attacker if None); validate over ``episodes``."""
    from arcs.reports.plots import plot_mask

    spec = EnvSpec(cfg.game, cfg.victim, "game", cfg.victim_stochastic)
    game = spec.make_game()
    c1 = c1 if c1 is not None else game.critical_defaults.c1
    c2 = c2 if c2 is not None else game.critical_defaults.c2
    folder = RunFolder.create(out, {**cfg.to_dict(), "command": "critical", "attacker": str(attacker or "zero"),
                                    "c1": c1, "c2": c2, "episodes": episodes})
    model, norm = (load_attacker(attacker, attacker.with_name("vecnormalize.pkl")) if attacker is not None
                   else (None, None))
    att = attacker_function(model, norm, game.attacker_action_space)
    duals = DualState(c1=c1, c2=c2)
    res = train_mask(spec, att, cfg.steps, duals, cfg.ppo, seed=cfg.seed, log=folder.append_metrics,
                     tensorboard=str(folder.tensorboard))
    res.policy.save(str(folder.path / "mask"))
    table = validate(spec, att, res.policy, episodes, seed=cfg.eval_seed)
    summary = {"game": cfg.game, "victim": spec.victim or game.default_victim, "attacker": str(attacker or "zero"),
               "c1": c1, "c2": c2, "final_mean_n": res.final_mean_n(), "nu1": duals.nu1, "nu2": duals.nu2,
               "validation": table}
    folder.write("critical.json", summary)
    plot_mask(res.rows, folder.path / "mask_training.png", c1, c2)
    folder.set_status("finished")
    return summary
