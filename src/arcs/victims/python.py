"""``py:package.module:attr``: any Python callable from observation to action as a victim.

``attr`` (a dotted path inside the module, e.g. ``Policy`` or ``policies.greedy``) is:

* a function ``obs -> action``: stateless; ``act`` and ``query`` both call it;
* a class: instantiated with no arguments, then used as the object below;
* an object that is callable (or has an ``act(obs)`` method).  An object with a
  ``reset()`` method is *stateful*: ``reset`` is called at every episode start
  (with ``seed=`` when its signature takes one).  ``query`` must not change the
  victim, so for a stateful object it runs on a ``copy.deepcopy`` of the object,
  made afresh for every call — unless the object defines its own
  ``query(obs)``, which arcs then trusts to be side-effect free.  An object
  without ``reset`` is taken to be stateless and called directly.

The module may also be a file: ``py:path/to/policy.py:attr``.  The observation
passed in is the game's victim observation (a float32 numpy vector); the action
returned (numpy array, list, number or CPU torch tensor) is converted to the game's
victim action space — its dtype and shape, clipped to a Box's bounds.  A victim that
declares ``observation_space`` / ``action_space`` attributes (gymnasium spaces) is
checked against the game's; every victim is also called once, on a deep copy, with
a zero observation when loaded, so that a wrong action shape is refused up front.
arcs's ``stochastic`` flag does not apply: the callable decides how it acts.
"""

from __future__ import annotations

import copy
import hashlib
import importlib
import importlib.util
import inspect
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.errors import ArcsError, VictimError
from arcs.victims.files import check_spaces, conform_action

USAGE = "py:package.module:attr (e.g. py:mypkg.policies:act) or py:path/to/file.py:attr"


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _import(module: str, spec: str) -> ModuleType:
    if module.endswith(".py") or "/" in module or "\\" in module:
        path = Path(module).expanduser()
        if not path.is_file():
            raise ArcsError(f"victim {spec}: no Python file {path}")
        name = "arcs_py_victim_" + hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:12]
        if name in sys.modules:
            return sys.modules[name]
        loader_spec = importlib.util.spec_from_file_location(name, path)
        if loader_spec is None or loader_spec.loader is None:
            raise ArcsError(f"victim {spec}: cannot import {path} as Python")
        mod = importlib.util.module_from_spec(loader_spec)
        sys.modules[name] = mod  # pickling, dataclasses and deepcopy look classes up here
        try:
            loader_spec.loader.exec_module(mod)
        except Exception as exc:
            del sys.modules[name]
            raise ArcsError(f"victim {spec}: importing {path} failed with {_one_line(exc)}") from exc
        return mod
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and (module == exc.name or module.startswith(exc.name + ".")):
            raise ArcsError(f"victim {spec}: no module named {exc.name!r}; install it, add its folder to "
                            "PYTHONPATH, or name the file: py:path/to/file.py:attr") from exc
        raise ArcsError(f"victim {spec}: importing {module} failed, it needs the missing module "
                        f"{exc.name!r} (pip install it)") from exc
    except Exception as exc:
        raise ArcsError(f"victim {spec}: importing {module} failed with {_one_line(exc)}") from exc


def _resolve(mod: ModuleType, attr: str, spec: str) -> Any:
    obj: Any = mod
    for i, part in enumerate(attr.split(".")):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            where = mod.__name__ if i == 0 else f"{mod.__name__}:{'.'.join(attr.split('.')[:i])}"
            public = sorted(n for n in dir(obj) if not n.startswith("_"))
            hint = f"; it has: {', '.join(public[:12])}{', ...' if len(public) > 12 else ''}" if public else ""
            raise ArcsError(f"victim {spec}: {where} has no attribute {part!r}{hint}") from None
    return obj


def _takes_seed(fn: Any) -> bool:
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False
    return "seed" in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


