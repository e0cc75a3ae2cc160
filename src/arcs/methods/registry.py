"""The attack methods by name (``arcs attack --method NAME``), each with its typed settings."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from arcs.config import AttackConfig
from arcs.methods.settings import MethodSettings
from arcs.registry import Registry
from arcs.runs.folder import RunFolder

MethodFn = Callable[[AttackConfig, RunFolder, bool, Any], dict[str, Any]]


@dataclass(frozen=True)
class Method:
    """An attack method: its settings type and a function that trains (or resumes) into a run folder.

    ``run(cfg, folder, resume, settings)`` returns the run's summary; ``settings``
    is ``settings_type`` loaded from ``cfg.extra`` and resolved against ``cfg``.
    """

    name: str
    fn: MethodFn
    settings_type: type[MethodSettings] = MethodSettings

    def settings(self, cfg: AttackConfig) -> Any:
        """This method's settings from ``cfg.extra`` (strict: unknown keys are errors)."""
        others = frozenset(k for e in METHODS for k in e.load().setting_names()) - self.setting_names()
        return self.settings_type.load(dict(cfg.extra), self.name, others).resolve(cfg)

    def setting_names(self) -> frozenset[str]:
        return frozenset(f.name for f in dataclasses.fields(self.settings_type))

    def run(self, cfg: AttackConfig, folder: RunFolder, resume: bool) -> dict[str, Any]:
        return self.fn(cfg, folder, resume, self.settings(cfg))


METHODS: Registry[Method] = Registry("method")


def register_method(name: str, summary: str, fn: MethodFn,
                    settings: type[MethodSettings] = MethodSettings) -> None:
    """Add a method: ``fn(cfg, folder, resume, settings)`` and the dataclass of its settings."""
    METHODS.register(name, summary, lambda: Method(name, fn, settings))
