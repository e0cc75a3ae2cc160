import dataclasses
import json

import numpy as np
import pytest

from arcs.config import AttackConfig
from arcs.finetune import AuxiliaryModels, RunningScale
from arcs.finetune.reward import diagnostics, fine_tune_terms
from arcs.methods.attack import run_attack
from arcs.train.attacker_env import EnvSpec


def _rollouts(n_steps, seed):
    """Recorded transitions of the built-in runner against a random blocker."""
    env = EnvSpec("pass2d", record_victim=True).make()
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    vo, va, aa, vn = [], [], [], []
    for _ in range(n_steps):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        _, _, done, _, info = env.step(a)
        vo.append(info["victim_obs"])
        va.append(info["victim_action"])
        aa.append(a)
        vn.append(info["victim_next_obs"])
        if done:
            env.reset()
    return [np.array(x) for x in (vo, va, aa, vn)]


def test_transition_model_and_victim_estimator_learn_from_rollouts():
    game = EnvSpec("pass2d").make_game()
    models = AuxiliaryModels(19, game.victim_action_space, game.attacker_action_space, seed=0)
    train, held_out = _rollouts(4000, 0), _rollouts(1000, 1)
    for _ in range(4):
        models.fit(*train, epochs=3)
    stats = models.evaluate(*held_out)
    # far below the constant predictors (mean next observation, mean action) on unseen episodes
    assert stats.transition_loss < 0.05 * stats.transition_baseline
    assert stats.policy_loss < 0.5 * stats.policy_baseline


def test_running_scale_matches_numpy():
    x = np.random.default_rng(0).normal(3.0, 2.0, 1000)
    s = RunningScale()
    s.update(x[:400])
    s.update(x[400:])
    assert s.mean == pytest.approx(x.mean()) and s.std == pytest.approx(x.std())


@pytest.mark.slow
def test_cs_method_runs_all_phases_and_writes_the_report(tmp_path, tiny_ppo):
    # 256 steps per update (2 envs x 128): the re-fit schedule counted below depends on it
    ppo = dataclasses.replace(tiny_ppo, n_steps=128, batch_size=128)
    cfg = AttackConfig(game="pass2d", method="baseline2cs", steps=512, seed=0, eval_episodes=8, ppo=ppo,
                       extra={"finetune_steps": 768, "mask_updates": 2, "mask_min_updates": 1,
                              "mask_refit_updates": 1, "mask_n_steps": 64, "warm_start_epochs": 3,
                              "validation_episodes": 6, "gate_margin": None})
    folder, summary = run_attack(cfg, tmp_path / "run")
    for phase in ("pre", "mask", "plain", "cs"):
        assert (folder.path / phase / "done.json").is_file(), phase
    for name in ("report.md", "learning_curves.png", "mask_training.png", "eval.json"):
        assert (folder.path / name).is_file(), name
    names = list(summary["results"])
    assert {"Baseline2 (512 steps)", "Baseline2 (1280 steps)", "Baseline2CS (1280 steps)"} <= set(names)
    assert {"none", "random", "critical"} <= set(summary["perturbation_validation"])
    rows = folder.read("cs/finetune.json")
    assert any("r_ft_mean" in r for r in rows) and any(r.get("mask_refit") for r in rows)
    assert all(np.isfinite(r["transition_loss"]) for r in rows)
    # 768 steps at 256 per update: 3 updates, K lowered to 1, so 3 re-fits plus the final one
    assert summary["refits"] == 4 and "lowered" in summary["refit_schedule"]
    refit_rows = [json.loads(line) for line in (folder.path / "cs" / "mask_refits.jsonl").read_text().splitlines()]
    assert sorted({r["refit"] for r in refit_rows}) == [1, 2, 3, 4] and all("nu1" in r for r in refit_rows)
    # the final mask is the one re-fitted last (its rows include every re-fit's updates)
    assert summary["mask_final"]["updates"] == summary["mask"]["updates"] + 4
    # re-fits train a copy: the initial mask and its duals are reported as mask/ saved them
    saved = folder.read("mask/mask_duals.json")
    assert (summary["mask"]["nu1"], summary["mask"]["nu2"], summary["mask"]["updates"]) == \
        (saved["nu1"], saved["nu2"], len(saved["rows"]))
    # R_ft's terms reach the phase's metrics.jsonl (and TensorBoard) every rollout
    metrics = [json.loads(line) for line in (folder.path / "cs" / "metrics.jsonl").read_text().splitlines()]
    assert sum("delta_obs_neutral" in r for r in metrics) >= 2
    assert summary["warm_start"]["epochs"] >= 1 and summary["finetune_diagnostics"]["delta_obs"] > 0
    report = (folder.path / "report.md").read_text()
    assert "Dose-response" in report and "re-fits run: 4" in report
    assert summary["eval_deterministic"] is True and "the deterministic policy (its mean action)" in report
    again, summary2 = run_attack(cfg, tmp_path / "run", resume=True)
    assert summary2 == summary  # a finished run is not redone
    # stopped after eval.json was written but before the report: the resume draws the report
    for name in ("report.md", "learning_curves.png", "mask_training.png", "dose_response.png"):
        (folder.path / name).unlink()
    folder.set_status("failed", error="stopped while writing the report")
    _, summary3 = run_attack(cfg, tmp_path / "run", resume=True)
    timings = summary3.pop("timings")  # the results are the same; the time of the second session is added
    assert summary3 == {k: v for k, v in summary.items() if k != "timings"} and timings["sessions"] == 2
    for name in ("report.md", "learning_curves.png", "mask_training.png", "dose_response.png"):
        assert (folder.path / name).is_file(), name


