import numpy as np
import pytest

from arcs.config import PPOConfig
from arcs.critical import DualState, dg_dn, g1, g2, train_mask, validate
from arcs.train.attacker_env import EnvSpec


def test_penalties_vanish_inside_the_bounds_and_grow_outside():
    c1, c2, d = 40, 20, 5.0
    for n in (20, 30, 40):
        assert g1(0.0, n, c1, d) == 0.0 and g2(0.0, n, c2, d) == 0.0
    assert 0 < g1(0.0, 45, c1, d) < g1(0.0, 50, c1, d)  # above C1: grows with N
    assert 0 < g2(0.0, 15, c2, d) < g2(0.0, 10, c2, d)  # below C2: grows as N falls
    assert g1(0.0, 45, c1, d) == pytest.approx((d * 5) ** 2 / (2 * d))
    # with a positive dual the penalty is the augmented-Lagrangian form of Theorem 2
    assert g1(3.0, 42, c1, d) == pytest.approx(((3 + d * 2) ** 2 - 9) / (2 * d))
    assert g1(3.0, 30, c1, d) == pytest.approx(-9 / (2 * d))


def test_marginal_cost_pushes_n_into_the_bounds():
    c1, c2, d = 40, 20, 5.0
    assert dg_dn(0, 0, 50, c1, c2, d, d) > 0  # above C1 each perturbation costs: N is pushed down
    assert dg_dn(0, 0, 10, c1, c2, d, d) < 0  # below C2 each perturbation pays: N is pushed up
    assert dg_dn(0, 0, 30, c1, c2, d, d) == 0


def test_dual_updates_follow_the_constraint_violation():
    duals = DualState(c1=40, c2=20)
    duals.update(50)  # N above C1 raises nu1
    assert duals.nu1 == pytest.approx(50.0) and duals.nu2 == 0.0
    duals.update(30)  # inside: nu1 falls back
    assert duals.nu1 == 0.0
    duals.update(10)  # N below C2 raises nu2
    assert duals.nu2 == pytest.approx(50.0) and duals.nu1 == 0.0
    assert len(duals.history) == 3
    with pytest.raises(ValueError):
        DualState(c1=5, c2=10)


MASK_PPO = PPOConfig(n_envs=2, n_steps=240, batch_size=240, n_epochs=4, net_arch=[16], learning_rate=3e-3)
# The zero runner never reaches the goal, whatever is perturbed: only the penalties shape N.
NO_OUTCOME_EFFECT = EnvSpec("pass2d", victim="zero")


def _zero_attacker(obs):
    return np.zeros(2, dtype=np.float32)


def test_mask_training_with_too_many_perturbations_raises_nu1_and_lowers_n():
    duals = DualState(c1=10, c2=5)
    res = train_mask(NO_OUTCOME_EFFECT, _zero_attacker, 9600, duals, MASK_PPO, seed=0, init_perturb_prob=0.5)
    ns = [r["mean_n"] for r in res.rows if "mean_n" in r]
    assert ns[0] > 40  # started far above C1 = 10
    assert max(h["nu1"] for h in duals.history) > 0
    assert np.mean(ns[-3:]) < 0.5 * ns[0]


def test_mask_training_with_too_few_perturbations_raises_nu2_and_n():
    duals = DualState(c1=40, c2=30)
    res = train_mask(NO_OUTCOME_EFFECT, _zero_attacker, 9600, duals, MASK_PPO, seed=1, init_perturb_prob=0.01)
    ns = [r["mean_n"] for r in res.rows if "mean_n" in r]
    assert ns[0] < 10  # started far below C2 = 30
    assert max(h["nu2"] for h in duals.history) > 0
    assert np.mean(ns[-3:]) > 2 * ns[0]


def test_validation_reports_three_conditions_with_matched_counts():
    spec = EnvSpec("pass2d")
    duals = DualState(c1=10, c2=5)
    res = train_mask(spec, _zero_attacker, 480, duals, MASK_PPO, seed=0)
    table = validate(spec, _zero_attacker, res.policy, episodes=12, seed=5)
    assert table["none"]["mean_perturbed_steps"] == 0
    assert table["critical"]["mean_perturbed_steps"] > 0
    assert abs(table["random"]["mean_perturbed_steps"] - table["critical"]["mean_perturbed_steps"]) < 4
    for k in ("none", "random", "critical"):
        iv = table[k]["victim_failure_rate"]
        assert 0 <= iv["low"] <= iv["value"] <= iv["high"] <= 1 and table[k]["episodes"] == 12
