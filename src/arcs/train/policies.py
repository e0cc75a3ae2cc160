"""Trained attackers as callables: batched (evaluation) and fast single-observation ones (inside other envs)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games.base import zero_action

SingleAttacker = Callable[[np.ndarray], np.ndarray]


def sb3_policy(model: Any, vecnorm: Any | None, deterministic: bool = True) -> Callable[[np.ndarray], np.ndarray]:
    """A trained stable-baselines3 attacker on one observation or a batch (normalised as in training)."""

    def act(obs: np.ndarray) -> np.ndarray:
        x = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
        actions, _ = model.predict(x, deterministic=deterministic)
        return actions

    return act


def attacker_function(model: Any | None, vecnorm: Any | None, space: gym.spaces.Space,
                      deterministic: bool = True, seed: int = 0) -> SingleAttacker:
    """obs -> action for a saved attacker; ``model=None`` gives the zero attacker.

    Box-action MLP attackers are exported to numpy (tens of microseconds a
    call); others fall back to ``model.predict``.
    """
    if model is None:
        zero = zero_action(space)
        return lambda obs: zero
    if isinstance(space, gym.spaces.Box):
        from arcs.victims.mlp import export_sb3_policy

        policy = export_sb3_policy(model, vecnorm, {})
        rng = None if deterministic else np.random.default_rng(seed)
        return lambda obs: policy.action(obs, rng)
    return sb3_policy(model, vecnorm, deterministic)
