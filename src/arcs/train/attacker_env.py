"""The world from the attacker's side: a single-agent ``gymnasium.Env``.

The victim is embedded and acts inside ``step``; the reward function scores
each step.  At an episode's end ``info`` carries ``outcome`` (an
:class:`~arcs.games.base.Outcome` value), ``reason``, the episode's summed
reward components (``episode_components``), the summed game rewards and the
standard ``episode`` record (``r``, ``l``) that stable-baselines3 logs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games import make_game
from arcs.games.base import Game, Outcome
from arcs.rewards.base import RewardContext, RewardFunction, victory_status
from arcs.victims import load_victim
from arcs.victims.base import Victim


class AttackerEnv(gym.Env):
    """One game + one victim + one reward, seen by the attacker."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, game: Game, victim: Victim, reward: RewardFunction,
                 render_mode: str | None = None, record_victim: bool = False) -> None:
        self.game = game
        self.victim = victim
        self.reward_fn = reward
        self.render_mode = render_mode
        self.record_victim = record_victim
        self.observation_space = game.attacker_observation_space
        self.action_space = game.attacker_action_space
        self._wins = 0
        self._episodes = 0
        self.context = RewardContext(outcome=None, episode_step=0, win_rate=0.0, victim_query=victim.query)
        self._reset_episode_stats()
        self._victim_obs: np.ndarray | None = None
        self._attacker_obs: np.ndarray | None = None

    def _reset_episode_stats(self) -> None:
        self._ep_return = 0.0
        self._ep_len = 0
        self._ep_components: dict[str, float] = {}
        self._ep_game_adv = 0.0
        self._ep_game_opp = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        victim_obs, attacker_obs = self.game.reset(seed=seed)
        self.victim.reset(seed=seed + 1)
        reset_reward = getattr(self.reward_fn, "reset", None)
        if callable(reset_reward):
            reset_reward()
        self._victim_obs, self._attacker_obs = victim_obs, attacker_obs
        self._reset_episode_stats()
        self.context.outcome = None
        self.context.episode_step = 0
        return attacker_obs, {}

    def step(self, action):
        if self._attacker_obs is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float32)
        s1 = self._attacker_obs
        victim_obs_before = self._victim_obs
        victim_action = self.victim.act(victim_obs_before)
        res = self.game.step(victim_action, a)
        self._ep_len += 1
        ctx = self.context
        ctx.outcome = res.outcome
        ctx.episode_step = self._ep_len
        if res.done:
            self._episodes += 1
            self._wins += res.outcome is Outcome.ATTACKER_WIN
        ctx.win_rate = self._wins / self._episodes if self._episodes else 0.0
        self.reward_fn.context = ctx
        reward, comps = self.reward_fn.compute(
            s1, res.attacker_obs, a, victory_status(res.outcome), res.victim_obs,
            res.attacker_reward, res.victim_reward,
        )
        reward = float(reward)
        self._ep_return += reward
        self._ep_game_adv += res.attacker_reward
        self._ep_game_opp += res.victim_reward
        for k, v in comps.items():
            self._ep_components[k] = self._ep_components.get(k, 0.0) + float(v)
        self._victim_obs, self._attacker_obs = res.victim_obs, res.attacker_obs
        info: dict[str, Any] = dict(res.info)
        if self.record_victim:
            info["victim_obs"] = victim_obs_before
            info["victim_action"] = np.asarray(victim_action, dtype=np.float32)
            info["victim_next_obs"] = res.victim_obs
        if res.done:
            info["outcome"] = res.outcome.value
            info["episode"] = {"r": self._ep_return, "l": self._ep_len}
            info["episode_components"] = dict(self._ep_components)
            info["episode_game_reward"] = self._ep_game_adv
            info["episode_victim_game_reward"] = self._ep_game_opp
        return res.attacker_obs, reward, res.done, False, info

    def render(self):
        return self.game.render()

    def close(self) -> None:
        self.game.close()


@dataclass(frozen=True)
class EnvSpec:
    """Everything needed to build an :class:`AttackerEnv`, picklable for worker processes."""

    game: str
    victim: str | None = None  # None = the game's default victim
    reward: str = "sparse"  # a registered reward name or "file:PATH"
    victim_stochastic: bool = False
    game_kwargs: dict[str, Any] = field(default_factory=dict)
    record_victim: bool = False

    def make_game(self) -> Game:
        return make_game(self.game, **self.game_kwargs)

    def make(self, seed: int | None = None, reward: RewardFunction | None = None) -> AttackerEnv:
        """Build the env; ``reward`` overrides the spec's reward with a ready object."""
        game = self.make_game()
        victim = load_victim(self.victim, game, stochastic=self.victim_stochastic, seed=seed)
        env = AttackerEnv(game, victim, reward if reward is not None else make_reward(self.reward, game),
                          record_victim=self.record_victim)
        if seed is not None:
            env.reset(seed=seed)
        return env


RewardLoader = Callable[[str, Game], RewardFunction]
_FILE_LOADER: list[RewardLoader] = []


def set_reward_file_loader(loader: RewardLoader) -> None:
    """Install the loader for ``file:PATH`` rewards (the generated-code safety path)."""
    _FILE_LOADER[:] = [loader]


def make_reward(spec: str, game: Game) -> RewardFunction:
    """A reward object from a registered name (``sparse``, ``guo``, ``game``) or ``file:PATH``."""
    from arcs.rewards.baselines import REWARDS

    if spec.startswith("file:"):
        if not _FILE_LOADER:
            from arcs.errors import ArcsError

            raise ArcsError("reward files need the generated-reward runner (arcs.rewards.generated)")
        return _FILE_LOADER[0](spec[len("file:"):], game)
    return REWARDS.get(spec)()
