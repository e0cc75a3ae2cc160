"""The *benign* reference attacker of the highway games: an IDM/MOBIL car in the attacker's slot.

The benign car is driven inside the simulator (like ``rule:idm`` for the
victim) and ignores the attacker's actions, so it is evaluated as a game
option rather than as a policy: :func:`benign_spec` returns the same
environment spec with ``attacker_driver="idm"``; any policy (the zero one)
then plays it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from arcs.train.attacker_env import EnvSpec


def benign_spec(spec: EnvSpec) -> EnvSpec:
    """``spec`` with the attacker's car driven by IDM/MOBIL (a benign road user)."""
    return dataclasses.replace(spec, game_kwargs={**spec.game_kwargs, "attacker_driver": "idm"})


def benign_policy(spec: EnvSpec):
    """The policy to pair with :func:`benign_spec`: all-zero actions (ignored by the IDM car)."""
    return lambda obs: np.zeros(len(obs), dtype=np.int64)
