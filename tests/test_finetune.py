import numpy as np
import pytest

from arcs.config import AttackConfig, PPOConfig
from arcs.finetune import AuxiliaryModels, RunningScale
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


TINY = PPOConfig(n_envs=2, n_steps=128, batch_size=128, n_epochs=1, net_arch=[16])


def test_cs_method_runs_all_phases_and_writes_the_report(tmp_path):
    cfg = AttackConfig(game="pass2d", method="baseline2cs", steps=512, seed=0, eval_episodes=8, ppo=TINY,
                       extra={"finetune_steps": 768, "mask_steps": 512, "mask_refit_steps": 256,
                              "refit_every": 1, "validation_episodes": 6})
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
    # the mask was re-optimised during fine-tuning: its rows were logged into the cs phase
    assert "nu1" in (folder.path / "cs" / "mask_refits.jsonl").read_text()
    again, summary2 = run_attack(cfg, tmp_path / "run", resume=True)
    assert summary2 == summary  # a finished run is not redone
