"""The gate before fine-tuning (the mask is used only where it finds fragile states) and the taken R_ft."""

import dataclasses
import json
from types import SimpleNamespace

import numpy as np
import pytest

from arcs.config import AttackConfig
from arcs.finetune import AuxiliaryModels
from arcs.finetune.callback import CriticalStateCallback
from arcs.methods.attack import run_attack
from arcs.methods.cs.phases import Gate
from arcs.train.attacker_env import EnvSpec


def _validation(critical: float, none: float) -> dict:
    rate = lambda v: {"victim_failure_rate": {"value": v, "low": v, "high": v}}  # noqa: E731
    return {"critical": rate(critical), "none": rate(none), "random": rate(none)}


def test_the_gate_opens_only_at_the_margin_above_no_perturbation():
    assert Gate(_validation(0.30, 0.20), 0.1).open  # exactly at none + margin
    closed = Gate(_validation(0.29, 0.20), 0.1)
    assert not closed.open and "gate closed" in closed.message() and "0.290" in closed.message()
    assert "plain training" in closed.message()
    assert Gate(_validation(0.0, 0.5), None).open and "no gate" in Gate(_validation(0.0, 0.5), None).message()
    assert Gate(_validation(0.1, 0.5), -1.0).open
    d = closed.as_dict()
    assert d == {"open": False, "margin": 0.1, "critical": 0.29, "none": 0.2, "message": closed.message()}


def _cfg(tiny_ppo, **extra):
    ppo = dataclasses.replace(tiny_ppo, n_steps=128, batch_size=128)
    return AttackConfig(game="pass2d", method="baseline2cs", steps=512, seed=0, eval_episodes=8, ppo=ppo,
                        extra={"finetune_steps": 512, "mask_updates": 2, "mask_min_updates": 1,
                               "mask_refit_updates": 1, "mask_n_steps": 64, "warm_start_epochs": 1,
                               "validation_episodes": 6, "validation_doses": False, **extra})


@pytest.mark.slow
def test_a_closed_gate_fine_tunes_plain_and_says_so(tmp_path, tiny_ppo):
    # a margin of 1: perturbation would have to turn every episode into a failure
    folder, summary = run_attack(_cfg(tiny_ppo, gate_margin=1.0), tmp_path / "run")
    g = summary["gate"]
    assert g["open"] is False and g["margin"] == 1.0
    assert g["critical"] == summary["perturbation_validation_pre"]["critical"]["victim_failure_rate"]["value"]
    assert folder.read("mask/validation.json") == summary["perturbation_validation_pre"]
    # the CS attacker is the plain continuation's, and scores the same
    for name in ("attacker.zip", "vecnormalize.pkl"):
        assert (folder.path / "cs" / name).read_bytes() == (folder.path / "plain" / name).read_bytes()
    assert summary["cs_minus_plain"] == 0.0 and summary["refits"] == 0
    assert not (folder.path / "cs" / "mask_refits.jsonl").exists()
    report = (folder.path / "report.md").read_text()
    assert "gate closed" in report and "The gate was closed" in report
    assert "gate closed" in folder.read("cs/done.json")["schedule"]
    _, again = run_attack(_cfg(tiny_ppo, gate_margin=1.0), tmp_path / "run", resume=True)
    assert again == summary


@pytest.mark.slow
def test_an_open_gate_fine_tunes_with_the_taken_rft(tmp_path, tiny_ppo):
    folder, summary = run_attack(_cfg(tiny_ppo, gate_margin=-1.0, rft="taken", lam=1.0), tmp_path / "run")
    assert summary["gate"]["open"] is True and summary["rft"] == "taken"
    rows = folder.read("cs/finetune.json")
    assert rows and all(np.isfinite(r["r_ft_mean"]) for r in rows if "r_ft_mean" in r)
    assert any("r_ft_mean" in r for r in rows) and summary["refits"] >= 1
    assert (folder.path / "cs" / "attacker.zip").read_bytes() != (folder.path / "plain" / "attacker.zip").read_bytes()
    assert "gate open" in (folder.path / "report.md").read_text()
    metrics = [json.loads(line) for line in (folder.path / "cs" / "metrics.jsonl").read_text().splitlines()]
    assert any("action_effect_act" in r for r in metrics)


def test_the_taken_rft_pays_the_action_taken_not_the_state():
    """Two rollouts through the same states with different attacker actions get different R_ft: the
    mean-action forms give both the same."""
    game = EnvSpec("pass2d").make_game()
    models = AuxiliaryModels(19, game.victim_action_space, game.attacker_action_space, seed=0)
    rng = np.random.default_rng(0)
    T, E = 6, 2
    vo, vn = rng.normal(size=(T, E, 19)), rng.normal(size=(T, E, 19))
    va = rng.uniform(-1, 1, size=(T, E, 2))
    models.fit(vo.reshape(T * E, 19), va.reshape(T * E, 2), rng.uniform(-1, 1, (T * E, 2)), vn.reshape(T * E, 19),
               epochs=2)
    done = np.zeros((T, E), dtype=bool)
    attacker_obs = rng.normal(size=(T, E, 19)).astype(np.float32)
    cb = CriticalStateCallback(models, lambda o: np.full(len(o), 0.5), form="taken",
                               neutral_action=np.zeros(2, dtype=np.float32))
    cb.model = SimpleNamespace(gamma=0.99)
    a1, a2 = rng.uniform(-1, 1, (T, E, 2)).astype(np.float32), rng.uniform(-1, 1, (T, E, 2)).astype(np.float32)
    r1, parts = cb._fine_tune_reward(vo, va, vn, done, attacker_obs, a1)
    r2, _ = cb._fine_tune_reward(vo, va, vn, done, attacker_obs, a2)
    assert parts["paid"][:-1].all() and not parts["paid"][-1].any()  # no next victim action on the last step
    assert not np.allclose(r1[:-1], r2[:-1]) and np.all(r1[-1] == 0)
    # the neutral action itself has no effect: R_ft is 0 there
    r0, _ = cb._fine_tune_reward(vo, va, vn, done, attacker_obs, np.zeros((T, E, 2), dtype=np.float32))
    assert np.allclose(r0, 0.0)
    assert cb.effect_obs.n == 3 * (T - 1) * E  # the running scales saw every paid step of the three calls
