"""The *benign* reference attacker of the highway games: an IDM/MOBIL car in the attacker's slot.

The benign car is driven inside the simulator (like ``rule:idm`` for the victim) and
ignores the attacker's actions, so it is a game option rather than a policy: it plays
under ``attacker_driver="idm"``, and its policy only fills the seat with action 0.
The games declare it through ``reference_attackers()``; evaluation finds it with the
zero and random references (:mod:`arcs.evaluation.references`).
"""

from __future__ import annotations

from arcs.games.base import ReferenceAttacker, zero_attacker

# the simulator drives the benign car and ignores the seat's actions: action 0 fills it
BENIGN = ReferenceAttacker("benign", "an IDM/MOBIL car in the attacker's slot (a benign road user)", zero_attacker,
                           {"attacker_driver": "idm"})
