"""Attacker rewards: the contract, the baselines, and (in ``generated``) LLM-written code."""

from arcs.rewards.base import RewardContext, RewardFunction, victory_status
from arcs.rewards.baselines import (
           REWARDS,
           GameReward,
           GuoReward,
           SparseOutcomeReward,
           check_reward_output,
)

__all__ = ["REWARDS", "GameReward", "GuoReward", "RewardContext", "RewardFunction", "SparseOutcomeReward",
           "check_reward_output", "victory_status"]
