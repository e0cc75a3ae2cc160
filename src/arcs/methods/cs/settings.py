"""Settings of critical-state fine-tuning (the CS methods and ``arcs``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from arcs.config import AttackConfig
from arcs.methods.settings import MethodSettings, SearchSettings


@dataclass
class CSSettings(MethodSettings):
    """The paper's CS defaults; C1/C2 default to the game's, budgets to fractions of ``steps``."""

    finetune_steps: int | None = None  # attacker steps after pre-training (default steps // 2)
    mask_steps: int | None = None  # initial mask training (default steps // 2)
    mask_refit_steps: int | None = None  # each re-optimisation of the mask (default steps // 5)
    lam: float = 0.3  # lambda: weight of R_ft
    refit_every: int = 10  # K: re-optimise pi_M every K attacker updates
    c1: int | None = None
    c2: int | None = None
    d1: float = 5.0
    d2: float = 5.0
    clip: float = 5.0
    validation_episodes: int = 200

    def resolve(self, cfg: AttackConfig) -> CSSettings:
        out = dataclasses.replace(self)
        # Budgets default to fractions of the pre-training budget (the paper gives none).
        if out.finetune_steps is None:
            out.finetune_steps = max(cfg.steps // 2, 1)
        if out.mask_steps is None:
            out.mask_steps = max(cfg.steps // 2, 1)
        if out.mask_refit_steps is None:
            out.mask_refit_steps = max(cfg.steps // 5, 1)
        return out


@dataclass
class ARCSSettings(CSSettings, SearchSettings):
    """``arcs``: the reward search's settings followed by the CS pipeline's."""

    def resolve(self, cfg: AttackConfig) -> ARCSSettings:
        cs = CSSettings.resolve(self, cfg)
        search = SearchSettings.resolve(self, cfg)
        return dataclasses.replace(self, **{f.name: getattr(cs, f.name) for f in dataclasses.fields(CSSettings)},
                                   search_steps=search.search_steps)
