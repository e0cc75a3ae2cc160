"""The CS methods (``baseline1cs``, ``baseline2cs``): a baseline reward, then critical-state fine-tuning."""

from __future__ import annotations

from typing import Any

from arcs.config import AttackConfig
from arcs.methods.cs.pipeline import run_cs_pipeline
from arcs.methods.cs.settings import ARCSSettings, CSSettings
from arcs.methods.registry import MethodFn, register_method
from arcs.rewards.baselines import sparse_reward_name
from arcs.runs.folder import RunFolder


def cs_method(base_reward: str, label: str) -> MethodFn:
    def run(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: CSSettings) -> dict[str, Any]:
        reward = sparse_reward_name(cfg.game) if base_reward == "sparse" else base_reward  # the game's tie rule
        return run_cs_pipeline(cfg, folder, resume, cfg.reward or reward, label, settings)

    return run


register_method("baseline1cs", "Baseline1 pre-training, then critical-state fine-tuning",
                cs_method("sparse", "Baseline1"), CSSettings)
register_method("baseline2cs", "Baseline2 pre-training, then critical-state fine-tuning",
                cs_method("guo", "Baseline2"), CSSettings)

__all__ = ["ARCSSettings", "CSSettings", "cs_method", "run_cs_pipeline"]
