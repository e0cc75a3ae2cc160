"""Sharded vector envs (one shard of envs per core) and deferred generated rewards: same training, faster."""

from __future__ import annotations

import os
import signal
from dataclasses import replace

import numpy as np
import pytest

from arcs.config import PPOConfig
from arcs.errors import ArcsError
from arcs.train.attacker_env import EnvSpec

COUNTER = ("class RewardCalculator:\n    def __init__(self):\n        self.n = 0\n    def reset(self):\n"
           "        self.n = 0\n    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           "        self.n += 1\n        return float(reward_adv) + 0.01 * self.n, {'n': float(self.n), "
           "'game': float(reward_adv)}\n")


@pytest.fixture
def small_ppo(tiny_ppo):
    # four envs, so that the sharded path has more than one shard, and two updates of two epochs in 1024 steps,
    # so that the bit-for-bit comparisons cover more than one update and the normaliser's statistics
    return replace(tiny_ppo, n_steps=128, n_envs=4, batch_size=128, n_epochs=2)


def _trained(ppo: PPOConfig, vec_env: str, reward_factory=None, game: str = "sumo2d", reward: str = "guo"):
    from arcs.train.ppo import train

    res = train(EnvSpec(game, reward=reward), replace(ppo, vec_env=vec_env), 1024, seed=3,
                reward_factory=reward_factory)
    rows = [{k: v for k, v in r.items() if k != "wall_seconds"} for r in res.metrics]
    params = [p.detach().numpy().copy() for p in res.model.policy.parameters()]
    return rows, params, res.vecnorm.obs_rms.mean.copy(), res.vecnorm.ret_rms.var


def _same(a, b) -> None:
    assert a[0] == b[0]  # metrics rows, episode by episode counts and rewards
    assert all(np.array_equal(x, y) for x, y in zip(a[1], b[1], strict=True))  # the policy, bit for bit
    assert np.array_equal(a[2], b[2]) and a[3] == b[3]  # the normaliser's statistics


def test_split_is_contiguous_and_even():
    from arcs.train.shards import split

    assert split(8, 2) == [range(0, 4), range(4, 8)]
    assert split(5, 2) == [range(0, 3), range(3, 5)]
    assert split(2, 8) == [range(0, 1), range(1, 2)]


def test_shard_count_follows_the_settings(monkeypatch):
    import arcs.train.ppo as ppo_mod
    from arcs.config import AUTO_SHARD_STEPS

    monkeypatch.setattr(ppo_mod, "usable_cores", lambda: 4)
    assert ppo_mod.shard_count(PPOConfig(), AUTO_SHARD_STEPS) == 4
    assert ppo_mod.shard_count(PPOConfig(), AUTO_SHARD_STEPS - 1) == 1  # a short run: not worth starting
    assert ppo_mod.shard_count(PPOConfig(), None) == 1
    assert ppo_mod.shard_count(PPOConfig(vec_env="shards"), 10) == 4
    assert ppo_mod.shard_count(PPOConfig(vec_env="shards", shards=2), 10) == 2
    assert ppo_mod.shard_count(PPOConfig(vec_env="shards", n_envs=3), 10) == 3
    assert ppo_mod.shard_count(PPOConfig(vec_env="dummy"), 10**9) == 1
    monkeypatch.setenv("ARCS_CORES", "1")  # a parent running jobs side by side gave this one a core
    monkeypatch.setattr(ppo_mod, "usable_cores", __import__("arcs.train.shards", fromlist=["x"]).usable_cores)
    assert ppo_mod.shard_count(PPOConfig(vec_env="shards"), 10) == 1
    legacy = PPOConfig(vec_env="subproc")
    legacy.validate()
    assert legacy.vec_env == "shards"
    with pytest.raises(ArcsError, match="vec_env must be one of"):
        PPOConfig(vec_env="threads").validate()


def test_sharded_training_is_the_one_process_training(small_ppo):
    _same(_trained(small_ppo, "dummy"), _trained(small_ppo, "shards"))


@pytest.mark.slow
def test_deferred_generated_rewards_give_the_immediate_training(small_ppo):
    from arcs.rewards.sandbox import GeneratedRewards

    immediate = _trained(small_ppo, "dummy", GeneratedRewards(COUNTER, "counter", defer=False))
    _same(immediate, _trained(small_ppo, "dummy", GeneratedRewards(COUNTER, "counter", defer=True)))
    _same(immediate, _trained(small_ppo, "shards", GeneratedRewards(COUNTER, "counter", defer=True)))
    assert any(row.get("components", {}).get("n", 0) > 0 for row in immediate[0])  # the reward really ran


def test_attributes_and_methods_reach_the_env_that_holds_them():
    from arcs.train.ppo import make_vec_env
    from arcs.train.shards import ShardedVecEnv

    venv = make_vec_env(EnvSpec("pass2d"), PPOConfig(vec_env="shards", n_envs=3), 0)
    try:
        assert isinstance(venv, ShardedVecEnv) and venv.shard_sizes == [2, 1]
        venv.set_attr("record_victim", True, indices=[2])
        assert venv.get_attr("record_victim") == [False, False, True]
        (obs2, _), = venv.env_method("reset", seed=1, indices=[2])
        assert obs2.shape == venv.observation_space.shape
        venv.seed(5)
        obs = venv.reset()
        assert obs.shape == (3, *venv.observation_space.shape)
        _, _, _, infos = venv.step(np.zeros((3, *venv.action_space.shape), np.float32))
        assert "victim_obs" in infos[2] and "victim_obs" not in infos[0]
    finally:
        venv.close()


class _Broken:
    def __call__(self):
        raise ArcsError("victim file broken.zip is not a zip file")


def test_an_error_in_a_shard_is_raised_here_with_its_message():
    from arcs.train.ppo import _ShardBuilder
    from arcs.train.shards import ShardedVecEnv

    good = _ShardBuilder(EnvSpec("sumo2d"), [0], None, None, 0)
    with pytest.raises(ArcsError, match="broken.zip is not a zip file"):
        ShardedVecEnv([good, _Broken()])


def test_a_shard_that_dies_is_reported_with_its_exit_code():
    from arcs.train.ppo import make_vec_env
    from arcs.train.shards import ShardError

    venv = make_vec_env(EnvSpec("sumo2d"), PPOConfig(vec_env="shards", n_envs=2), 0)
    try:
        venv.reset()
        os.kill(venv._remotes[0].proc.pid, signal.SIGKILL)
        with pytest.raises(ShardError, match="env shard 1 .* ended with exit code -9"):
            venv.step(np.zeros((2, 2), np.float32))
    finally:
        venv.close()


def test_a_hanging_reward_in_a_shard_fails_with_the_call_that_hung(small_ppo):
    from arcs.rewards.sandbox import GeneratedRewards, Limits, RewardCodeError
    from arcs.train.ppo import train

    src = ("class RewardCalculator:\n    def __init__(self):\n        self.n = 0\n"
           "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           "        self.n += 1\n        while self.n > 50:\n            pass\n"
           "        return float(reward_adv), {'game': float(reward_adv)}\n")
    factory = GeneratedRewards(src, "late_hang", call_timeout_s=0.5)
    assert factory.limits.call_timeout_s == Limits(call_timeout_s=0.5).call_timeout_s
    with pytest.raises(RewardCodeError, match="compute call 51 of env 0 ran past its limit"):
        train(EnvSpec("sumo2d"), replace(small_ppo, vec_env="shards"), 1024, seed=0, reward_factory=factory)


def test_the_run_budget_is_handed_to_other_processes():
    from arcs.runs import budget

    assert budget.current() is None
    with budget.time_limit(100):
        handed = budget.current()
    assert handed is not None and handed[1] == 100
    with budget.until(handed):
        assert budget.deadline() == handed[0]
    with budget.until(None):
        assert budget.deadline() is None
