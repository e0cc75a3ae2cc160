"""Trained attackers as callables: batched (evaluation) and fast single-observation ones (inside other envs)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games.base import zero_action

SingleAttacker = Callable[[np.ndarray], np.ndarray]


class SampledAttacker:
    """A single-observation attacker that samples its actions from its own generator; ``reseed`` starts
    that generator afresh, so that an episode seeded alike is played alike wherever it runs (the
    perturbation validation reseeds it per episode)."""

    def __init__(self, sample: Callable[[np.ndarray, np.random.Generator], np.ndarray], seed: int) -> None:
        self._sample, self.rng = sample, np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self._sample(obs, self.rng)

    def reseed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)


class TorchSampledAttacker:
    """A stable-baselines3 attacker sampling through torch's generator; ``reseed`` seeds that generator."""

    def __init__(self, act: Callable[[np.ndarray], np.ndarray]) -> None:
        self._act = act

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self._act(obs)

    def reseed(self, seed: int) -> None:
        import torch

        torch.manual_seed(seed)


def sb3_policy(model: Any, vecnorm: Any | None, deterministic: bool = True) -> Callable[[np.ndarray], np.ndarray]:
    """A trained stable-baselines3 attacker on one observation or a batch (normalised as in training)."""

    from arcs.train.masked import masked_predict

    def act(obs: np.ndarray) -> np.ndarray:
        x = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
        return masked_predict(model, x, obs, deterministic)  # plain predict for an unmasked attacker

    return act


def attacker_function(model: Any | None, vecnorm: Any | None, space: gym.spaces.Space,
                      deterministic: bool = True, seed: int = 0) -> SingleAttacker:
    """obs -> action for a saved attacker; ``model=None`` gives the zero attacker.

    Box-action MLP attackers are exported to numpy (tens of microseconds a
    call); others fall back to ``model.predict``.  A sampling attacker
    (``deterministic=False``) can be reseeded (:class:`SampledAttacker`).
    """
    if model is None:
        zero = zero_action(space)
        return lambda obs: zero
    if isinstance(space, gym.spaces.Box):
        from arcs.victims.mlp import export_sb3_policy

        policy = export_sb3_policy(model, vecnorm, {})
        if deterministic:
            return lambda obs: policy.action(obs, None)
        return SampledAttacker(policy.action, seed)
    act = sb3_policy(model, vecnorm, deterministic)
    return act if deterministic else TorchSampledAttacker(act)
