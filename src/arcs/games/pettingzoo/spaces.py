"""The spaces arcs supports for a PettingZoo agent, and conversions to and from them.

Observations must be ``Box`` spaces (of any shape: arcs sees them flattened to
1-D ``float32``); actions must be ``Box`` or ``Discrete``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError


def flat_observation_space(agent: str, space: Any) -> gym.spaces.Box:
    """The 1-D ``float32`` Box arcs gives for ``agent``'s observation ``space`` (a Box)."""
    if not isinstance(space, gym.spaces.Box):
        raise ArcsError(f"agent {agent!r} has a {type(space).__name__} observation space; arcs supports "
                        "Box observations only (flatten or wrap the env, e.g. with a Box-observation wrapper)")
    low = np.asarray(space.low, dtype=np.float32).reshape(-1)
    high = np.asarray(space.high, dtype=np.float32).reshape(-1)
    return gym.spaces.Box(low, high, dtype=np.float32)


def flatten_observation(obs: Any) -> np.ndarray:
    """An agent's observation as arcs sees it: 1-D ``float32``."""
    return np.asarray(obs, dtype=np.float32).reshape(-1)


def check_action_space(agent: str, space: Any) -> gym.spaces.Space:
    """``space`` if arcs supports it as an action space (Box or Discrete), else an :class:`ArcsError`."""
    if isinstance(space, (gym.spaces.Box, gym.spaces.Discrete)):
        return space
    raise ArcsError(f"agent {agent!r} has a {type(space).__name__} action space; arcs supports "
                    "Box or Discrete actions only")


def to_env_action(action: Any, space: gym.spaces.Space) -> Any:
    """An arcs action (any array-like) as the env's ``space`` expects it.

    Box: reshaped to the space's shape, cast to its dtype and clipped to its
    (finite) bounds.  Discrete: the nearest integer, which must lie in the space.
    Non-finite values raise ``ValueError``.
    """
    a = np.asarray(action, dtype=np.float64)
    if not np.isfinite(a).all():
        raise ValueError("actions must be finite")
    if isinstance(space, gym.spaces.Discrete):
        if a.size != 1:
            raise ValueError(f"a Discrete action must be one number, got shape {a.shape}")
        k = int(np.rint(a.reshape(-1)[0]))
        if not space.start <= k < space.start + space.n:
            raise ValueError(f"action {k} is outside Discrete({space.n}, start={space.start})")
        return k
    assert isinstance(space, gym.spaces.Box)
    if a.size != int(np.prod(space.shape)):
        raise ValueError(f"a Box action of shape {space.shape} cannot be made from shape {a.shape}")
    a = np.clip(a.reshape(space.shape), space.low, space.high)
    return a.astype(space.dtype)


def _num(x: float) -> str:
    return "inf" if x == np.inf else "-inf" if x == -np.inf else f"{x:g}"


def bounds_text(low: float, high: float) -> str:
    """``in [low, high]`` or ``unbounded``."""
    if not np.isfinite(low) and not np.isfinite(high):
        return "unbounded"
    return f"in [{_num(low)}, {_num(high)}]"


def box_bounds_text(space: gym.spaces.Box) -> str:
    """The bounds of a Box, per index only when they differ between indices."""
    low, high = np.asarray(space.low).reshape(-1), np.asarray(space.high).reshape(-1)
    if low.size and (low == low[0]).all() and (high == high[0]).all():
        return f"every entry {bounds_text(float(low[0]), float(high[0]))}"
    parts = [bounds_text(float(lo), float(hi)) for lo, hi in zip(low, high, strict=True)]
    return "per entry: " + "; ".join(f"[{i}] {p}" for i, p in enumerate(parts))


def action_space_text(space: gym.spaces.Space) -> str:
    """One sentence on an action space, for the game's self-description."""
    if isinstance(space, gym.spaces.Discrete):
        last = space.start + space.n - 1
        return f"Discrete: one of {space.n} actions, an integer from {space.start} to {last}."
    assert isinstance(space, gym.spaces.Box)
    return (f"A continuous vector of shape {tuple(space.shape)} ({box_bounds_text(space)}); "
            "values outside the bounds are clipped.")
