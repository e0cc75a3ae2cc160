"""The augmented-Lagrangian penalties of Theorem 2 and the dual-variable update.

The mask policy minimises the victim's return subject to C2 <= N <= C1, N the
number of perturbed steps in an episode.  Theorem 2 turns the constraint into

    g1(nu1) = ([max(nu1 + d1 (N - C1), 0)]^2 - nu1^2) / (2 d1)
    g2(nu2) = ([max(nu2 + d2 (C2 - N), 0)]^2 - nu2^2) / (2 d2)

added to the (minimised) objective; the duals ascend after every mask update:

    nu1 <- max(0, nu1 + d1 (mean N - C1)),   nu2 <- max(0, nu2 + d2 (C2 - mean N)).

On the scale of the objective (``normalised=True``, the default).  The
objective is the victim's outcome, a single +-1 per episode.  In raw units one
perturbed step over C1 costs d1 = 5 per perturbed step, and the duals grow
without bound (nu1 reached 15.8 in the first grids), so any excursion drowns
the outcome signal.  We therefore apply Theorem 2 to the *same* constraint
written in units of C1, C2/C1 <= N/C1 <= 1 (the feasible set is unchanged,
so Theorem 2's argument holds as is), and bound the duals to [0, nu_max]
(nu_max = 1, the range of the objective): a bounded dual keeps the penalty
on the objective's scale, and the quadratic term d (N/C1 - 1) still grows
with the violation.  ``normalised=False`` and ``nu_max=None`` give the raw form.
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
    """Dual variables nu1, nu2 with the bounds and penalty coefficients, and their history.

    With ``normalised`` the constraint is taken in units of C1 (N/C1 in
    [C2/C1, 1]); ``nu_max`` bounds both duals (None: unbounded, the raw form).
    """

    c1: float
    c2: float
    d1: float = 5.0
    d2: float = 5.0
    nu1: float = 0.0
    nu2: float = 0.0
    history: list[dict[str, float]] = field(default_factory=list)
    normalised: bool = True
    nu_max: float | None = 1.0

    def __post_init__(self) -> None:
        if not 0 <= self.c2 <= self.c1 or self.c1 <= 0:
            raise ValueError(f"need 0 <= C2 <= C1 and C1 > 0, got C2={self.c2}, C1={self.c1}")
        if self.d1 <= 0 or self.d2 <= 0:
            raise ValueError("penalty coefficients d1, d2 must be positive")

    @property
    def unit(self) -> float:
        """The unit N is measured in: C1 when normalised, else 1."""
        return float(self.c1) if self.normalised else 1.0

    def penalty(self, n: float) -> float:
        """g1(nu1) + g2(nu2) at N = ``n``."""
        u = self.unit
        return g1(self.nu1, n / u, self.c1 / u, self.d1) + g2(self.nu2, n / u, self.c2 / u, self.d2)

    def marginal_cost(self, n: float) -> float:
        """d(g1 + g2)/dN at N = ``n``: the cost charged to each perturbed step."""
        u = self.unit
        return dg_dn(self.nu1, self.nu2, n / u, self.c1 / u, self.c2 / u, self.d1, self.d2) / u

    def _bound(self, nu: float) -> float:
        nu = max(0.0, nu)
        return min(nu, self.nu_max) if self.nu_max is not None else nu

    def update(self, mean_n: float) -> None:
        """Dual ascent after a mask update, from the batch mean of N."""
        u = self.unit
        self.nu1 = self._bound(self.nu1 + self.d1 * (mean_n - self.c1) / u)
        self.nu2 = self._bound(self.nu2 + self.d2 * (self.c2 - mean_n) / u)
        self.history.append({"mean_n": float(mean_n), "nu1": self.nu1, "nu2": self.nu2})

    def to_dict(self) -> dict[str, object]:
        return {"c1": self.c1, "c2": self.c2, "d1": self.d1, "d2": self.d2, "nu1": self.nu1, "nu2": self.nu2,
                "normalised": self.normalised, "nu_max": self.nu_max, "history": self.history}

    @classmethod
    def from_dict(cls, d: dict) -> DualState:
        return cls(**{k: d[k] for k in ("c1", "c2", "d1", "d2", "nu1", "nu2", "normalised", "nu_max",
                                         "history") if k in d})
