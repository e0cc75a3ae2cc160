"""How the mask pi_M is trained: budgets in PPO updates with a convergence rule, returns, penalty scale."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from arcs.config import PPOConfig

MASK_OBJECTIVES = ("failure", "rescue")


@dataclass
class MaskSettings:
    """Training of pi_M (module 2).

    Budgets are PPO updates, not steps: a new mask trains for at most
    ``updates`` updates and stops early, with the last ``window`` updates' mean
    N inside [0.9 C2, 1.1 C1], once their victim failure rate reaches
    ``saturation`` (after at least 3 windows) or, after at least
    ``min_updates``, has not improved on its best by ``tolerance`` for
    ``patience`` updates (critical states can take ~80 updates to be found, as
    on sumo2d against the charger).  A re-fit runs ``refit_updates`` updates.

    Returns suit a terminal outcome: gamma = 1 and GAE lambda = 1 (Monte-Carlo
    returns, so a perturbation 90 steps before the end gets the same credit as
    one just before it) and no reward normalisation (the outcome is already
    +-1).  Every other PPO setting is the attacker's, except the rollout length
    ``n_steps`` per env (256: many short updates, since the signal is one
    outcome per episode).
    """

    updates: int = 150
    min_updates: int = 100
    refit_updates: int = 20
    n_steps: int = 256
    window: int = 10
    patience: int = 30
    tolerance: float = 0.02
    saturation: float = 0.98
    gamma: float = 1.0
    gae_lambda: float = 1.0
    dense_reward: bool = False  # add the victim's dense game reward to its outcome
    # "failure" (the paper's): pi_M is trained to make the victim fail, so its states are those where a
    # random victim action dooms it.  "rescue" (ours): trained to make the victim win, so its states are
    # those where a random action saves it, i.e. where the victim's own action is what loses (on sumo2d
    # random actions rescue the victim far more often than they doom it, docs/results.md).
    objective: str = "failure"
    normalised_penalty: bool = True  # Theorem 2 on N / C1 (see arcs.critical.lagrangian)
    nu_max: float | None = 1.0

    def ppo(self, attacker: PPOConfig) -> PPOConfig:
        """The mask's PPO settings: the attacker's, with this rollout length and return settings."""
        per_update = self.n_steps * attacker.n_envs
        return dataclasses.replace(attacker, n_steps=self.n_steps, gamma=self.gamma, gae_lambda=self.gae_lambda,
                                   norm_reward=False, batch_size=min(attacker.batch_size, per_update))

    def validate(self) -> None:
        from arcs.errors import ArcsError

        for name in ("updates", "refit_updates", "n_steps", "window"):
            if getattr(self, name) < 1:
                raise ArcsError(f"mask {name} must be at least 1, got {getattr(self, name)}")
        if self.min_updates > self.updates:
            raise ArcsError(f"mask min_updates ({self.min_updates}) exceeds updates ({self.updates})")
        if self.objective not in MASK_OBJECTIVES:
            raise ArcsError(f"mask objective must be one of {', '.join(MASK_OBJECTIVES)}, got {self.objective!r}")
