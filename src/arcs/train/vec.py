"""The in-process vector env of attacker envs: stable-baselines3's ``DummyVecEnv`` without its per-step copy.

``DummyVecEnv.step_wait`` deep-copies every info dict of every step, because a gymnasium
env may hand out the same dict twice.  :class:`~arcs.train.attacker_env.AttackerEnv`
builds a fresh info dict (and fresh observation arrays) at every step, so the copy only
costs time: about 0.1 ms per vector step of 8 MuJoCo envs, in the trainer's process, where
it delays every shard (measured with ``benchmarks/bench_training.py``'s profile).
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn


class AttackerVecEnv(DummyVecEnv):
    """A ``DummyVecEnv`` of envs that return fresh info dicts: the same steps, resets and infos, uncopied."""

    def step_wait(self) -> VecEnvStepReturn:
        for i, env in enumerate(self.envs):
            obs, self.buf_rews[i], terminated, truncated, info = env.step(self.actions[i])
            self.buf_dones[i] = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self.buf_infos[i] = info
            self._save_obs(i, obs)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), list(self.buf_infos)