class PythonVictim:
    """A victim around a Python callable or object (see the module docstring)."""

    def __init__(self, obj: Any, name: str, action_space: gym.spaces.Space) -> None:
        self.obj = obj
        self.name = name
        self.action_space = action_space
        self.stateful = callable(getattr(obj, "reset", None)) and not inspect.isfunction(obj)
        self.own_query = self.stateful and callable(getattr(obj, "query", None))
        self._reset_takes_seed = self.stateful and _takes_seed(obj.reset)

    @staticmethod
    def _call(obj: Any, obs: np.ndarray) -> Any:
        try:
            return obj(obs) if callable(obj) else obj.act(obs)
        except Exception as exc:  # noqa: BLE001 - the user's code: say it was the victim, and what it said
            raise VictimError(f"the victim {getattr(obj, '__name__', type(obj).__name__)} raised "
                              f"{type(exc).__name__}: {str(exc)[:300]} (at an observation of shape "
                              f"{np.shape(obs)})") from exc

    def reset(self, seed: int | None = None) -> None:
        if self.stateful:
            if self._reset_takes_seed:
                self.obj.reset(seed=seed)
            else:
                self.obj.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        return conform_action(self._call(self.obj, obs), self.action_space, self.name)

    def query(self, obs: np.ndarray) -> np.ndarray:
        if self.own_query:
            action = self.obj.query(obs)
        elif self.stateful:
            action = self._call(copy.deepcopy(self.obj), obs)  # the victim itself stays as it was
        else:
            action = self._call(self.obj, obs)
        return conform_action(action, self.action_space, self.name)


def load_python_victim(arg: str, game: Any, stochastic: bool = False, seed: int | None = None) -> PythonVictim:
    """``py:MODULE:ATTR`` for ``game``: import, instantiate a class, check spaces, probe once."""
    spec = f"py:{arg}"
    module, sep, attr = arg.rpartition(":")
    if not sep or not module or not attr:
        raise ArcsError(f"victim {spec!r} names no attribute; write {USAGE}")
    obj = _resolve(_import(module, spec), attr, spec)
    if inspect.isclass(obj):
        try:
            obj = obj()
        except Exception as exc:
            raise ArcsError(f"victim {spec}: {attr}() (a class, instantiated with no arguments) raised "
                            f"{_one_line(exc)}") from exc
    if not callable(obj) and not callable(getattr(obj, "act", None)):
        raise ArcsError(f"victim {spec}: {attr} is a {type(obj).__name__}, not a callable obs -> action "
                        "(a function, a class, or an object with __call__ or act)")
    victim = PythonVictim(obj, spec, game.victim_action_space)
    spaces = [getattr(obj, k, None) for k in ("observation_space", "action_space")]
    obs_space, act_space = (s if isinstance(s, gym.spaces.Space) else None for s in spaces)
    check_spaces(spec, game, obs_space, act_space)
    if victim.stateful and not victim.own_query:
        try:
            probe = copy.deepcopy(obj)
        except Exception as exc:
            raise ArcsError(f"victim {spec} has reset(), so query() runs on a deep copy of it, but it cannot "
                            f"be deep-copied ({_one_line(exc)}): make it copyable or give it a query(obs) "
                            "method without side effects") from exc
    else:
        probe = obj
    zero = np.zeros(game.victim_observation_space.shape, dtype=game.victim_observation_space.dtype)
    try:
        if probe is not obj:
            PythonVictim(probe, spec, game.victim_action_space).reset(seed)
        PythonVictim(probe, spec, game.victim_action_space).query(zero)
    except VictimError as exc:  # the victim's own code raised: say so in the probe's words
        cause = exc.__cause__ if exc.__cause__ is not None else exc
        raise ArcsError(f"victim {spec} fails on a zero observation of game {game.name}'s victim space "
                        f"{game.victim_observation_space}: {_one_line(cause)}") from exc
    except ArcsError:
        raise
    except Exception as exc:
        raise ArcsError(f"victim {spec} fails on a zero observation of game {game.name}'s victim space "
                        f"{game.victim_observation_space}: {_one_line(exc)}") from exc
    return victim
