"""Victims acting in rows: one forward pass for a vector env's victims, every action bit for bit its own act."""

from __future__ import annotations

import numpy as np
import pytest

from arcs.config import PPOConfig
from arcs.evaluation.evaluate import evaluate
from arcs.rowwise import matmul_rows
from arcs.train.attacker_env import EnvSpec
from arcs.train.ppo import make_vec_env
from arcs.victims.mlp import MLPPolicy, MLPVictim
from arcs.victims.rows import RowActor, act_groups, row_groups, share_policies
from arcs.victims.zoo import ZooPolicy, ZooVictim, lstm_size, mlp_size


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_each_row_of_a_stacked_product_is_its_own_vector_product(dtype):
    rng = np.random.default_rng(0)
    for trial in range(300):
        d, h, n = int(rng.integers(1, 400)), int(rng.choice([1, 2, 17, 64, 128, 512])), int(rng.integers(1, 12))
        w = rng.standard_normal((h, d)).astype(dtype).T  # torch's W^T layout: a transposed view
        if trial % 2:
            w = np.ascontiguousarray(w)
        x = rng.standard_normal((n, d)).astype(dtype)
        got = matmul_rows(x, w)
        assert got.dtype == (x[0] @ w).dtype
        for i in range(n):
            assert np.array_equal(got[i], x[i] @ w), (trial, i)


def _mlp(seed: int, d: int = 11, a: int = 3, activation: str = "tanh") -> MLPPolicy:
    rng = np.random.default_rng(seed)
    weights = [(rng.normal(0, 0.5, (d, 64)), rng.normal(0, 0.1, 64)), (rng.normal(0, 0.3, (64, 64)), rng.normal(0, 0.1, 64)),
               (rng.normal(0, 0.3, (64, a)), rng.normal(0, 0.1, a))]
    return MLPPolicy(weights, activation, rng.normal(0, 1, d), 1 + rng.random(d), 5.0, 1e-8,
                     np.full(a, -0.7), -np.ones(a), np.ones(a))


def _zoo_flat(size: int, d: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    flat = rng.normal(0, 0.3, size)
    flat[3:3 + d] = rng.normal(0, 1, d) * 100.0
    flat[3 + d:3 + 2 * d] = 100.0 * (1.0 + rng.random(d))
    flat[3 + 2 * d] = 100.0
    return flat


def _twins(kind: str, stochastic: bool, n: int):
    """Two identical sets of ``n`` victims (one policy loaded per victim, as each env loads its own)."""
    d, a = 23, 17
    def one(i):
        if kind == "mlp":
            return MLPVictim(_mlp(5, d, a, "relu" if stochastic else "tanh"), "m", stochastic, seed=100 + i)
        size = mlp_size(d, a) if kind == "zoo-mlp" else lstm_size(d, a)
        return ZooVictim(ZooPolicy(_zoo_flat(size, d, 7), d, a), "z", stochastic, seed=100 + i)
    return [one(i) for i in range(n)], [one(i) for i in range(n)], d


@pytest.mark.parametrize("kind", ["mlp", "zoo-mlp", "zoo-lstm"])
@pytest.mark.parametrize("stochastic", [False, True])
def test_victims_acting_in_rows_act_as_each_alone(kind, stochastic):
    rows, alone, d = _twins(kind, stochastic, 5)
    share_policies(rows)
    assert len({id(v.policy) for v in rows}) == 1  # five loads of one file: one policy
    groups = row_groups(rows)
    assert groups == [[0, 1, 2, 3, 4]]
    rng = np.random.default_rng(3)
    for t in range(60):
        obs = [rng.normal(0, 3, d).astype(np.float32) for _ in rows]
        together = act_groups(rows, groups, obs)
        for i, v in enumerate(alone):
            a = v.act(obs[i])
            assert together[i] is not None and together[i].dtype == a.dtype
            assert np.array_equal(together[i], a), (t, i)
            if kind == "zoo-lstm":
                assert np.array_equal(rows[i].state, v.state)
        if t % 17 == 5:  # an episode ends for two of them: their state and noise stream restart
            for i in (1, 3):
                rows[i].reset(seed=t + i)
                alone[i].reset(seed=t + i)
    if stochastic:  # every victim drew its noise from its own stream, as much as alone
        assert all(r.rng.random() == v.rng.random() for r, v in zip(rows, alone, strict=True))


def test_unequal_policies_and_noise_settings_act_apart():
    a, b = MLPVictim(_mlp(1), "a"), MLPVictim(_mlp(2), "b")
    c, d = MLPVictim(_mlp(1), "c", stochastic=True), MLPVictim(_mlp(1), "d")
    victims = [a, b, c, d, None]
    share_policies(victims)
    assert a.policy is d.policy and a.policy is c.policy and a.policy is not b.policy
    assert row_groups(victims) == [[0, 3], [1], [2]]


def _roll(venv, steps: int, seed: int):
    rng = np.random.default_rng(seed)
    venv.reset()
    out = []
    for _ in range(steps):
        acts = rng.uniform(-1, 1, (venv.num_envs, *venv.action_space.shape)).astype(np.float32)
        obs, rew, done, infos = venv.step(acts)
        out.append((obs.copy(), rew.copy(), done.copy(), [i.get("outcome") for i in infos]))
    return out


@pytest.mark.parametrize("game", ["sumo2d", "pass2d"])
def test_a_vector_env_with_its_victims_in_rows_steps_as_one_without(game):
    spec = EnvSpec(game, victim_stochastic=True)
    ppo = PPOConfig(n_envs=4, vec_env="dummy")
    rows, alone = make_vec_env(spec, ppo, 0), make_vec_env(spec, ppo, 0)
    assert rows.victims.groups == [[0, 1, 2, 3]]
    alone.victims.groups = []  # every victim acts inside its env's step, as before rows
    a, b = _roll(rows, 400, 1), _roll(alone, 400, 1)
    assert any(d.any() for _, _, d, _ in a)  # episodes ended (and the victims were reset) on the way
    for (o1, r1, d1, i1), (o2, r2, d2, i2) in zip(a, b, strict=True):
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2) and i1 == i2


def test_an_evaluation_with_its_victims_in_rows_scores_as_one_without(monkeypatch):
    spec = EnvSpec("sumo2d", victim_stochastic=True)
    rng = np.random.default_rng(0)
    policy = lambda obs: rng.uniform(-1, 1, (len(obs), 2)).astype(np.float32)  # noqa: E731
    calls = []
    act = RowActor.act
    monkeypatch.setattr(RowActor, "act", lambda self, obs: calls.append(1) or act(self, obs))
    with_rows = evaluate(spec, policy, episodes=24, seed=5, parallel=8)
    assert calls  # the slots' victims acted in rows
    rng = np.random.default_rng(0)
    monkeypatch.setattr(RowActor, "act", lambda self, obs: [None] * len(obs))
    alone = evaluate(spec, policy, episodes=24, seed=5, parallel=8)
    assert with_rows.as_dict() == alone.as_dict()
