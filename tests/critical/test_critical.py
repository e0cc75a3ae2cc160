from dataclasses import replace

import numpy as np
import pytest

from arcs.attackers import resolve_attacker
from arcs.config import PPOConfig
from arcs.critical import DualState, dg_dn, g1, g2, train_mask, validate_perturbation
from arcs.critical.settings import MaskSettings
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
    duals = DualState(c1=40, c2=20, normalised=False, nu_max=None)  # Theorem 2 in raw units
    duals.update(50)  # N above C1 raises nu1
    assert duals.nu1 == pytest.approx(50.0) and duals.nu2 == 0.0
    duals.update(30)  # inside: nu1 falls back
    assert duals.nu1 == 0.0
    duals.update(10)  # N below C2 raises nu2
    assert duals.nu2 == pytest.approx(50.0) and duals.nu1 == 0.0
    assert len(duals.history) == 3
    with pytest.raises(ValueError):
        DualState(c1=5, c2=10)


def test_normalised_penalty_is_theorem_2_on_n_over_c1_with_bounded_duals():
    d = DualState(c1=40, c2=20)  # default: in units of C1, duals in [0, 1]
    d.update(50)  # 5 * (50 / 40 - 1) = 1.25, bounded to 1
    assert d.nu1 == 1.0 and d.nu2 == 0.0
    # marginal cost of a perturbed step: (nu1 + d1 (N/C1 - 1)) / C1
    assert d.marginal_cost(48) == pytest.approx((1.0 + 5 * (48 / 40 - 1)) / 40)
    assert d.penalty(48) == pytest.approx(g1(1.0, 48 / 40, 1.0, 5.0))
    d.update(30)  # inside the bounds: nu1 falls back to 0 (5 * (30/40 - 1) = -1.25)
    assert d.nu1 == 0.0 and d.marginal_cost(30) == 0.0
    d.update(10)  # below C2: nu2 = 5 * (20 - 10) / 40 = 1.25, bounded to 1
    assert d.nu2 == 1.0 and d.marginal_cost(10) < 0
    again = DualState.from_dict(d.to_dict())
    assert (again.nu1, again.nu2, again.history) == (d.nu1, d.nu2, d.history)


@pytest.fixture
def mask_ppo(tiny_ppo):
    # the mask learns from one outcome per episode: whole 240-step rollouts per batch, four epochs and a
    # higher learning rate let N move within the few dozen updates these tests run
    return replace(tiny_ppo, n_steps=240, batch_size=240, n_epochs=4, learning_rate=3e-3)


# The zero runner never reaches the goal, whatever is perturbed: only the penalties shape N.
NO_OUTCOME_EFFECT = EnvSpec("pass2d", victim="zero")


def _zero_attacker(obs):
    return np.zeros(2, dtype=np.float32)


MASK = MaskSettings(n_steps=240)


@pytest.mark.slow
def test_mask_training_with_too_many_perturbations_raises_nu1_and_lowers_n(mask_ppo):
    duals = DualState(c1=10, c2=5)
    res = train_mask(NO_OUTCOME_EFFECT, _zero_attacker, duals, mask_ppo, MASK, seed=0, init_perturb_prob=0.5,
                     updates=60)
    ns = [r["mean_n"] for r in res.rows if "mean_n" in r]
    assert ns[0] > 40  # started far above C1 = 10
    assert max(h["nu1"] for h in duals.history) > 0
    assert np.mean(ns[-3:]) < 0.5 * ns[0]


@pytest.mark.slow
def test_mask_training_with_too_few_perturbations_raises_nu2_and_n(mask_ppo):
    duals = DualState(c1=40, c2=30)
    res = train_mask(NO_OUTCOME_EFFECT, _zero_attacker, duals, mask_ppo, MASK, seed=1, init_perturb_prob=0.01,
                     updates=40)
    ns = [r["mean_n"] for r in res.rows if "mean_n" in r]
    assert ns[0] < 10  # started far below C2 = 30
    assert max(h["nu2"] for h in duals.history) > 0
    assert np.mean(ns[-3:]) > 2 * ns[0]


