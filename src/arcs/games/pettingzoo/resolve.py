"""Games that are not registered by name: ``package.module:factory`` paths and entry points.

``make_game`` asks here for a name the registry does not know.  A name with a
colon is imported from PYTHONPATH; any other name is looked up among the
installed packages' entry points of group ``arcs.games`` (name = game name,
value = a factory path), read only then so startup stays fast.

The factory is called with the keyword arguments that are not the adapter's
(:data:`ADAPTER_KWARGS`), plus those of the adapter's that the factory's own
signature names (a factory taking ``max_steps``, or ``**kwargs``, gets that
one).  What it returns decides the rest: an object that follows arcs'
:class:`~arcs.games.base.Game` protocol is used as it is (a factory can return
a ready :class:`PettingZooGame` to fix the victim agent and description); a
PettingZoo ``ParallelEnv`` or ``AECEnv`` is wrapped in :class:`PettingZooGame`
with the adapter's keyword arguments.
"""

from __future__ import annotations

import inspect
from importlib import metadata
from typing import Any

from arcs.errors import ArcsError
from arcs.games.base import Game
from arcs.games.pettingzoo.compat import is_pettingzoo_env
from arcs.games.pettingzoo.imports import import_object

ENTRY_POINT_GROUP = "arcs.games"
ADAPTER_KWARGS = ("victim_agent", "outcome", "description", "obs_fields", "max_steps", "features")
SHARED_KWARGS = ("max_steps",)  # also a common factory argument: a factory taking **kwargs gets it


def installed_games() -> dict[str, str]:
    """Game names registered by installed packages (entry points ``arcs.games``): name -> factory path."""
    return {ep.name: ep.value for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def find_external_game(name: str, **kwargs: Any) -> Game | None:
    """The game ``name`` as a factory path or an installed entry point; None when it is neither."""
    if ":" in name:
        return build_game(import_object(name, "game factory"), name, **kwargs)
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            try:
                factory = ep.load()
            except (ImportError, AttributeError) as exc:
                raise ArcsError(f"game {name!r} (entry point {ep.value!r}"
                                f"{' of ' + ep.dist.name if ep.dist else ''}) cannot be loaded: {exc}") from exc
            return build_game(factory, name, **kwargs)
    return None


def _adapter_kwargs(factory: Any, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Take the adapter's arguments out of ``kwargs``: those of :data:`ADAPTER_KWARGS` that the
    factory does not name itself (nor, for :data:`SHARED_KWARGS`, accept through ``**kwargs``)."""
    try:
        params = list(inspect.signature(factory).parameters.values())
    except ValueError:
        params = []
    named = {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    var_kw = any(p.kind is p.VAR_KEYWORD for p in params)
    return {k: kwargs.pop(k) for k in ADAPTER_KWARGS
            if k in kwargs and k not in named and not (var_kw and k in SHARED_KWARGS)}


def _check_factory_kwargs(factory: Any, label: str, kwargs: dict[str, Any]) -> None:
    """An :class:`ArcsError` unless ``factory(**kwargs)`` matches the factory's signature."""
    try:
        inspect.signature(factory).bind(**kwargs)
    except ValueError:  # no signature to check (a builtin): let the call decide
        return
    except TypeError as exc:
        given = f" with {', '.join(sorted(kwargs))}" if kwargs else " without arguments"
        raise ArcsError(f"{label} cannot be called{given} ({exc}); the PettingZoo adapter's own "
                        f"arguments are {', '.join(ADAPTER_KWARGS)}") from None


def build_game(factory: Any, label: str, **kwargs: Any) -> Game:
    """The game made by ``factory`` (see the module docstring); ``label`` names it in messages."""
    if not callable(factory) or is_pettingzoo_env(factory):
        raise ArcsError(f"{label} is a {type(factory).__name__}, not a factory: point at a function or "
                        "class that returns a PettingZoo env or an arcs Game")
    adapter_kwargs = _adapter_kwargs(factory, kwargs)
    _check_factory_kwargs(factory, label, kwargs)
    try:
        obj = factory(**kwargs)
    except TypeError as exc:  # a **kwargs factory that passes a shared argument on to code that refuses it
        refused = [k for k in SHARED_KWARGS if k in kwargs and f"'{k}'" in str(exc)]
        if not refused:
            raise
        adapter_kwargs.update({k: kwargs.pop(k) for k in refused})
        obj = factory(**kwargs)
    if isinstance(obj, Game):
        if adapter_kwargs:
            raise ArcsError(f"{label} gives an arcs Game, which takes no {', '.join(adapter_kwargs)}: "
                            "those are for PettingZoo envs")
        return obj
    if is_pettingzoo_env(obj):
        from arcs.games.pettingzoo.adapter import PettingZooGame

        return PettingZooGame(obj, name=label, **adapter_kwargs)
    raise ArcsError(f"{label} returned a {type(obj).__name__}; it must return a PettingZoo ParallelEnv or "
                    "AECEnv, or an object following arcs' Game protocol (arcs.games.base.Game)")
