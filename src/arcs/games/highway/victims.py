"""Victims for the highway games: the rule-based IDM/MOBIL driver and Q-network (DQN) drivers.

``rule:idm``
    The victim car becomes an ``IDMVehicle`` driven inside the simulator by
    IDM (speed) and MOBIL (lane changes) with the scenario's lane-targeted
    route.  Its action is always 0 (IDLE), which the game reads as "drive by
    the rules"; any other action given to the game in its place (a
    critical-state perturbation) is applied on top of the rules as an
    override (lane-change request, or +-5 m/s of desired speed).

Q-network victims (``builtin:highway-*-dqn``)
    A DQN's Q-network stored in the MLP victim file format (hidden layers,
    then one output per meta-action; ``meta["kind"] == "qnet"``).  The victim
    acts greedily (epsilon-greedy with ``EPSILON`` when stochastic).  The
    plain ``builtin:`` loader turns the file into an MLP victim that returns
    the 5 Q-values; the highway games accept such a score vector and take its
    largest entry, so both loaders drive the car the same way.
"""

from __future__ import annotations

import numpy as np

from arcs.errors import ArcsError
from arcs.victims.mlp import MLPPolicy

EPSILON = 0.05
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


class QNetVictim:
    """A victim acting greedily on a Q-network (an :class:`MLPPolicy` whose outputs are Q-values)."""

    def __init__(self, policy: MLPPolicy, name: str, stochastic: bool = False, seed: int | None = None) -> None:
        self.policy = policy
        self.name = name
        self.stochastic = stochastic
        self.n_actions = policy.action_dim
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.mean(obs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.stochastic and self.rng.random() < EPSILON:
            return np.asarray(self.rng.integers(self.n_actions), dtype=np.int64)
        return self.query(obs)

    def query(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(int(np.argmax(self.q_values(obs))), dtype=np.int64)


def is_qnet(policy: MLPPolicy) -> bool:
    return policy.meta.get("kind") == "qnet"


def load_dqn_victim(arg: str, game, stochastic: bool = False, seed: int | None = None) -> QNetVictim:
    """``NAME`` -> the shipped Q-network victim ``victims/data/NAME.npz`` (e.g. ``highway-merge-dqn``)."""
    from arcs.victims import builtin_dir, check_obs_dim

    path = builtin_dir() / f"{arg}.npz"
    policy = MLPPolicy.load(path)
    if not is_qnet(policy):
        raise ArcsError(f"{path} is not a Q-network victim file (meta kind {policy.meta.get('kind')!r})")
    check_obs_dim(policy.obs_dim, game, arg)
    if callable(getattr(game, "set_drivers", None)):
        game.set_drivers(victim="policy")
    return QNetVictim(policy, f"builtin:{arg}", stochastic, seed)


def export_dqn(model, meta: dict) -> MLPPolicy:
    """A stable-baselines3 DQN's online Q-network as an :class:`MLPPolicy` (outputs = Q-values)."""
    import torch

    layers = [m for m in model.q_net.q_net if isinstance(m, torch.nn.Linear)]
    weights = [(m.weight.detach().cpu().numpy().T, m.bias.detach().cpu().numpy()) for m in layers]
    n, d = weights[-1][0].shape[1], weights[0][0].shape[0]
    return MLPPolicy(weights, "relu", np.zeros(d), np.ones(d), np.inf, 0.0, np.full(n, np.log(1e-3)),
                     np.full(n, -np.inf), np.full(n, np.inf), {"kind": "qnet", **meta})
