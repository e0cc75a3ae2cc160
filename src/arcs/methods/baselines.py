"""Baseline1 (sparse outcome reward) and Baseline2 (Guo et al.) attack methods."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from arcs.config import AttackConfig
from arcs.methods.registry import MethodFn, register_method
from arcs.methods.settings import MethodSettings
from arcs.methods.training import evaluate_with_references, train_and_save
from arcs.rewards.baselines import sparse_reward_name
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed


@dataclass
class SparseSettings(MethodSettings):
    """Baseline1's settings."""

    # a tie scores -1 like a loss (Gleave et al.'s Sumo reward); None: the game's default (on for the
    # MuJoCo Sumo games, off elsewhere). Every report still counts ties separately.
    tie_as_loss: bool | None = None


def plain_method(reward: str | Callable[[AttackConfig, Any], str]) -> MethodFn:
    """A method that trains one attacker on a fixed reward (or one chosen from the config and
    settings) and evaluates it."""

    def run(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: MethodSettings) -> dict[str, Any]:
        name = reward if isinstance(reward, str) else reward(cfg, settings)
        result = train_and_save(cfg, folder, resume, cfg.reward or name)
        with timed(folder.path, "evaluate"):
            ev = evaluate_with_references(cfg, folder.path / "attacker.zip", folder.path / "vecnormalize.pkl")
        ev["timesteps"] = result.timesteps
        ev["resumed_from"] = result.resumed_from
        ev["reward"] = cfg.reward or name
        folder.write("eval.json", ev)
        return ev

    return run


register_method("baseline1", "Gleave et al. 2020: PPO on the sparse outcome reward",
                plain_method(lambda cfg, s: sparse_reward_name(cfg.game, s.tie_as_loss)), SparseSettings)
register_method("baseline2", "Guo et al. 2021: PPO on own game reward minus the victim's", plain_method("guo"))
