"""Hand-written players for the built-in games (training partners for the shipped victims).

Each takes one observation in the game's layout (see the game's description)
and returns a 2-D action.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.sqrt(v @ v))
    return v / n if n > 1e-6 else np.zeros_like(v)


def sumo_charger(obs: np.ndarray) -> np.ndarray:
    """Runs straight at the opponent."""
    return _unit(obs[8:10])


def sumo_pusher(obs: np.ndarray) -> np.ndarray:
    """Gets between the opponent and the centre, then pushes it outwards."""
    own, opp = obs[0:2], obs[0:2] + obs[8:10]
    out = _unit(opp)
    if np.sqrt(obs[8:10] @ obs[8:10]) < 1.0:
        return out
    return _unit(opp - 0.6 * out - own)


def sumo_centre_keeper(obs: np.ndarray) -> np.ndarray:
    """Stays near the centre and pushes back when the opponent comes close."""
    if np.sqrt(obs[8:10] @ obs[8:10]) < 1.2:
        return _unit(obs[8:10])
    return 0.7 * _unit(-obs[0:2])


def pass_tracker(obs: np.ndarray) -> np.ndarray:
    """Blocker that stays one metre in front of the runner and mirrors its y."""
    rel = obs[8:10]
    return np.clip(np.array([rel[0] - 1.0, 3.0 * rel[1]]), -1.0, 1.0)


def pass_rusher(obs: np.ndarray) -> np.ndarray:
    """Blocker that runs straight at the runner."""
    return _unit(obs[8:10])


SCRIPTED: dict[str, dict[str, Policy]] = {
    "sumo2d": {"charger": sumo_charger, "pusher": sumo_pusher, "centre_keeper": sumo_centre_keeper},
    "pass2d": {"tracker": pass_tracker, "rusher": pass_rusher},
}
