"""Rollouts collected where the envs live: the numpy copy of the policy is the policy, the buffer is SB3's."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from arcs.train.collector import PolicySnapshot, SnapshotPPO, collect


def _model(env_id: str, n_envs: int = 3, **kwargs) -> tuple[SnapshotPPO, VecNormalize]:
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(env_id)] * n_envs), gamma=0.99)
    venv.seed(0)
    model = SnapshotPPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu", **kwargs)
    return model, venv


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])  # a Gaussian and a categorical head
def test_the_snapshot_computes_what_the_policy_computes(env_id):
    model, venv = _model(env_id)
    venv.reset()
    for _ in range(20):  # statistics away from their start
        venv.step(np.stack([venv.action_space.sample() for _ in range(venv.num_envs)]))
    snap = PolicySnapshot.of(model.policy, venv)
    assert snap is not None
    raw = venv.get_original_obs()
    obs_n = snap.normalise(raw)
    np.testing.assert_allclose(obs_n, venv.normalize_obs(raw), rtol=1e-6)
    rng = np.random.default_rng(0)
    acts, logps, values = zip(*(snap.act(o, rng) for o in obs_n), strict=True)
    with torch.no_grad():
        t_obs = torch.as_tensor(obs_n, dtype=torch.float32)
        t_vals, t_logp, _ = model.policy.evaluate_actions(t_obs, torch.as_tensor(np.stack(acts)))
    np.testing.assert_allclose(values, t_vals.numpy().ravel(), atol=1e-5)
    np.testing.assert_allclose(logps, t_logp.numpy(), atol=1e-4)


def test_the_samples_follow_the_policys_distribution():
    model, venv = _model("Pendulum-v1")
    obs = venv.reset()
    snap = PolicySnapshot.of(model.policy, venv)
    rng = np.random.default_rng(1)
    draws = np.stack([snap.act(snap.normalise(venv.get_original_obs()[0]), rng)[0] for _ in range(4000)])
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(obs[:1], dtype=torch.float32)).distribution
    assert abs(draws.mean() - float(dist.mean)) < 0.05
    assert abs(draws.std() - float(dist.stddev)) < 0.05


class _Spy(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.steps = 0
        self.locals_seen: set[str] = set()

    def _on_step(self) -> bool:
        self.steps += 1
        self.locals_seen |= set(self.locals)
        return True


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_a_rollout_fills_the_buffer_as_the_policy_would(env_id):
    model, venv = _model(env_id)
    spy = _Spy()
    model.learn(64 * venv.num_envs, callback=spy)  # one rollout (and one update, after which we look)
    buf = model.rollout_buffer
    assert buf.full and spy.steps == 64
    assert {"new_obs", "rewards", "dones", "infos", "actions", "values", "log_probs"} <= spy.locals_seen
    assert model.num_timesteps == 64 * venv.num_envs
    # the log-probabilities and values stored are those of the policy that acted (before its update)
    assert np.isfinite(buf.log_probs).all() and np.isfinite(buf.values).all()
    assert np.abs(buf.observations).max() <= venv.clip_obs
    # the normaliser saw every observation of the rollout: reset + 64 steps of every env
    assert venv.obs_rms.count == pytest.approx(1e-4 + venv.num_envs * 65)


def test_a_policy_it_cannot_copy_trains_with_sb3s_own_loop(monkeypatch):
    model, venv = _model("Pendulum-v1", use_sde=True)
    assert PolicySnapshot.of(model.policy, venv) is None
    calls = []
    monkeypatch.setattr("arcs.train.collector.collect", lambda *a, **k: calls.append(1))
    model.learn(128 * venv.num_envs)
    assert not calls and model.num_timesteps >= 128 * venv.num_envs


def test_each_envs_actions_come_from_its_own_stream():
    model, venv = _model("CartPole-v1", n_envs=2)
    venv.reset()
    snap = PolicySnapshot.of(model.policy, venv)
    obs0 = venv.get_original_obs()

    def run(order):
        env = DummyVecEnv([lambda: gym.make("CartPole-v1")] * 2)
        env.seed(0)
        first = env.reset()
        streams = [np.random.default_rng(s) for s in order]
        return collect(env, snap, first, streams, 30), first

    a, first = run([10, 20])
    b, _ = run([10, 20])
    assert np.array_equal(a.actions, b.actions) and np.array_equal(a.rewards, b.rewards)
    c, _ = run([10, 99])  # another stream for env 1 only
    assert np.array_equal(a.actions[:, 0], c.actions[:, 0])
    assert not np.array_equal(a.actions[:, 1], c.actions[:, 1])
    assert obs0.shape == first.shape


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])  # a Gaussian and a categorical head
def test_acting_in_rows_is_acting_env_by_env_bit_for_bit(env_id):
    model, venv = _model(env_id, n_envs=5)
    venv.reset()
    for _ in range(10):
        venv.step(np.stack([venv.action_space.sample() for _ in range(venv.num_envs)]))
    snap = PolicySnapshot.of(model.policy, venv)
    assert snap is not None
    obs_n = snap.normalise(np.random.default_rng(0).normal(0, 2, (5, *venv.observation_space.shape)))
    streams = lambda: [np.random.default_rng(i) for i in range(5)]  # noqa: E731
    rows_rngs, alone_rngs = streams(), streams()
    for _ in range(30):
        acts, logps, values = snap.act_rows(obs_n, rows_rngs)
        for i in range(5):
            a, lp, v = snap.act(obs_n[i], alone_rngs[i])
            assert np.array_equal(acts[i], a) and logps[i] == lp and values[i] == v
            assert values[i] == snap.value(obs_n[i])
        obs_n = obs_n[::-1].copy()
    assert np.array_equal(snap.values(obs_n), [snap.value(o) for o in obs_n])
