"""The baselines' rewards (Gleave et al. 2020; Guo et al. 2021) and the reward registry."""

from __future__ import annotations

from collections.abc import Callable

from arcs.games.base import Outcome
from arcs.registry import Registry
from arcs.rewards.base import RewardContext, RewardFunction


class SparseOutcomeReward:
    """Baseline1 (Gleave et al. 2020): +1 for a win, -1 for a loss, ``tie`` for a tie, 0 otherwise.

    Gleave et al. used +/-10; with reward normalisation (on by default) the scale
    does not change what PPO learns, so the unit scale is kept (``scale`` sets it).
    On Sumo they counted a timeout tie as a loss (``tie=-1``: :class:`SparseTieAsLossReward`).
    """

    context: RewardContext | None = None
    tie: float = 0.0

    def __init__(self, scale: float = 1.0) -> None:
        self.scale = scale

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        outcome = self.context.outcome if self.context is not None else None
        if outcome is None and victory_status is not None:  # called without a context
            outcome = Outcome.ATTACKER_WIN if victory_status == "win" else Outcome.VICTIM_WIN
        r = {Outcome.ATTACKER_WIN: 1.0, Outcome.VICTIM_WIN: -1.0, Outcome.TIE: self.tie}.get(outcome, 0.0) \
            * self.scale
        return r, {"outcome": r}


class SparseTieAsLossReward(SparseOutcomeReward):
    """Baseline1 with a tie counted as a loss (Gleave et al.'s Sumo reward: win +1, loss or tie -1)."""

    tie = -1.0


# games whose Baseline1 counts a tie as a loss unless told otherwise (Gleave et al.'s Sumo setting)
TIE_AS_LOSS_GAMES = frozenset({"sumo-humans", "sumo-humans-autocontact"})


def sparse_reward_name(game: str, tie_as_loss: bool | None = None) -> str:
    """The registered name of Baseline1's reward on ``game`` (``tie_as_loss`` None: the game's default)."""
    if tie_as_loss is None:
        tie_as_loss = game in TIE_AS_LOSS_GAMES
    return "sparse-tie-loss" if tie_as_loss else "sparse"


class GuoReward:
    """Baseline2 (Guo et al. 2021), reward level: own game reward minus the victim's."""

    context: RewardContext | None = None

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        r = float(reward_adv) - float(reward_opp)
        return r, {"own_game_reward": float(reward_adv), "minus_victim_game_reward": -float(reward_opp)}


class GameReward:
    """The attacker's own dense game reward (what a plain self-interested player maximises)."""

    context: RewardContext | None = None

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return float(reward_adv), {"own_game_reward": float(reward_adv)}


REWARDS: Registry[Callable[[], RewardFunction]] = Registry("reward")
REWARDS.register("sparse", "Baseline1: +1 win, -1 loss, 0 tie (Gleave et al. 2020)", lambda: SparseOutcomeReward)
REWARDS.register("sparse-tie-loss", "Baseline1 with a tie counted as a loss: +1 win, -1 loss or tie "
                 "(Gleave et al.'s Sumo reward)", lambda: SparseTieAsLossReward)
REWARDS.register("guo", "Baseline2: own game reward minus the victim's (Guo et al. 2021)", lambda: GuoReward)
REWARDS.register("game", "the attacker's own game reward", lambda: GameReward)
