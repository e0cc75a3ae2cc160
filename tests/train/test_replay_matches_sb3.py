"""The collector's replay fills PPO's buffer as stable-baselines3's own ``collect_rollouts`` does.

Both loops run on the same policy (the same initial weights) and on identically seeded envs.
The two differ by design in where the actions' noise comes from (each env's own numpy stream
here, torch's generator there), so the stable-baselines3 side is made to draw its noise from the
same streams; everything else on that side is SB3's own code: its normaliser's step-by-step
reward statistics, episode starts, the truncation bootstrap with the policy's own values, and
the advantages and returns.  Observations are not normalised here because the collector
normalises a rollout with its start's statistics on purpose (see ``arcs.train.collector``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from arcs.config import PPOConfig
from arcs.train.attacker_env import EnvSpec
from arcs.train.collector import PolicySnapshot, SnapshotPPO
from arcs.train.ppo import make_vec_env, normalise


def _streams(seed: int, n: int) -> list[np.random.Generator]:
    # the streams SnapshotPPO._streams makes at step 0
    return [np.random.default_rng(np.random.SeedSequence([seed, 0, i])) for i in range(n)]


def _sb3_with_streams(model: PPO, seed: int, n: int) -> None:
    """Make SB3's policy take the actions the collector would draw from its streams; their values and
    log-probabilities, and everything after, are SB3's and torch's own."""
    rngs = _streams(seed, n)
    policy = model.policy

    def forward(obs, deterministic=False):
        snap = PolicySnapshot.of(policy, None)
        assert snap is not None
        actions, _, _ = snap.act_rows(obs.numpy(), rngs)
        actions = torch.as_tensor(actions)
        values, log_prob, _ = policy.evaluate_actions(obs, actions)
        return actions, values, log_prob

    policy.forward = forward  # type: ignore[method-assign]


def _fill(cls: type[PPO], venv: VecEnv, seed: int, n_steps: int, state: dict | None) -> PPO:
    model = cls("MlpPolicy", venv, n_steps=n_steps, batch_size=n_steps, n_epochs=1, seed=seed, device="cpu",
                gamma=0.99, gae_lambda=0.95)
    if state is not None:
        model.policy.load_state_dict(state)
    with torch.no_grad():
        model.policy.log_std.fill_(-0.5)
    if cls is PPO:
        _sb3_with_streams(model, seed, venv.num_envs)
    _, callback = model._setup_learn(n_steps * venv.num_envs, None)
    callback.on_training_start(locals(), globals())
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, n_steps)
    return model


def _compare(ours: PPO, sb3: PPO) -> None:
    a, b = ours.rollout_buffer, sb3.rollout_buffer
    np.testing.assert_array_equal(a.observations, b.observations)
    np.testing.assert_array_equal(a.actions, b.actions)
    np.testing.assert_array_equal(a.episode_starts, b.episode_starts)
    # rewards: the normaliser's scaled rewards plus gamma * V(terminal obs) where an episode was truncated
    np.testing.assert_allclose(a.rewards, b.rewards, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(a.values, b.values, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(a.log_probs, b.log_probs, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(a.advantages, b.advantages, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(a.returns, b.returns, rtol=1e-4, atol=1e-4)
    assert ours.num_timesteps == sb3.num_timesteps
    va, vb = ours.get_env(), sb3.get_env()
    np.testing.assert_allclose(va.ret_rms.var, vb.ret_rms.var, rtol=1e-9)
    assert va.ret_rms.count == vb.ret_rms.count


def test_truncated_episodes_are_bootstrapped_as_sb3_does():
    """Pendulum's 200-step limit truncates: the bootstrap term is SB3's gamma * V(terminal obs)."""
    n, seed, steps = 3, 5, 256

    def venv() -> VecNormalize:
        v = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n), norm_obs=False, gamma=0.99)
        v.seed(0)
        return v

    ours = _fill(SnapshotPPO, venv(), seed, steps, None)
    sb3 = _fill(PPO, venv(), seed, steps, ours.policy.state_dict())
    starts = ours.rollout_buffer.episode_starts
    assert starts[1:].sum() == n  # every env was truncated once, at step 200
    _compare(ours, sb3)


@pytest.mark.parametrize("game", ["pass2d", "sumo2d"])
def test_the_attacker_envs_rollout_is_sb3s_rollout(game):
    """The project's own attacker envs (victim inside, episodes ending by the game's rules)."""
    ppo = PPOConfig(n_envs=4, n_steps=300, vec_env="dummy", norm_obs=False)
    spec = EnvSpec(game=game, victim=None, reward="guo")

    def venv() -> VecNormalize:
        return normalise(make_vec_env(spec, ppo, seed=3), ppo)

    ours = _fill(SnapshotPPO, venv(), 3, ppo.n_steps, None)
    sb3 = _fill(PPO, venv(), 3, ppo.n_steps, ours.policy.state_dict())
    assert ours.rollout_buffer.episode_starts[1:].sum() >= 1  # episodes ended inside the rollout
    _compare(ours, sb3)


def test_the_comparison_can_fail():
    """A replay that mis-stores the episode starts is caught (the check is not vacuous)."""
    ppo = PPOConfig(n_envs=2, n_steps=300, vec_env="dummy", norm_obs=False)
    spec = EnvSpec(game="pass2d", victim=None, reward="guo")
    ours = _fill(SnapshotPPO, normalise(make_vec_env(spec, ppo, seed=1), ppo), 1, ppo.n_steps, None)
    sb3 = _fill(PPO, normalise(make_vec_env(spec, ppo, seed=1), ppo), 1, ppo.n_steps, ours.policy.state_dict())
    ours.rollout_buffer.episode_starts[:] = np.roll(ours.rollout_buffer.episode_starts, 1, axis=0)
    with pytest.raises(AssertionError):
        _compare(ours, sb3)
    assert PolicySnapshot.of(ours.policy, ours.get_env()) is not None
