"""Confidence intervals: Wilson for one success rate, Student-t across seeds."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from statistics import NormalDist
from typing import Any

# Two-sided 97.5% quantiles of Student's t for 1..30 degrees of freedom.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


@dataclass(frozen=True)
class Interval:
    """A point estimate with a 95% interval."""

    value: float
    low: float
    high: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, float]) -> Interval:
        """An interval back from :meth:`as_dict` (as stored in ``eval.json`` and ``critical.json``)."""
        return cls(d["value"], d["low"], d["high"])

    def __str__(self) -> str:
        return f"{self.value:.3f} [{self.low:.3f}, {self.high:.3f}]"


def wilson(successes: int, n: int, confidence: float = 0.95) -> Interval:
    """Wilson score interval of a binomial proportion.

    Always contains the point estimate: the bounds are clamped to ``[0, p]`` and ``[p, 1]``,
    since at ``successes`` = 0 or ``n`` the formula's ``centre -/+ half`` lands a rounding error
    off 0 or 1 (2.8e-17 at 0 of 10), which a plot's error bar reads as a negative length.
    """
    if n <= 0:
        return Interval(float("nan"), 0.0, 1.0)
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return Interval(p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def t_quantile_975(df: int) -> float:
    """The 97.5% quantile of Student's t (normal beyond 30 degrees of freedom)."""
    if df < 1:
        return float("nan")
    return _T975[df - 1] if df <= 30 else NormalDist().inv_cdf(0.975)


def mean_interval(values: list[float], bounds: tuple[float, float] | None = None) -> Interval:
    """Mean across seeds with a 95% Student-t interval, clipped to ``bounds`` (e.g. (0, 1) for rates)."""
    n = len(values)
    if n == 0:
        return Interval(float("nan"), float("nan"), float("nan"))
    m = sum(values) / n
    if n == 1:
        return Interval(m, float("nan"), float("nan"))
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    half = t_quantile_975(n - 1) * sd / math.sqrt(n)
    low, high = m - half, m + half
    if bounds is not None:
        low, high = max(low, bounds[0]), min(high, bounds[1])
    return Interval(m, low, high)


def across_seeds(rows: Sequence[Mapping[str, Any]]) -> tuple[float, float, float]:
    """(mean success, low, high) of result rows, one per seed (``success``, ``low``, ``high``): the 95%
    Student-t interval across seeds, or for a single seed its own Wilson interval (a t-interval of one
    value has no width)."""
    m = mean_interval([float(r["success"]) for r in rows], bounds=(0.0, 1.0))
    return (m.value, rows[0]["low"], rows[0]["high"]) if len(rows) == 1 else (m.value, m.low, m.high)