def test_validation_matches_random_to_the_critical_count_in_every_episode(mask_ppo):
    spec = EnvSpec("pass2d")
    duals = DualState(c1=10, c2=5)
    res = train_mask(spec, _zero_attacker, duals, mask_ppo, MASK, seed=0, updates=1)
    table = validate_perturbation(spec, _zero_attacker, res.policy, episodes=12, seed=5, doses=[0, 5, 10])
    assert table["none"]["mean_perturbed_steps"] == 0
    assert table["critical"]["mean_perturbed_steps"] > 0
    # per episode the random condition perturbs exactly the critical episode's count (all of them happen:
    # the zero blocker never ends an episode early)
    assert table["random"]["mean_perturbed_steps"] == pytest.approx(table["critical"]["mean_perturbed_steps"])
    for k in ("none", "random", "critical"):
        iv = table[k]["victim_failure_rate"]
        assert 0 <= iv["low"] <= iv["value"] <= iv["high"] <= 1 and table[k]["episodes"] == 12
    rows = table["dose_response"]
    assert [r["n"] for r in rows] == [0, 5, 10]
    for r in rows[1:]:
        assert 0 < r["critical"]["mean_perturbed_steps"] <= r["n"]
        assert r["random"]["mean_perturbed_steps"] == pytest.approx(r["critical"]["mean_perturbed_steps"])


def test_validation_is_the_same_on_one_process_or_several(mask_ppo):
    """Every episode is seeded by its own seed (the sampling attacker reseeded too), so spreading the
    episodes over forked workers changes nothing, doses included."""
    spec = EnvSpec("pass2d")
    res = train_mask(spec, _zero_attacker, DualState(c1=10, c2=5), mask_ppo, MASK, seed=0, updates=1)
    tables = [validate_perturbation(spec, resolve_attacker("random", spec.make_game(), seed=3).single, res.policy,
                                    episodes=20, seed=7, doses=[0, 4, 8], workers=w) for w in (1, 2, 3)]
    assert tables[0] == tables[1] == tables[2]
    assert [r["n"] for r in tables[0]["dose_response"]] == [0, 4, 8]


def test_a_converged_mask_stops_before_its_budget(mask_ppo):
    # the zero runner never finishes: failure is 1.0 whatever the mask does, so it saturates at once
    duals = DualState(c1=10, c2=5)
    s = MaskSettings(n_steps=240, updates=40, min_updates=3, window=2)
    res = train_mask(NO_OUTCOME_EFFECT, _zero_attacker, duals, mask_ppo, s, seed=0)
    assert res.stopped == "saturated" and res.updates < 40


@pytest.mark.parametrize("spec", ["zero", "random", "scripted:tracker"])
def test_reference_attackers_by_name(spec):
    game = EnvSpec("pass2d").make_game()
    att = resolve_attacker(spec, game, seed=0)
    obs, _ = game.reset(seed=0)
    a = att.single(obs)
    assert a.shape == (2,) and np.all(np.abs(a) <= 1)
    assert att.batch(np.stack([obs, obs])).shape == (2, 2)


@pytest.mark.slow
def test_a_trained_mask_finds_the_critical_states_of_pass2d_against_the_tracker():
    """The issue's acceptance experiment at the default budget (about two minutes on one core)."""
    pytest.importorskip("stable_baselines3")
    spec = EnvSpec("pass2d")
    att = resolve_attacker("scripted:tracker", spec.make_game())
    game = spec.make_game()
    duals = DualState(c1=game.critical_defaults.c1, c2=game.critical_defaults.c2)
    res = train_mask(spec, att.single, duals, PPOConfig(), MaskSettings(), seed=1)
    table = validate_perturbation(spec, att.single, res.policy, episodes=200, seed=10_000)
    assert table["critical_beats_random"], table
