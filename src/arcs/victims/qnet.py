"""Q-network victims (``builtin:highway-*-dqn``): a DQN's Q-network in the MLP victim file format.

The file holds hidden layers, then one output per meta-action, with
``meta["kind"] == "qnet"``; ``builtin:`` files dispatch on that kind (see
:data:`arcs.victims.BUILTIN_KINDS`).  The victim acts greedily
(epsilon-greedy with ``EPSILON`` when stochastic).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from arcs.errors import ArcsError
from arcs.victims.files import builtin_dir, check_obs_dim
from arcs.victims.mlp import MLPPolicy

EPSILON = 0.05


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
    return qnet_file_victim(builtin_dir() / f"{arg}.npz", f"builtin:{arg}", game, stochastic, seed)


def qnet_file_victim(path: Path, name: str, game, stochastic: bool = False, seed: int | None = None) -> QNetVictim:
    """The Q-network victim in ``path`` (an MLP victim file of kind ``qnet``), checked against ``game``."""
    policy = MLPPolicy.load(path)
    if not is_qnet(policy):
        raise ArcsError(f"{path} is not a Q-network victim file (meta kind {policy.meta.get('kind')!r})")
    check_obs_dim(policy.obs_dim, game, name)
    if policy.action_dim != getattr(game.victim_action_space, "n", None):
        raise ArcsError(f"victim {name}: its Q-network has {policy.action_dim} outputs, the game's victim "
                        f"action space is {game.victim_action_space}")
    if callable(getattr(game, "set_drivers", None)):
        game.set_drivers(victim="policy")
    return QNetVictim(policy, name, stochastic, seed)


def export_dqn(model, meta: dict) -> MLPPolicy:
    """A stable-baselines3 DQN's online Q-network as an :class:`MLPPolicy` (outputs = Q-values)."""
    import torch

    layers = [m for m in model.q_net.q_net if isinstance(m, torch.nn.Linear)]
    weights = [(m.weight.detach().cpu().numpy().T, m.bias.detach().cpu().numpy()) for m in layers]
    n, d = weights[-1][0].shape[1], weights[0][0].shape[0]
    return MLPPolicy(weights, "relu", np.zeros(d), np.ones(d), np.inf, 0.0, np.full(n, np.log(1e-3)),
                     np.full(n, -np.inf), np.full(n, np.inf), {"kind": "qnet", **meta})
