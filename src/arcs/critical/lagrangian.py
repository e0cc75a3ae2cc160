"""The augmented-Lagrangian penalties of Theorem 2 and the dual-variable update.

The mask policy minimises the victim's return subject to C2 <= N <= C1, N the
number of perturbed steps in an episode.  Theorem 2 turns the constraint into

    g1(nu1) = ([max(nu1 + d1 (N - C1), 0)]^2 - nu1^2) / (2 d1)
    g2(nu2) = ([max(nu2 + d2 (C2 - N), 0)]^2 - nu2^2) / (2 d2)

added to the (minimised) objective; the duals ascend after every mask update:

    nu1 <- max(0, nu1 + d1 (mean N - C1)),   nu2 <- max(0, nu2 + d2 (C2 - mean N)).
"""

from __future__ import annotations

from dataclasses import dataclass, field


def g1(nu1: float, n: float, c1: float, d1: float) -> float:
    """Penalty for exceeding the upper bound C1."""
    return (max(nu1 + d1 * (n - c1), 0.0) ** 2 - nu1**2) / (2 * d1)


def g2(nu2: float, n: float, c2: float, d2: float) -> float:
    """Penalty for falling below the lower bound C2."""
    return (max(nu2 + d2 * (c2 - n), 0.0) ** 2 - nu2**2) / (2 * d2)


def dg_dn(nu1: float, nu2: float, n: float, c1: float, c2: float, d1: float, d2: float) -> float:
    """d(g1 + g2)/dN: the marginal cost of one more perturbed step."""
    return max(nu1 + d1 * (n - c1), 0.0) - max(nu2 + d2 * (c2 - n), 0.0)


@dataclass
class DualState:
    """Dual variables nu1, nu2 with the bounds and penalty coefficients, and their history."""

    c1: float
    c2: float
    d1: float = 5.0
    d2: float = 5.0
    nu1: float = 0.0
    nu2: float = 0.0
    history: list[dict[str, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not 0 <= self.c2 <= self.c1:
            raise ValueError(f"need 0 <= C2 <= C1, got C2={self.c2}, C1={self.c1}")
        if self.d1 <= 0 or self.d2 <= 0:
            raise ValueError("penalty coefficients d1, d2 must be positive")

    def penalty(self, n: float) -> float:
        """g1(nu1) + g2(nu2) at N = ``n``."""
        return g1(self.nu1, n, self.c1, self.d1) + g2(self.nu2, n, self.c2, self.d2)

    def update(self, mean_n: float) -> None:
        """Dual ascent after a mask update, from the batch mean of N."""
        self.nu1 = max(0.0, self.nu1 + self.d1 * (mean_n - self.c1))
        self.nu2 = max(0.0, self.nu2 + self.d2 * (self.c2 - mean_n))
        self.history.append({"mean_n": float(mean_n), "nu1": self.nu1, "nu2": self.nu2})
