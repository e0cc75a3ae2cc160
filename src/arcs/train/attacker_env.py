"""The world from the attacker's side: a single-agent ``gymnasium.Env``.

The victim is embedded and acts inside ``step``; the reward function scores
each step.  At an episode's end ``info`` carries ``outcome`` (an
:class:`~arcs.games.base.Outcome` value), ``reason``, the episode's summed
reward components (``episode_components``), the summed game rewards and the
standard ``episode`` record (``r``, ``l``) that stable-baselines3 logs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games import make_game
from arcs.games.base import Game, Outcome
from arcs.games.masks import legal
from arcs.games.masks import mask_size as game_mask_size
from arcs.rewards.base import (
    BoundedVictimQuery,
    EpisodeTally,
    RewardCall,
    RewardContext,
    RewardFunction,
    victory_status,
)
from arcs.rewards.resolve import resolve
from arcs.train.resets import ResetBank
from arcs.victims import load_victim
from arcs.victims.base import Victim


class AttackerEnv(gym.Env):
    """One game + one victim + one reward, seen by the attacker.

    A reward with a true ``deferred`` attribute (generated code computed in the
    sandbox worker for a whole vector env at once) gets each step's
    :class:`~arcs.rewards.base.RewardCall` through ``submit`` instead of being
    called; the step then returns reward 0.0 and leaves ``episode`` /
    ``episode_components`` to the vector-env wrapper that collects the results.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, game: Game, victim: Victim, reward: RewardFunction,
                 render_mode: str | None = None, record_victim: bool = False,
                 resets: ResetBank | None = None, reset_share: float = 0.0) -> None:
        self.game = game
        self.resets, self.reset_share = resets, float(reset_share)  # critical-state resets (arcs.train.resets)
        self.victim = victim
        self.reward_fn = reward
        self.render_mode = render_mode
        self.record_victim = record_victim
        self.observation_space = game.attacker_observation_space
        self.action_space = game.attacker_action_space
        self.mask_size = game_mask_size(game)  # legal-move masks (arcs.games.masks): 0 for none
        self._wins = 0
        self._episodes = 0
        # what a reward may ask the victim: checked on this side before the victim runs
        self.victim_query = BoundedVictimQuery(victim.query, int(np.prod(game.victim_observation_space.shape)))
        self.context = RewardContext(outcome=None, episode_step=0, win_rate=0.0, victim_query=self.victim_query)
        self._reset_episode_stats()
        self._victim_obs: np.ndarray | None = None
        self._attacker_obs: np.ndarray | None = None

    @property
    def deferred(self) -> bool:
        """Whether the reward is computed outside this env (see the class docstring)."""
        return bool(getattr(self.reward_fn, "deferred", False))

    def _reset_episode_stats(self) -> None:
        self._tally = EpisodeTally()
        self._ep_len = 0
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
        info: dict[str, Any] = {}
        if self.resets is not None and self.np_random.random() < self.reset_share:
            snap, victim_obs, attacker_obs = self.resets.draw(self.np_random)
            self.game.restore(snap)  # type: ignore[attr-defined]  # a bank exists only for games with snapshots
            info["critical_start"] = True
        self._victim_obs, self._attacker_obs = victim_obs, attacker_obs
        self._reset_episode_stats()
        self.context = RewardContext(None, 0, self.context.win_rate, self.victim_query)
        return attacker_obs, info

    def action_masks(self) -> np.ndarray:
        """The attacker's legal moves now (what ``MaskablePPO`` asks of an env; all legal without masks)."""
        if not self.mask_size:
            return np.ones(int(getattr(self.action_space, "n", 1)), dtype=bool)
        if self._attacker_obs is None:
            raise RuntimeError("call reset() before action_masks()")
        return legal(self._attacker_obs, self.mask_size)

    @property
    def victim_obs(self) -> np.ndarray | None:
        """What the victim sees now (None before the first reset)."""
        return self._victim_obs

    def step(self, action):
        if self._attacker_obs is None:
            raise RuntimeError("call reset() before step()")
        return self.step_with(action, self.victim.act(self._victim_obs))

    def step_with(self, action, victim_action: np.ndarray):
        """:meth:`step` where the victim's action was computed outside (``victim.act`` at :attr:`victim_obs`:
        a vector env's victims acting together, :mod:`arcs.victims.rows`)."""
        if self._attacker_obs is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float32)
        s1 = self._attacker_obs
        victim_obs_before = self._victim_obs
        res = self.game.step(victim_action, a)
        self._ep_len += 1
        if res.done:
            self._episodes += 1
            self._wins += res.outcome is Outcome.ATTACKER_WIN
        win_rate = self._wins / self._episodes if self._episodes else 0.0
        call = RewardCall(s1, res.attacker_obs, a, victory_status(res.outcome), res.victim_obs,
                          res.attacker_reward, res.victim_reward, res.outcome.value if res.outcome else None,
                          self._ep_len, win_rate)
        self.context = ctx = RewardContext(res.outcome, self._ep_len, win_rate, self.victim_query)
        self.reward_fn.context = ctx  # type: ignore[attr-defined]  # every reward may read the step's context
        if self.deferred:
            self.reward_fn.submit(call)  # type: ignore[attr-defined]  # a deferred reward's (see the class)
            reward = 0.0
        else:
            reward, comps = self.reward_fn.compute(*call.args())
            reward = float(reward)
            self._tally.add(reward, comps)
        self._ep_game_adv += res.attacker_reward
        self._ep_game_opp += res.victim_reward
        self._victim_obs, self._attacker_obs = res.victim_obs, res.attacker_obs
        info: dict[str, Any] = dict(res.info)
        if self.record_victim:
            info["victim_obs"] = victim_obs_before
            info["victim_action"] = np.asarray(victim_action, dtype=np.float32)
            info["victim_next_obs"] = res.victim_obs
        if res.done:
            assert res.outcome is not None  # a finished game has an outcome
            info["outcome"] = res.outcome.value
            if not self.deferred:
                self._tally.close(info, self._ep_len)
            info["episode_game_reward"] = self._ep_game_adv
            info["episode_victim_game_reward"] = self._ep_game_opp
        return res.attacker_obs, reward, res.done, False, info

    def render(self):
        return self.game.render()

    def close(self) -> None:
        closer = getattr(self.reward_fn, "close", None)
        if callable(closer):
            closer()
        self.game.close()


