"""PettingZoo as an optional dependency: importing it, recognising its envs, making them parallel."""

from __future__ import annotations

from types import ModuleType
from typing import Any

from arcs.errors import ArcsError

EXTRA = "pettingzoo"


def require_pettingzoo() -> ModuleType:
    """The ``pettingzoo`` module, or an :class:`ArcsError` saying how to install it."""
    try:
        import pettingzoo
    except ImportError as exc:
        raise ArcsError(f"PettingZoo games need the optional '{EXTRA}' dependencies "
                        f"({exc.name} is missing): pip install 'arcs[{EXTRA}]'") from exc
    return pettingzoo


def is_pettingzoo_env(obj: Any) -> bool:
    """Whether ``obj`` is a PettingZoo ``ParallelEnv`` or ``AECEnv`` (instance, not class)."""
    if isinstance(obj, type):
        return False
    try:
        import pettingzoo
    except ImportError:
        if hasattr(obj, "possible_agents"):  # looks like one, but cannot be handled here
            require_pettingzoo()
        return False
    return isinstance(obj, (pettingzoo.ParallelEnv, pettingzoo.AECEnv))


def as_parallel(env: Any) -> Any:
    """``env`` as a ``ParallelEnv``.

    An ``AECEnv`` whose metadata sets ``is_parallelizable`` (all agents act once per
    cycle) goes through PettingZoo's ``aec_to_parallel``; any other ``AECEnv`` is
    taken as turn-based and goes through ``turn_based_aec_to_parallel``: each
    parallel step is one turn, and only the action of the agent whose turn it is
    has an effect.
    """
    pz = require_pettingzoo()
    from pettingzoo.utils.conversions import aec_to_parallel, turn_based_aec_to_parallel

    if isinstance(env, pz.ParallelEnv):
        return env
    if isinstance(env, pz.AECEnv):
        if getattr(env, "metadata", {}).get("is_parallelizable", False):
            return aec_to_parallel(env)
        return turn_based_aec_to_parallel(env)
    raise ArcsError(f"expected a PettingZoo ParallelEnv or AECEnv, got a {type(env).__name__}")
