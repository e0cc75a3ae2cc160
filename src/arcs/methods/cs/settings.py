"""Settings of critical-state fine-tuning (the CS methods and ``arcs``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Self

from arcs.config import AttackConfig, PPOConfig
from arcs.critical.settings import MaskSettings
from arcs.errors import ArcsError
from arcs.finetune.reward import RFT_FORMS
from arcs.methods.settings import MethodSettings, SearchSettings, check_positive

FINETUNE_MODES = ("rft", "resets")


@dataclass
class CSSettings(MethodSettings):
    """The paper's CS defaults (lambda, K, C1/C2 from the game, d1 = d2 = 5), and how the mask learns.

    The mask's budgets are PPO updates (see :class:`arcs.critical.settings.MaskSettings`):
    ``mask_updates`` at most for the first mask (it stops when converged), and
    ``mask_refit_updates`` for each re-fit during fine-tuning.  ``refit_every``
    (K) defaults to the paper's 10, lowered when the fine-tuning budget would
    give fewer than two re-fits (the run says so).
    """

    finetune_steps: int | None = None  # attacker steps after pre-training (default steps // 2)
    lam: float = 0.3  # lambda: weight of R_ft
    refit_every: int | None = None  # K (default: 10, or less so that the mask is re-fitted at least twice)
    rft: str = "paper"  # paper | counterfactual | potential (see arcs.finetune.reward)
    c1: int | None = None
    c2: int | None = None
    d1: float = 5.0
    d2: float = 5.0
    clip: float = 5.0
    mask_updates: int = 150
    mask_min_updates: int = 100
    mask_refit_updates: int = 20
    mask_n_steps: int = 256
    mask_dense_reward: bool = False
    mask_objective: str = "failure"  # failure (the paper's) | rescue (see arcs.critical.settings.MaskSettings)
    mask_normalised_penalty: bool = True
    mask_nu_max: float | None = 1.0
    warm_start_epochs: int = 30  # P~ and pi~_O on the pre-training rollouts before fine-tuning (0: none)
    warm_start_transitions: int = 65_536
    validation_episodes: int = 200
    validation_doses: bool = True  # the dose-response table
    # how fine-tuning uses the critical states: rft (the paper's: R + lambda * R_ft) or resets (ours, after
    # RICE: a share of episodes starts from the states the mask ranks most critical, on R alone)
    finetune_mode: str = "rft"
    reset_share: float = 0.4  # resets: the share of fine-tuning episodes that start from a critical state
    reset_bank_size: int = 256  # resets: the states kept (the mask's highest perturbation probabilities)
    reset_episodes: int = 50  # resets: episodes of the pre-trained attacker the states are drawn from
    # the gate before fine-tuning: the mask is used only if perturbing the victim where it says (against the
    # pre-trained attacker) fails the victim at least this much more often than no perturbation; otherwise
    # fine-tuning is plain training (the same budget). null: always fine-tune with the mask
    gate_margin: float | None = 0.1

    def resolve(self, cfg: AttackConfig) -> Self:
        out = dataclasses.replace(self)
        # The fine-tuning budget defaults to half the pre-training budget (the paper gives none).
        if out.finetune_steps is None:
            out.finetune_steps = max(cfg.steps // 2, 1)
        if out.rft not in RFT_FORMS:
            raise ArcsError(f"setting rft must be one of {', '.join(RFT_FORMS)}, got {out.rft!r}")
        if out.finetune_mode not in FINETUNE_MODES:
            raise ArcsError(f"setting finetune_mode must be one of {', '.join(FINETUNE_MODES)}, "
                            f"got {out.finetune_mode!r}")
        if out.gate_margin is not None and not -1.0 <= out.gate_margin <= 1.0:
            raise ArcsError(f"setting gate_margin must be in [-1, 1] (a difference of failure rates) or null, "
                            f"got {out.gate_margin}")
        if not 0.0 < out.reset_share <= 1.0:
            raise ArcsError(f"setting reset_share must be in (0, 1], got {out.reset_share}")
        check_positive(out, ("finetune_steps", "refit_every", "validation_episodes", "reset_bank_size",
                             "reset_episodes"), "cs")
        self.mask().validate()
        return out

    def mask(self) -> MaskSettings:
        """The mask's training settings."""
        return MaskSettings(updates=self.mask_updates, min_updates=min(self.mask_min_updates, self.mask_updates),
                            refit_updates=self.mask_refit_updates, n_steps=self.mask_n_steps,
                            dense_reward=self.mask_dense_reward, normalised_penalty=self.mask_normalised_penalty,
                            nu_max=self.mask_nu_max, objective=self.mask_objective)

    def schedule(self, ppo: PPOConfig) -> RefitSchedule:
        """How many attacker updates fine-tuning has, K, and how many re-fits that gives."""
        assert self.finetune_steps is not None
        updates = -(-self.finetune_steps // (ppo.n_steps * ppo.n_envs))
        if self.refit_every is not None:
            k = self.refit_every
        else:
            k = PAPER_K if updates // PAPER_K >= 2 else max(1, updates // 2)
        return RefitSchedule(updates, k, updates // k, self.refit_every is None and k != PAPER_K)


PAPER_K = 10


@dataclass(frozen=True)
class RefitSchedule:
    updates: int  # attacker updates in fine-tuning
    every: int  # K
    refits: int  # during fine-tuning (the final re-fit against the final attacker comes on top)
    lowered: bool  # K below the paper's 10 so that the mask is re-fitted at least twice

    def message(self) -> str:
        text = f"fine-tuning: {self.updates} attacker updates, mask re-fitted every {self.every} ({self.refits} times)"
        if self.lowered:
            text += (f"; K (attacker updates between mask re-fits) lowered from the paper's {PAPER_K}, which would "
                     f"re-fit {self.updates // PAPER_K} times")
        elif self.refits < 2:
            text += "; this budget is too short for two re-fits: raise finetune_steps or lower refit_every"
        return text


@dataclass
class ARCSSettings(CSSettings, SearchSettings):
    """``arcs``: the reward search's settings followed by the CS pipeline's."""

    def resolve(self, cfg: AttackConfig) -> ARCSSettings:
        # each parent's resolve copies the whole object and fills in only its own budgets
        return SearchSettings.resolve(CSSettings.resolve(self, cfg), cfg)
