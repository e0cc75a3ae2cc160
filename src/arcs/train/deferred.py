"""Rewards that arrive at the end of a rollout: the normaliser and the callback that put them in place.

A vector env whose rewards are computed elsewhere (generated code in the sandbox
worker, :class:`~arcs.rewards.sandbox.vec.BatchedRewardVecEnv` with ``defer``)
returns reward 0.0 at each step and hands the rollout's real rewards over in
``resolve()``.  :class:`RewardNormalize` is ``VecNormalize`` that leaves the reward
statistics alone while rewards are deferred and replays them when the rewards arrive
(:func:`normalise_steps`, which also serves every rollout's replay: a rollout's reward
statistics in a few numpy calls, the bits of stepping them one by one);
:class:`DeferredRewards` (first of the training callbacks) adds the normalised rewards to
the rollout buffer, writes the episode records into the
infos the other callbacks read, and recomputes returns and advantages.  The result
is the training an immediate reward gives, to the bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from arcs.errors import ArcsError

if TYPE_CHECKING:
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm


class RewardNormalize(VecNormalize):
    """``VecNormalize`` that can take a rollout's rewards late (see the module docstring)."""

    deferring = False

    @classmethod
    def adopt(cls, vecnorm: VecNormalize) -> RewardNormalize:
        """The same normaliser (same statistics, same wrapped env) as a :class:`RewardNormalize`."""
        if isinstance(vecnorm, cls):
            return vecnorm
        new = cls.__new__(cls)
        new.__dict__.update(vecnorm.__dict__)
        return new

    def begin(self) -> None:
        """Rewards of the coming steps are deferred: keep the running returns as they are now."""
        self.deferring = True
        self._returns_at_start = self.returns.copy()

    def _update_reward(self, reward: np.ndarray) -> None:
        if not self.deferring:
            super()._update_reward(reward)

    def normalize_reward(self, reward: np.ndarray) -> np.ndarray:
        return reward.astype(np.float32) if self.deferring else super().normalize_reward(reward)

    def late(self, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
        """The normalised rewards ``[T, n]`` of the deferred steps, updating the statistics exactly as
        ``step_wait`` would have at each step; deferring ends."""
        self.deferring = False
        self.returns = self._returns_at_start
        return normalise_steps(self, rewards, dones)

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        state.pop("_returns_at_start", None)
        state["deferring"] = False
        return state


def normalise_steps(vecnorm: VecNormalize, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
    """The normalised rewards ``[T, n]`` (float32) of ``T`` steps of ``vecnorm``'s envs, with its
    statistics and running returns left as ``T`` calls of ``step_wait`` leave them, to the bit.

    Only the returns' recurrence runs step by step; the batch moments of every step are two numpy
    calls over ``[T, n]`` (each row reduced as ``RunningMeanStd.update`` reduces one step), the
    running moments are merged in order, and the rewards are scaled in one call.  While a
    :class:`RewardNormalize` defers, the rewards pass unscaled and the statistics stay as they are."""
    rewards = np.asarray(rewards)
    T, n = rewards.shape
    deferred = bool(getattr(vecnorm, "deferring", False))
    update = vecnorm.training and not deferred
    returns = vecnorm.returns
    seen = np.empty((T, n)) if update else None
    for t in range(T):
        if seen is not None:
            returns = returns * vecnorm.gamma + rewards[t]
            seen[t] = returns
        returns[dones[t]] = 0
    vecnorm.returns = returns
    rms = vecnorm.ret_rms
    variances = np.full(T, rms.var, dtype=np.float64)  # the statistics each step is scaled with
    if seen is not None:
        batch_means, batch_vars = np.mean(seen, axis=1), np.var(seen, axis=1)
        for t in range(T):
            rms.update_from_moments(batch_means[t], batch_vars[t], n)
            variances[t] = rms.var
    if deferred or not vecnorm.norm_reward:
        return rewards.astype(np.float32)
    scale = np.sqrt(variances + vecnorm.epsilon)[:, None]
    return np.clip(rewards / scale, -vecnorm.clip_reward, vecnorm.clip_reward).astype(np.float32)


def deferring(venv: VecEnv) -> bool:
    """Whether ``venv`` (the raw vector env, under the normaliser) defers its rewards."""
    return bool(getattr(venv, "deferring", False))


class DeferredRewards(BaseCallback):
    """Puts a deferring vector env's rewards into the rollout buffer at each rollout's end.

    It must come first in the callback list: the outcome monitor, the critical-state
    callback and the checkpointer read the rewards, the episode records and the
    normaliser after it.
    """

    def __init__(self, raw: VecEnv, vecnorm: RewardNormalize) -> None:
        super().__init__()
        self.raw, self.vecnorm = raw, vecnorm

    def _on_rollout_start(self) -> None:
        self.vecnorm.begin()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        rewards, dones, _ = self.raw.resolve()  # type: ignore[attr-defined]
        buf = cast("OnPolicyAlgorithm", self.model).rollout_buffer  # deferred rewards: on-policy only
        if rewards.shape != buf.rewards.shape:
            raise ArcsError(f"deferred rewards of shape {rewards.shape} for a rollout of {buf.rewards.shape}")
        # the buffer holds 0.0 where a reward is due, plus SB3's bootstrap of truncated episodes
        buf.rewards += self.vecnorm.late(rewards, dones)
        buf.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])

    def _on_training_end(self) -> None:
        self.vecnorm.deferring = False
