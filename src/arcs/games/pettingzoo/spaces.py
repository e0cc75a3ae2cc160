"""The spaces arcs supports for a PettingZoo agent, and conversions to and from them.

Observations are ``Box`` spaces (of any shape: arcs sees them flattened to 1-D
``float32``) or ``Dict`` spaces of such fields (and of anything gymnasium can
flatten).  A Dict with ``observation`` and ``action_mask`` entries (every
PettingZoo classic game) becomes the observation's entries, then any other
fields, then the mask, last, as :mod:`arcs.games.masks` says; any other Dict is
flattened field by field in its own order, the field names kept for the game's
self-description.  Actions must be ``Box`` or ``Discrete``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError

MASK_KEY, OBS_KEY = "action_mask", "observation"


@dataclass(frozen=True)
class ObsLayout:
    """How one agent's observation becomes arcs' flat vector: the Dict fields in the order they are laid
    out, with their spaces (none for a Box observation), and how many trailing entries are the mask."""

    keys: tuple[str, ...] = ()
    spaces: tuple[gym.spaces.Space, ...] = ()
    mask: int = 0

    def widths(self) -> tuple[int, ...]:
        """The flat width of each field."""
        return tuple(int(gym.spaces.flatdim(s)) for s in self.spaces)

    def fields(self) -> list[tuple[str, int, str]]:
        """The fields as ``(name, width, meaning)`` for the game's self-description."""
        out: list[tuple[str, int, str]] = []
        for key, width in zip(self.keys, self.widths(), strict=True):
            meaning = (f"the legal moves: 1 where action i is legal now, 0 where not (all 0: not this "
                       f"player's turn, its action is ignored); entries {sum(w for _, w, _ in out)}.."
                       f"{sum(w for _, w, _ in out) + width - 1}") if key == MASK_KEY and self.mask else ""
            out.append((key, width, meaning))
        return out


def _box(agent: str, key: str, space: Any) -> gym.spaces.Box:
    try:
        flat = gym.spaces.flatten_space(space)
    except NotImplementedError:
        flat = None
    if not isinstance(flat, gym.spaces.Box):
        where = f"observation field {key!r}" if key else "observation space"
        raise ArcsError(f"agent {agent!r} has a {type(space).__name__} {where}, which arcs cannot flatten; "
                        "arcs supports Box observations and Dicts of flattenable fields (wrap the env to give one)")
    return flat


def observation_layout(agent: str, space: Any, action_space: Any = None) -> tuple[gym.spaces.Box, ObsLayout]:
    """The 1-D ``float32`` Box arcs gives for ``agent``'s observation ``space`` and the layout that
    flattens its observations into it (see the module docstring); a mask must have one entry per
    Discrete action of ``action_space``."""
    if isinstance(space, gym.spaces.Box):
        low = np.asarray(space.low, dtype=np.float32).reshape(-1)
        high = np.asarray(space.high, dtype=np.float32).reshape(-1)
        return gym.spaces.Box(low, high, dtype=np.float32), ObsLayout()
    if not isinstance(space, gym.spaces.Dict):
        _box(agent, "", space)  # says which spaces it cannot flatten
        raise ArcsError(f"agent {agent!r} has a {type(space).__name__} observation space; arcs supports "
                        "Box observations and Dicts of fields (wrap the env to give one)")
    keys = list(space.spaces)
    mask = 0
    if MASK_KEY in keys and OBS_KEY in keys:
        keys = [OBS_KEY, *(k for k in keys if k not in (OBS_KEY, MASK_KEY)), MASK_KEY]
        mask = int(gym.spaces.flatdim(space[MASK_KEY]))
        if not isinstance(action_space, gym.spaces.Discrete) or action_space.n != mask:
            raise ArcsError(f"agent {agent!r} has an action_mask of {mask} entries but a {action_space} action "
                            "space; arcs masks Discrete actions, one mask entry per action")
    boxes = [_box(agent, k, space[k]) for k in keys]
    low = np.concatenate([np.asarray(b.low, np.float32).reshape(-1) for b in boxes])
    high = np.concatenate([np.asarray(b.high, np.float32).reshape(-1) for b in boxes])
    layout = ObsLayout(tuple(keys), tuple(space[k] for k in keys), mask)
    return gym.spaces.Box(low, high, dtype=np.float32), layout


def flatten_observation(obs: Any, layout: ObsLayout | None = None) -> np.ndarray:
    """An agent's observation as arcs sees it: 1-D ``float32`` (a Dict's fields laid out by ``layout``)."""
    if layout is None or not layout.keys:
        return np.asarray(obs, dtype=np.float32).reshape(-1)
    return np.concatenate([np.asarray(gym.spaces.flatten(sub, obs[k]), dtype=np.float32).reshape(-1)
                           for k, sub in zip(layout.keys, layout.spaces, strict=True)])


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
