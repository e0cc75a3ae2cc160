"""Attacker rewards: the contract, the baselines, and (in ``sandbox``) the safety path of LLM-written code."""

from arcs.rewards.base import RewardContext, RewardFunction, victory_status
from arcs.rewards.baselines import (
           REWARDS,
           GameReward,
           GuoReward,
           SparseOutcomeReward,
)

__all__ = ["REWARDS", "GameReward", "GuoReward", "RewardContext", "RewardFunction", "SparseOutcomeReward",
           "victory_status"]
