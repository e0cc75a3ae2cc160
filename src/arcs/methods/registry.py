"""The attack methods by name (``arcs attack --method NAME``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from arcs.config import AttackConfig
from arcs.registry import Registry
from arcs.runs.folder import RunFolder

MethodFn = Callable[[AttackConfig, RunFolder, bool], dict[str, Any]]


@dataclass(frozen=True)
class Method:
    """An attack method: a function that trains (or resumes) into a run folder and returns its summary."""

    name: str
    run: MethodFn


METHODS: Registry[Method] = Registry("method")


def register_method(name: str, summary: str, fn: MethodFn) -> None:
    METHODS.register(name, summary, lambda: Method(name, fn))
