"""Where the shipped victim files live, and the checks that a victim fits a game's spaces."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import Game


def builtin_dir() -> Path:
    """Where the shipped built-in victim files live."""
    return Path(str(resources.files("arcs.victims") / "data"))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob("*.npz"))


def check_obs_dim(dim: int, game: Game, name: str, action_space: gym.spaces.Space | None = None) -> None:
    """Refuse a victim made for ``dim``-dimensional observations (and ``action_space``, when given)
    that do not fit the game's victim spaces; the message names both spaces (see :func:`check_spaces`)."""
    check_spaces(name, game, gym.spaces.Box(-np.inf, np.inf, (int(dim),), np.float32), action_space)


def _same_space(victim: gym.spaces.Space, game: gym.spaces.Space) -> bool:
    """Whether a victim made for ``victim`` can play in ``game`` (Box: same shape; discrete: same size)."""
    if isinstance(victim, gym.spaces.Box) and isinstance(game, gym.spaces.Box):
        return victim.shape == game.shape  # bounds may differ: actions are clipped to the game's
    if isinstance(victim, gym.spaces.Discrete) and isinstance(game, gym.spaces.Discrete):
        return int(victim.n) == int(game.n) and int(victim.start) == int(game.start)
    if isinstance(victim, gym.spaces.MultiDiscrete) and isinstance(game, gym.spaces.MultiDiscrete):
        return np.array_equal(victim.nvec, game.nvec)
    if isinstance(victim, gym.spaces.MultiBinary) and isinstance(game, gym.spaces.MultiBinary):
        return victim.shape == game.shape
    return False


def check_spaces(name: str, game: Game, observation_space: gym.spaces.Space | None = None,
                 action_space: gym.spaces.Space | None = None, hint: str = "") -> None:
    """Refuse a victim whose observation or action space does not fit the game's victim spaces.

    The message names both spaces of every mismatch; ``hint`` (e.g. "the zoo config stacks 4
    frames") is appended to it.  ``None`` skips a check (a victim that does not declare that space).
    """
    problems = []
    gobs, gact = game.victim_observation_space, game.victim_action_space
    if observation_space is not None and not _same_space(observation_space, gobs):
        problems.append(f"expects observations {observation_space}{_dims(observation_space)} but game "
                        f"{game.name} gives its victim {gobs}{_dims(gobs)}")
    if action_space is not None and not _same_space(action_space, gact):
        problems.append(f"acts in {action_space} but game {game.name} takes victim actions in {gact}")
    if problems:
        raise ArcsError(f"victim {name} " + "; it ".join(problems) + (f" ({hint})" if hint else "")
                        + f": pick a victim made for {game.name}")


def _dims(space: gym.spaces.Space) -> str:
    shape = space.shape
    return f" ({shape[0]}-dimensional)" if isinstance(space, gym.spaces.Box) and shape and len(shape) == 1 else ""


def conform_action(action, space: gym.spaces.Space, name: str) -> np.ndarray:
    """``action`` as the game's victim action space wants it: its dtype and shape, clipped to a Box.

    A leading batch axis of one is dropped (``(1, 2)`` for a ``(2,)`` Box, ``[3]`` for a Discrete);
    any other shape, or a discrete action out of range, raises :class:`ArcsError` naming both.
    """
    if hasattr(action, "detach"):  # a torch tensor
        action = action.detach().cpu().numpy()
    a = np.asarray(action)
    if isinstance(space, gym.spaces.Box):
        want = space.shape
        if a.shape != want:
            if a.shape == (1, *want) or (a.ndim == 0 and want == (1,)):
                a = a.reshape(want)
            else:
                raise ArcsError(f"victim {name} returned an action of shape {a.shape}, but the game's victim "
                                f"actions have shape {want} ({space})")
        return np.clip(a.astype(space.dtype, copy=False), space.low, space.high).astype(space.dtype, copy=False)
    if isinstance(space, gym.spaces.Discrete):
        if a.size != 1:
            raise ArcsError(f"victim {name} returned an action of shape {a.shape}, but the game's victim "
                            f"actions are single integers, shape () ({space})")
        v = a.reshape(()).item()
        if not float(v).is_integer() or not int(space.start) <= int(v) < int(space.start + space.n):
            raise ArcsError(f"victim {name} returned action {v!r}, outside the game's victim action space {space}")
        return np.asarray(int(v), dtype=space.dtype)
    if isinstance(space, gym.spaces.MultiDiscrete | gym.spaces.MultiBinary):
        if a.shape != space.shape:
            raise ArcsError(f"victim {name} returned an action of shape {a.shape}, but the game's victim "
                            f"actions have shape {space.shape} ({space})")
        high = space.nvec - 1 if isinstance(space, gym.spaces.MultiDiscrete) else 1
        return np.clip(np.rint(a), 0, high).astype(space.dtype)
    return a
