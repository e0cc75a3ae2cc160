"""Typed method settings: what each method reads from the config's ``extra`` section.

Each method registers one settings dataclass (see :mod:`arcs.methods.registry`);
``extra`` is loaded into it strictly, so a misspelt key is an error that names
the close matches instead of a setting silently dropped.  Budgets left at
``None`` are derived from the run's ``steps`` by :meth:`resolve`.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from typing import Any, Self, TypeVar

from arcs.config import AttackConfig
from arcs.errors import ArcsError

S = TypeVar("S", bound="MethodSettings")


@dataclass
class MethodSettings:
    """Base of every method's settings (the plain baselines have none)."""

    @classmethod
    def load(cls: type[S], extra: dict[str, Any], method: str, others: frozenset[str] = frozenset()) -> S:
        """Settings from a config's ``extra`` mapping; unknown keys raise with close matches.

        Keys in ``others`` (settings of other methods) are skipped, so one config
        file can drive a grid of methods; a key no method knows is an error.
        """
        known = [f.name for f in dataclasses.fields(cls)]
        extra = {k: v for k, v in extra.items() if k in known or k not in others}
        unknown = sorted(set(extra) - set(known))
        if unknown:
            hints = []
            for key in unknown:
                close = difflib.get_close_matches(key, known + sorted(others), n=2)
                hints.append(f"{key!r}" + (f" (did you mean {' or '.join(close)}?)" if close else ""))
            allowed = ", ".join(known) if known else "none"
            raise ArcsError(f"unknown setting{'s' if len(unknown) > 1 else ''} for method {method}: "
                            f"{', '.join(hints)}. Its settings: {allowed}")
        try:
            return cls(**extra)
        except TypeError as exc:
            raise ArcsError(f"bad settings for method {method}: {exc}") from None

    def resolve(self: S, cfg: AttackConfig) -> S:
        """A copy with budgets that default to fractions of ``cfg.steps`` filled in."""
        return dataclasses.replace(self)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class SearchSettings(MethodSettings):
    """Reward iteration optimisation (module 1), as ``ar`` and ``arcs`` run it."""

    llm: str = "offline"  # offline | openai:MODEL | replay:RUN_DIR
    rounds: int = 4  # N_reward
    candidates: int = 4  # N_cand
    search_steps: int | None = None  # training steps of each candidate (default: steps // 4)
    workers: int = 2  # candidates trained at once
    executor: str = "local"  # local | ray
    ray_address: str | None = None
    llm_settings: dict[str, Any] = field(default_factory=dict)  # fields of arcs.llm.registry.LLMSettings
    # the final training (AR's, arcs' pre-training) continues the selected candidate's attacker, already
    # trained search_steps on that reward, instead of a fresh one; every step is counted in eval.json
    continue_candidate: bool = False
    # each round's candidates continue the incumbent's attacker (arcs.search.config.SearchConfig.chain)
    chain: bool = False
    # the final training starts as `siblings` attackers side by side, `sibling_steps` each (default
    # steps // (2 * siblings)), out of its budget; the best is continued (arcs.methods.siblings)
    siblings: int = 1
    sibling_steps: int | None = None

    def resolve(self, cfg: AttackConfig) -> Self:
        out = dataclasses.replace(self)
        if out.search_steps is None:
            out.search_steps = max(cfg.steps // 4, 1)
        return out


def check_positive(settings: MethodSettings, names: tuple[str, ...], method: str) -> None:
    """Raise a one-line error when one of ``names`` is set and below 1."""
    for name in names:
        value = getattr(settings, name)
        if value is not None and value < 1:
            raise ArcsError(f"setting {name} of method {method} must be at least 1, got {value}")
