"""The in-process vector env of attacker envs: stable-baselines3's ``DummyVecEnv`` without its per-step copy,
its victims acting in one forward pass.

``DummyVecEnv.step_wait`` deep-copies every info dict of every step, because a gymnasium
env may hand out the same dict twice.  :class:`~arcs.train.attacker_env.AttackerEnv`
builds a fresh info dict (and fresh observation arrays) at every step, so the copy only
costs time: about 0.1 ms per vector step of 8 MuJoCo envs, in the trainer's process, where
it delays every shard (measured with ``benchmarks/bench_training.py``'s profile).

Victims that can (:mod:`arcs.victims.rows`: the built-in MLP and the agent-zoo victims)
act for all envs in one call before the envs step, each action bit for bit what the
env's own step would have computed; other victims act inside their env's step.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from arcs.train.attacker_env import AttackerEnv
from arcs.victims.rows import RowActor


class AttackerVecEnv(DummyVecEnv):
    """A ``DummyVecEnv`` of envs that return fresh info dicts: the same steps, resets and infos, uncopied."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]]) -> None:
        super().__init__(env_fns)
        self.victims = RowActor([env.victim if isinstance(env, AttackerEnv) else None for env in self.envs])

    def _obs_from_buf(self):
        if self.keys == [None]:  # a flat observation: one array copy, not stable-baselines3's deepcopy of a dict
            return self.buf_obs[None].copy()
        return super()._obs_from_buf()

    def step_wait(self) -> VecEnvStepReturn:
        together = self.victims.act([getattr(env, "victim_obs", None) for env in self.envs])
        for i, env in enumerate(self.envs):
            va = together[i]
            obs, self.buf_rews[i], terminated, truncated, info = \
                env.step(self.actions[i]) if va is None else env.step_with(self.actions[i], va)  # type: ignore[attr-defined]
            self.buf_dones[i] = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self.buf_infos[i] = info
            self._save_obs(i, obs)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), list(self.buf_infos)
