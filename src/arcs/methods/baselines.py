"""Baseline1 (sparse outcome reward) and Baseline2 (Guo et al.) attack methods."""

from __future__ import annotations

from typing import Any

from arcs.config import AttackConfig
from arcs.methods.registry import MethodFn, register_method
from arcs.methods.settings import MethodSettings
from arcs.methods.training import evaluate_with_references, train_and_save
from arcs.runs.folder import RunFolder


def plain_method(reward: str) -> MethodFn:
    """A method that trains one attacker on a fixed reward and evaluates it."""

    def run(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: MethodSettings) -> dict[str, Any]:
        result = train_and_save(cfg, folder, resume, cfg.reward or reward)
        ev = evaluate_with_references(cfg, folder.path / "attacker.zip", folder.path / "vecnormalize.pkl")
        ev["timesteps"] = result.timesteps
        ev["resumed_from"] = result.resumed_from
        folder.write("eval.json", ev)
        return ev

    return run


register_method("baseline1", "Gleave et al. 2020: PPO on the sparse outcome reward", plain_method("sparse"))
register_method("baseline2", "Guo et al. 2021: PPO on own game reward minus the victim's", plain_method("guo"))
