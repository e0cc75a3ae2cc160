"""``normalise_steps`` (a rollout's reward statistics in a few numpy calls) against stable-baselines3's
own step-by-step ``VecNormalize`` updates: the same normalised rewards, running returns and moments, to
the bit."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from arcs.train.deferred import RewardNormalize, normalise_steps


def _norm(n: int, cls=RewardNormalize) -> VecNormalize:
    return cls(DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n), norm_obs=False, gamma=0.99)


def _step_by_step(v: VecNormalize, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
    """What ``VecNormalize.step_wait`` does to each step's rewards (the definition)."""
    out = np.empty(rewards.shape, dtype=np.float32)
    for t in range(len(rewards)):
        r = rewards[t].copy()
        if v.training:
            v._update_reward(r)
        out[t] = v.normalize_reward(r)
        v.returns[dones[t]] = 0
    return out


def _state(v: VecNormalize) -> bytes:
    rms = v.ret_rms
    return b"".join(np.asarray(x, dtype=np.float64).tobytes() for x in (v.returns, rms.mean, rms.var, rms.count))


@pytest.mark.parametrize("n", [1, 3, 8, 16])
@pytest.mark.parametrize("training", [True, False])
@pytest.mark.parametrize("norm_reward", [True, False])
@pytest.mark.parametrize("cls", [RewardNormalize, VecNormalize])
def test_the_same_bits_as_step_wait(n, training, norm_reward, cls):
    rng = np.random.default_rng(n)
    a, b = _norm(n, cls), _norm(n, cls)
    for v in (a, b):
        v.training, v.norm_reward = training, norm_reward
    for _ in range(3):  # statistics carried over rollouts
        scale = rng.choice([0.01, 1.0, 300.0])
        rewards = (scale * rng.standard_normal((129, n))).astype(np.float32)
        dones = rng.random((129, n)) < 0.05
        expected = _step_by_step(a, rewards, dones)
        got = normalise_steps(b, rewards, dones)
        assert got.dtype == np.float32
        assert got.tobytes() == expected.tobytes()
        assert _state(b) == _state(a)


def test_deferring_leaves_the_statistics_alone():
    a, b = _norm(4), _norm(4)
    rng = np.random.default_rng(0)
    warm = rng.standard_normal((20, 4)).astype(np.float32)
    normalise_steps(a, warm, np.zeros((20, 4), bool))
    normalise_steps(b, warm, np.zeros((20, 4), bool))
    b.begin()
    rewards = rng.standard_normal((30, 4)).astype(np.float32)
    dones = rng.random((30, 4)) < 0.1
    passed = normalise_steps(b, rewards, dones)
    assert passed.tobytes() == rewards.tobytes()  # unscaled while deferring
    assert np.asarray(b.ret_rms.var).tobytes() == np.asarray(a.ret_rms.var).tobytes()
    late = b.late(rewards, dones)  # the real rewards arrive: as if they had come step by step
    assert late.tobytes() == _step_by_step(a, rewards, dones).tobytes()
    assert _state(b) == _state(a)