@dataclass(frozen=True)
class EnvSpec:
    """Everything needed to build an :class:`AttackerEnv`, picklable for worker processes."""

    game: str
    victim: str | None = None  # None = the game's default victim
    reward: str = "sparse"  # a registered reward name or "file:PATH" (see arcs.rewards.resolve)
    victim_stochastic: bool = False
    game_kwargs: dict[str, Any] = field(default_factory=dict)
    record_victim: bool = False
    reset_bank: str | None = None  # a critical-state bank (arcs.train.resets): episodes may start from its states
    reset_share: float = 0.0  # the share of episodes that do

    def make_game(self) -> Game:
        return make_game(self.game, **self.game_kwargs)

    def make(self, seed: int | None = None, reward: RewardFunction | None = None) -> AttackerEnv:
        """Build the env; ``reward`` overrides the spec's reward with a ready object."""
        game = self.make_game()
        victim = load_victim(self.victim, game, stochastic=self.victim_stochastic, seed=seed)
        if reward is None:
            reward = resolve(self.reward, self.game, self.victim, game_kwargs=self.game_kwargs)()
        bank = ResetBank.load(self.reset_bank) if self.reset_bank and self.reset_share > 0 else None
        env = AttackerEnv(game, victim, reward, record_victim=self.record_victim, resets=bank,
                          reset_share=self.reset_share)
        if seed is not None:
            env.reset(seed=seed)
        return env
