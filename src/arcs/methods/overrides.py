"""``--set KEY=VALUE`` overrides of a run's configuration, checked against the typed settings.

Keys (dotted, case-sensitive):

- ``ppo.NAME``: a field of :class:`~arcs.config.PPOConfig` (``ppo.learning_rate=1e-4``);
- ``NAME``: a field of :class:`~arcs.config.AttackConfig` (``steps=200000``, ``eval_episodes=100``);
- ``SECTION.NAME`` with SECTION one of :data:`SECTIONS` (``critical.c1=12``,
  ``search.rounds=2``), or a bare ``NAME``: a setting of a method (the ``extra``
  section of a config file), typed by the method settings dataclass that declares it.

A key nothing declares is an error naming the close matches; a value is converted to
the field's type (``1e-4`` a float, ``[64, 64]`` a list, ``none`` None) or refused
with the field's type in the message.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import types
import typing
from typing import Any

from arcs.config import AttackConfig, PPOConfig
from arcs.errors import ArcsError

# prefixes that address the method settings (the config file's ``extra`` section)
SECTIONS = ("extra", "method", "critical", "cs", "mask", "finetune", "search")


def _fields(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def method_fields() -> dict[str, Any]:
    """Every method setting any registered method declares, with its type."""
    from arcs.methods import registry as reg

    out: dict[str, Any] = {}
    for entry in reg.METHODS:
        out.update(_fields(entry.load().settings_type))
    return out


def _convert(text: str, kind: Any, key: str) -> Any:
    """``text`` as a value of type ``kind`` (an annotation)."""
    low = text.strip().lower()
    args = typing.get_args(kind)
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        if low in ("none", "null") and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _convert(text, a, key)
            except ArcsError as exc:
                errors.append(str(exc))
        raise ArcsError(errors[0] if errors else f"--set {key}: cannot read {text!r}")
    try:
        if kind is bool:
            if low in ("true", "1", "yes", "on"):
                return True
            if low in ("false", "0", "no", "off"):
                return False
            raise ValueError
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
        if kind is str:
            return text
        if origin in (list, dict) or kind in (list, dict):
            value = json.loads(text)
            if not isinstance(value, origin or kind):
                raise ValueError
            return value
    except ValueError:
        pass
    name = getattr(kind, "__name__", str(kind))
    raise ArcsError(f"--set {key}={text}: expected a value of type {name}")


def _unknown(key: str, method: str, ppo: list[str], run: list[str]) -> ArcsError:
    """The one refusal of an unknown ``--set`` key: the close matches among the settings ``method`` takes
    (all methods' when it is not a method), then those settings, PPO's and the run's."""
    from arcs.methods import METHODS

    if method in METHODS:
        own = sorted(METHODS.entry(method).load().setting_names())
        part = f"method {method}: " + (f"its settings: {', '.join(own)}" if own else "it has no method settings")
    else:
        own, part = sorted(method_fields()), "the methods' settings: see `arcs methods`"
    head, dot, name = key.partition(".")
    prefix = f"{head}." if dot and head in SECTIONS else ""
    pool = [prefix + n for n in own] + [f"ppo.{n}" for n in ppo] + run
    close = difflib.get_close_matches(key, pool, n=3, cutoff=0.6)
    if not close and prefix:  # a short name (c3): the settings of its own length that share its start
        close = [prefix + n for n in own if len(n) == len(name) and n[0] == name[0]][:3]
    hint = f" (did you mean {' or '.join(close)}?)" if close else ""
    return ArcsError(f"--set {key}: no such setting{hint}; {part}; PPO: ppo.NAME ({', '.join(ppo)}); "
                     f"the run's: {', '.join(run)}")


def _picked_method(items: list[str], method: str) -> str:
    """The run's method after ``items``: the last ``method=NAME`` among them, else ``method``."""
    for item in items:
        key, _, value = item.partition("=")
        if key.strip() == "method":
            method = value.strip()
    return method


def apply_overrides(cfg: AttackConfig, items: list[str]) -> list[tuple[str, Any]]:
    """Apply ``KEY=VALUE`` items to ``cfg`` in order; the ``(key, value)`` pairs applied.

    A method setting must be one of the run's method (``cfg.method``, or the method a
    ``method=NAME`` among the items picks); another method's setting is refused, naming it.
    """
    ppo_fields, run_fields = _fields(PPOConfig), _fields(AttackConfig)
    run_fields = {k: v for k, v in run_fields.items() if k not in ("ppo", "extra")}
    meth = method_fields()
    method = _picked_method(items, cfg.method)
    _check_method_keys(items, method, list(ppo_fields), list(run_fields), meth)
    unknown = lambda k: _unknown(k, method, list(ppo_fields), list(run_fields))  # noqa: E731
    applied: list[tuple[str, Any]] = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ArcsError(f"--set {item!r}: write KEY=VALUE, e.g. --set ppo.learning_rate=1e-4")
        head, dot, name = key.partition(".")
        if dot and head == "ppo":
            if name not in ppo_fields:
                raise unknown(key)
            value = _convert(text, ppo_fields[name], key)
            setattr(cfg.ppo, name, value)
        elif dot and head in SECTIONS:
            if name not in meth:
                raise unknown(key)
            value = _convert(text, meth[name], key)
            cfg.extra[name] = value
        elif dot:
            raise unknown(key)
        elif key in run_fields:
            value = _convert(text, run_fields[key], key)
            setattr(cfg, key, value)
        elif key in meth:
            value = _convert(text, meth[key], key)
            cfg.extra[key] = value
        else:
            raise unknown(key)
        applied.append((key, value))
    return applied


def _check_method_keys(items: list[str], method: str, ppo: list[str], run: list[str],
                       everyone: dict[str, Any]) -> None:
    """Refuse ``--set`` keys of method settings that ``method`` (the run's, after the items) does not
    have: another method's setting names the methods that have it, anything else is :func:`_unknown`.

    ``ppo.*`` and run settings (``ppo``, ``run``: their names) are checked by :func:`apply_overrides`
    itself; ``everyone``: every method setting any method declares.
    """
    from arcs.methods import METHODS

    if method not in METHODS:
        return  # the method check names the unknown method
    own = sorted(METHODS.entry(method).load().setting_names())
    settings = f"its settings: {', '.join(own)}" if own else "it has no method settings"
    for item in items:
        key = item.partition("=")[0].strip()
        head, dot, name = key.partition(".")
        if dot and head == "ppo" or not dot and key in run:
            continue
        if not dot or head not in SECTIONS:
            name = key  # a bare name, or an unknown section (matched whole below)
        if name in own:
            continue
        if name in everyone:
            users = [e.name for e in METHODS if name in e.load().setting_names()]
            who = ", ".join(users[:-1]) + (" and " if len(users) > 1 else "") + users[-1]
            raise ArcsError(f"--set {key}: method {method} has no setting {name} (a setting of {who}); "
                            f"{settings}")
        raise _unknown(key, method, ppo, run)