def test_rft_on_hand_computed_inputs():
    # two steps of one env; features: 2-D observations, 1-D victim actions
    pred_next = np.array([[[1.0, 1.0]], [[0.0, 0.0]]])  # P~ with the policy's action
    pred_next0 = np.array([[[1.0, 0.0]], [[0.0, 0.0]]])  # P~ with the neutral action
    next_obs = np.array([[[1.0, 4.0]], [[3.0, 4.0]]])  # real O_o^{t+1}
    pred_act = np.array([[[2.0]], [[0.5]]])  # pi~_O(P~) with the policy's action
    pred_act0 = np.array([[[0.0]], [[0.5]]])
    next_act = np.array([[[-1.0]], [[0.5]]])  # real A_o^{t+1}
    mask = np.array([[0.5], [1.0]])  # P(pi_M = 0 | O_o^{t+1})
    valid = np.array([[True], [False]])
    t = fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid, "paper")
    # step 0: dO = ||(0, -3)|| = 3, dA = |2 - (-1)| = 3: R_ft = (-3 + 3) * 0.5 = 0
    # step 1: invalid (no next victim action): 0 whatever the terms
    assert t.delta_obs[0, 0] == pytest.approx(3.0) and t.delta_act[0, 0] == pytest.approx(3.0)
    assert t.r_ft[0, 0] == pytest.approx(0.0) and t.r_ft[1, 0] == 0.0
    # dO with the neutral action: ||(0, -4)|| = 4, so the policy's action explains 1/4 of it
    d = diagnostics(t)
    assert d["delta_obs_neutral"] == pytest.approx(4.0) and d["delta_obs_explained"] == pytest.approx(0.25)
    # counterfactual: effect on the observation ||(0, 1)|| = 1, on the action |2 - 0| = 2: (-1 + 2) * 0.5
    c = fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid,
                        "counterfactual")
    assert c.r_ft[0, 0] == pytest.approx(0.5) and c.r_ft[1, 0] == 0.0
    # taken: each effect over its running mean (2 and 1 here): (-1 / 2 + 2 / 1) * 0.5
    k = fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid,
                        "taken", scale_obs=2.0, scale_act=1.0)
    assert k.r_ft[0, 0] == pytest.approx(0.75) and k.r_ft[1, 0] == 0.0
    # potential: gamma * Phi(O_o^{t+1}) * (1 - done) - Phi(O_o^t), paid on every step
    now = np.array([[0.2], [0.5]])  # P(pi_M = 0 | O_o^t): step 1's is step 0's next
    done = np.array([[False], [True]])
    p = fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid,
                        "potential", mask_prob_now=now, done=done, gamma=0.9)
    assert p.r_ft[0, 0] == pytest.approx(0.9 * 0.5 - 0.2) and p.r_ft[1, 0] == pytest.approx(-0.5)
    assert p.paid.all() and not p.valid[1, 0]
    # it telescopes: an episode's undiscounted-by-gamma=1 sum is -Phi(first state)
    one = fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid,
                          "potential", mask_prob_now=now, done=done, gamma=1.0)
    assert one.r_ft.sum() == pytest.approx(-0.2)
    with pytest.raises(ValueError, match="mask_prob_now"):
        fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid, "potential")
    with pytest.raises(ValueError):
        fine_tune_terms(pred_next, pred_next0, next_obs, pred_act, pred_act0, next_act, mask, valid, "other")
