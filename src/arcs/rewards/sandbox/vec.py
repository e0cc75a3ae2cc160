"""A vector env whose generated reward runs in one sandbox worker, with the rewards of a rollout taken late.

Two modes.  *Immediate*: each step's calls go to the worker in one write and
the step waits for all answers (one round trip per step).  *Deferred* (what
training uses): the step writes its calls and returns at once with reward 0.0;
the worker computes while the envs step on, and :meth:`BatchedRewardVecEnv.resolve`
collects the rollout's rewards at its end, before PPO computes returns
(:class:`~arcs.train.deferred.DeferredRewards` puts them into the rollout buffer,
normalised exactly as ``VecNormalize`` would have).  The trainer then never waits
on the worker in the middle of a rollout: on a machine where waking a process on
another core takes tens of microseconds, that wait was most of the sandbox's cost.
Both modes give the same rewards, episode records and training.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from arcs.errors import ArcsError
from arcs.rewards.base import EpisodeTally
from arcs.rewards.sandbox.client import RewardWorker

# a deferring env sends its queued calls once they fill this many bytes (~30 steps of 8 sumo2d envs):
# each write wakes the worker, which costs the trainer ~35 us on a virtual machine
PUMP_BYTES = 1 << 16
# what resolve() gives back: rewards [T, n], dones [T, n], and (step, env, record) for every finished episode
Resolved = tuple[np.ndarray, np.ndarray, list[tuple[int, int, dict[str, Any]]]]


class BatchedRewardVecEnv(VecEnvWrapper):
    """Wraps a vector env of :class:`~arcs.train.attacker_env.AttackerEnv` s whose rewards are
    :class:`~arcs.rewards.sandbox.client.WorkerSlot` s of ``worker``.

    The envs queue their calls while they step.  Immediately (``defer=False``),
    :meth:`step_wait` sends them in one write, collects all results in one read,
    fills in the rewards and writes each finished episode's ``episode`` /
    ``episode_components`` record, as the env itself does for an in-process
    reward.  Deferred, the same happens in :meth:`resolve` for all the steps since
    the last one.  The worker keeps one reward instance per env.
    """

    def __init__(self, venv: VecEnv, worker: RewardWorker, defer: bool = False) -> None:
        super().__init__(venv)
        self.worker = worker
        self.defer = defer
        self._tallies = [EpisodeTally() for _ in range(self.num_envs)]
        self._lengths = [0] * self.num_envs
        self._pending: list[tuple[np.ndarray, list[dict[str, Any]]]] = []  # (dones, infos) of deferred steps

    def reset(self) -> Any:
        if self._pending:
            raise ArcsError("reset() with deferred rewards not yet resolved (call resolve() first)")
        obs = self.venv.reset()
        self.worker.collect()  # the resets' answers (an error in reset() shows here)
        self._tallies = [EpisodeTally() for _ in range(self.num_envs)]
        self._lengths = [0] * self.num_envs
        return obs

    def step_wait(self) -> Any:
        obs, rews, dones, infos = self.venv.step_wait()
        if self.defer:
            self.worker.pump(PUMP_BYTES)  # send the calls in chunks; take in what the worker has answered
            self._pending.append((np.array(dones, copy=True), infos))
            return obs, np.zeros_like(rews), dones, infos
        rews = np.array(rews, copy=True)
        for i, r, comps in self.worker.collect():
            rews[i] = r
            self._tallies[i].add(r, comps)
            self._lengths[i] += 1
        for e in np.flatnonzero(dones):
            self._tallies[e].close(infos[e], self._lengths[e])
            self._tallies[e] = EpisodeTally()
            self._lengths[e] = 0
        return obs, rews, dones, infos

    @property
    def deferring(self) -> bool:
        return self.defer

    def resolve(self) -> Resolved:
        """Wait for the rewards of every step since the last call (in step order): the rewards, the
        dones, and the record of each episode that ended, also written into that step's ``info``."""
        steps, self._pending = self._pending, []
        n = self.num_envs
        rewards = np.zeros((len(steps), n), dtype=np.float32)
        dones = np.array([d for d, _ in steps], dtype=bool).reshape(len(steps), n)
        results = self.worker.collect()
        if len(results) != len(steps) * n:
            raise ArcsError(f"{self.worker.label}: {len(results)} reward results for {len(steps)} steps "
                            f"of {n} envs (protocol error)")
        records: list[tuple[int, int, dict[str, Any]]] = []
        for t, (step_dones, infos) in enumerate(steps):
            for k in range(n):
                i, r, comps = results[t * n + k]
                if i != k:
                    raise ArcsError(f"{self.worker.label}: reward results out of order (protocol error)")
                rewards[t, i] = r
                self._tallies[i].add(r, comps)
                self._lengths[i] += 1
            for e in np.flatnonzero(step_dones):
                self._tallies[e].close(infos[e], self._lengths[e])
                records.append((t, int(e), {"episode": infos[e]["episode"],
                                            "episode_components": infos[e]["episode_components"]}))
                self._tallies[e] = EpisodeTally()
                self._lengths[e] = 0
        return rewards, dones, records

    def close_rewards(self) -> None:
        """Stop the worker (training is over; the envs stay usable for anything but stepping)."""
        self.worker.close()

    def close(self) -> None:
        self.worker.close()
        self.venv.close()
