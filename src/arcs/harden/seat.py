"""The game from the victim's seat: the learner plays the victim, an opponent drawn per episode plays
the attacker (the attackers found, the game's references and scripted players, and on a symmetric game
the learner itself: :class:`SelfPlay`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from arcs.games.base import Game, Outcome
from arcs.victims.mlp import MLPPolicy

Opponent = Callable[[np.ndarray], np.ndarray]  # one attacker observation -> one attacker action


class LearnerSnapshot:
    """The learning victim's policy as it last was (set by the trainer at each rollout's end), shared by
    the self-play opponents of every env."""

    def __init__(self) -> None:
        self.policy: MLPPolicy | None = None

    def update(self, policy: MLPPolicy) -> None:
        self.policy = policy


class SelfPlay:
    """The attacker's seat played by the learning victim itself, as it was at the last rollout's end,
    sampling its actions as PPO trains it (its own random stream per env)."""

    def __init__(self, snapshot: LearnerSnapshot, seed: int) -> None:
        self.snapshot = snapshot
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        policy = self.snapshot.policy
        if policy is None:
            raise RuntimeError("self-play before the learner's first snapshot")
        if policy.meta.get("kind") == "qnet":  # a Q-network learner acts greedily on its Q-values
            return np.asarray(int(np.argmax(policy.mean(obs))), dtype=np.int64)
        return policy.action(obs, self.rng)


@dataclass(frozen=True)
class Mix:
    """Opponents and the probability that an episode is played against each."""

    names: tuple[str, ...]
    opponents: tuple[Opponent, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.names or len(self.names) != len(self.opponents) or len(self.names) != len(self.weights):
            raise ValueError("a mix needs one weight per opponent")
        if min(self.weights) < 0 or sum(self.weights) <= 0:
            raise ValueError("mix weights must be non-negative and not all zero")

    def probabilities(self) -> np.ndarray:
        w = np.asarray(self.weights, dtype=float)
        return w / w.sum()


class VictimSeatEnv(gym.Env):
    """One game, seen by the victim: observation, action and reward are the victim's own (the game's
    victim reward); ``info["outcome"]`` and ``info["opponent"]`` at each episode's end."""

    def __init__(self, game: Game, mix: Mix, seed: int) -> None:
        self.game = game
        self.mix = mix
        self.rng = np.random.default_rng(seed)
        self.observation_space = game.victim_observation_space
        self.action_space = game.victim_action_space
        self._p = mix.probabilities()
        self._opponent: Opponent | None = None
        self._name = ""
        self._opp_obs: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        k = int(self.rng.choice(len(self._p), p=self._p))
        self._opponent, self._name = self.mix.opponents[k], self.mix.names[k]
        victim_obs, self._opp_obs = self.game.reset(seed=int(self.rng.integers(2**31 - 1)))
        return victim_obs, {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        assert self._opponent is not None and self._opp_obs is not None, "reset() first"
        res = self.game.step(np.asarray(action), np.asarray(self._opponent(self._opp_obs)))
        self._opp_obs = res.attacker_obs
        info: dict = {}
        if res.done:
            outcome = res.outcome if res.outcome is not None else Outcome.TIE
            info = {"outcome": outcome.value, "opponent": self._name}
        return res.victim_obs, float(res.victim_reward), bool(res.done), False, info

    def close(self) -> None:
        self.game.close()
