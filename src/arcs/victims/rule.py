"""Rule-based victims: the highway games' IDM/MOBIL driver (``rule:idm``).

The victim car becomes an ``IDMVehicle`` driven inside the simulator by IDM
(speed) and MOBIL (lane changes) with the scenario's lane-targeted route.  Its
action is always 0 (IDLE), which the game reads as "drive by the rules"; any
other action given to the game in its place (a critical-state perturbation) is
applied on top of the rules as an override (lane-change request, or +-5 m/s of
desired speed).
"""

from __future__ import annotations

import numpy as np

from arcs.errors import ArcsError

RULES = ("idm",)


class RuleVictim:
    """A victim whose car is driven by the simulator's IDM/MOBIL rules (its action is IDLE = 0)."""

    def __init__(self, rule: str = "idm") -> None:
        self.name = f"rule:{rule}"
        self._idle = np.asarray(0, dtype=np.int64)

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._idle.copy()

    def query(self, obs: np.ndarray) -> np.ndarray:
        return self._idle.copy()


def load_rule_victim(arg: str, game, stochastic: bool = False, seed: int | None = None) -> RuleVictim:
    """``rule:idm`` for a highway game: switches the game's victim car to the IDM driver."""
    rule = arg or "idm"
    if rule not in RULES:
        raise ArcsError(f"unknown rule victim {rule!r}; known: {', '.join(RULES)}")
    if not callable(getattr(game, "set_drivers", None)):
        raise ArcsError(f"rule:{rule} drives highway games only, not {getattr(game, 'name', game)!r}")
    game.set_drivers(victim="idm")
    return RuleVictim(rule)
