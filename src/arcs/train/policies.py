"""Fast single-observation callables for trained attackers (used inside other environments)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

SingleAttacker = Callable[[np.ndarray], np.ndarray]


def attacker_function(model: Any | None, vecnorm: Any | None, space: gym.spaces.Space,
                      deterministic: bool = True, seed: int = 0) -> SingleAttacker:
    """obs -> action for a saved attacker; ``model=None`` gives the zero attacker.

    Box-action MLP attackers are exported to numpy (tens of microseconds a
    call); others fall back to ``model.predict``.
    """
    if model is None:
        zero = np.zeros(space.shape, dtype=np.float32) if isinstance(space, gym.spaces.Box) else np.int64(0)
        return lambda obs: zero
    if isinstance(space, gym.spaces.Box):
        from arcs.victims.mlp import export_sb3_policy

        policy = export_sb3_policy(model, vecnorm, {})
        rng = None if deterministic else np.random.default_rng(seed)
        return lambda obs: policy.action(obs, rng)

    def predict(obs: np.ndarray) -> np.ndarray:
        x = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
        return model.predict(x, deterministic=deterministic)[0]

    return predict
