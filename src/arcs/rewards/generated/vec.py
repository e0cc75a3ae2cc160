"""A vector env whose generated reward runs in one sandbox worker: one collection per step for all envs."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from arcs.rewards.generated.client import RewardWorker
from arcs.train.attacker_env import EpisodeTally


class BatchedRewardVecEnv(VecEnvWrapper):
    """Wraps a vector env of :class:`~arcs.train.attacker_env.AttackerEnv` s whose rewards are
    :class:`~arcs.rewards.generated.client.WorkerSlot` s of ``worker``.

    The envs queue their calls while they step; :meth:`step_wait` sends them to the
    worker in one write, collects all results in one read, fills in the rewards and writes each finished
    episode's ``episode`` / ``episode_components`` record, as the env itself does
    for an in-process reward.  The worker keeps one reward instance per env.
    """

    def __init__(self, venv: VecEnv, worker: RewardWorker) -> None:
        super().__init__(venv)
        self.worker = worker
        self._tallies = [EpisodeTally() for _ in range(self.num_envs)]
        self._lengths = [0] * self.num_envs

    def reset(self) -> Any:
        obs = self.venv.reset()
        self.worker.collect()  # the resets' answers (an error in reset() shows here)
        self._tallies = [EpisodeTally() for _ in range(self.num_envs)]
        self._lengths = [0] * self.num_envs
        return obs

    def step_wait(self) -> Any:
        obs, rews, dones, infos = self.venv.step_wait()
        rews = np.array(rews, copy=True)
        for i, r, comps in self.worker.collect():
            rews[i] = r
            self._tallies[i].add(r, comps)
            self._lengths[i] += 1
        for i in np.flatnonzero(dones):
            self._tallies[i].close(infos[i], self._lengths[i])
            self._tallies[i] = EpisodeTally()
            self._lengths[i] = 0
        return obs, rews, dones, infos

    def close_rewards(self) -> None:
        """Stop the worker (training is over; the envs stay usable for anything but stepping)."""
        self.worker.close()

    def close(self) -> None:
        self.worker.close()
        self.venv.close()
