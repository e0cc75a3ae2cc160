"""The *benign* reference attacker of the highway games: an IDM/MOBIL car in the attacker's slot.

The benign car is driven inside the simulator (like ``rule:idm`` for the victim) and
ignores the attacker's actions, so it is a game option rather than a policy: it plays
under ``attacker_driver="idm"``, and its policy only fills the seat with action 0.
The games declare it through ``reference_attackers()``; evaluation finds it with the
zero and random references (:mod:`arcs.evaluation.references`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from arcs.games.base import AttackerPolicy, ReferenceAttacker


def _idle_seat(space: gym.spaces.Space, seed: int) -> AttackerPolicy:
    """All-zero actions: the simulator drives the benign car and ignores them."""
    return lambda obs: np.zeros(len(obs), dtype=np.int64)


BENIGN = ReferenceAttacker("benign", "an IDM/MOBIL car in the attacker's slot (a benign road user)", _idle_seat,
                           {"attacker_driver": "idm"})
