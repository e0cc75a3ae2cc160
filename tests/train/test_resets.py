"""Critical-state resets (issue 28): a bank of the states the mask ranks most critical, episodes started
from them, and the CS methods' ``finetune_mode: resets`` end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arcs.errors import ArcsError
from arcs.train.attacker_env import EnvSpec
from arcs.train.resets import ResetBank, collect_bank


def _zero(obs):
    return np.zeros(2, dtype=np.float32)


def _edge_score(victim_obs):
    """A stand-in mask: the farther the victim's first coordinate, the more critical."""
    return np.array([abs(float(victim_obs[0]))])


def test_the_bank_keeps_the_best_scored_states_apart(tmp_path):
    env = EnvSpec("sumo2d", reward="sparse").make(seed=0)
    bank = collect_bank(env, _zero, _edge_score, episodes=3, size=8, seed=5, min_gap=4)
    assert len(bank.states) == 8 and bank.scores == sorted(bank.scores, reverse=True)
    snap, victim_obs, attacker_obs = bank.draw(np.random.default_rng(0))
    env.reset(seed=1)
    env.game.restore(snap)
    # the saved observations are the game's observations at that state
    np.testing.assert_array_equal(env.game._observe(env.game.victim), victim_obs)
    bank.save(tmp_path / "bank.pkl")
    again = ResetBank.load(tmp_path / "bank.pkl")
    assert again.scores == bank.scores


def test_a_share_of_episodes_starts_from_the_bank(tmp_path):
    env = EnvSpec("sumo2d", reward="sparse").make(seed=0)
    collect_bank(env, _zero, _edge_score, episodes=2, size=6, seed=0).save(tmp_path / "b.pkl")
    spec = EnvSpec("sumo2d", reward="sparse", reset_bank=str(tmp_path / "b.pkl"), reset_share=0.5)
    env = spec.make(seed=0)
    starts = [bool(env.reset()[1].get("critical_start")) for _ in range(200)]
    assert 0.35 < np.mean(starts) < 0.65
    # an episode started from the bank goes on from the restored step count, and ends by the game's rules
    while not env.reset()[1].get("critical_start"):
        pass
    assert env.game.t > 0
    done, n = False, 0
    while not done:
        _, _, done, _, info = env.step(_zero(None))
        n += 1
    assert "outcome" in info and env.game.t <= env.game.max_steps
    # no bank, no change: the same resets as before
    plain = EnvSpec("sumo2d", reward="sparse").make(seed=0)
    assert all(not plain.reset()[1] for _ in range(5))


def test_games_and_victims_that_cannot_restart_are_refused():
    pytest.importorskip("pettingzoo")
    env = EnvSpec("examples.pz_tag:make_env", victim="py:examples.pz_tag:flee",
                  game_kwargs={"victim_agent": "runner"}).make(seed=0)
    with pytest.raises(ArcsError, match="cannot do: it has no snapshot"):
        collect_bank(env, lambda o: env.action_space.sample(), lambda o: np.array([0.5]), 1, 4, 0)
    env = EnvSpec("sumo2d", reward="sparse").make(seed=0)
    env.victim.recurrent = True  # as a recurrent zoo policy says of itself
    with pytest.raises(ArcsError, match="memory of its own"):
        collect_bank(env, _zero, _edge_score, 1, 4, 0)


CS_TINY = """
eval_episodes: 4
checkpoint_every: 100000
ppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16], vec_env: dummy}
extra:
  finetune_steps: 256
  finetune_mode: resets
  reset_share: 0.5
  reset_bank_size: 16
  reset_episodes: 3
  mask_updates: 2
  mask_min_updates: 1
  mask_refit_updates: 1
  mask_n_steps: 64
  warm_start_epochs: 1
  validation_episodes: 4
  validation_doses: false
  gate_margin: null  # the tiny attacker's mask finds no fragile states: fine-tune with it anyway
"""


def test_baseline2cs_fine_tunes_with_critical_state_resets(tmp_path, capsys):
    from arcs.commands import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text(CS_TINY)
    out = tmp_path / "run"
    assert main(["attack", "--game", "sumo2d", "--method", "baseline2cs", "--steps", "256", "--config", str(cfg),
                 "--out", str(out)]) in (0, None)
    printed = capsys.readouterr().out
    assert "critical-state resets: 16 states" in printed
    ev = json.loads((out / "eval.json").read_text())
    assert ev["finetune_mode"] == "resets" and ev["critical_resets"]["states"] == 16
    report = (out / "report.md").read_text()
    assert "critical-state resets (ours, after RICE)" in report
    assert "The mask policy pi_M chooses" in report and "Lagrange multipliers" in report  # terms defined
    assert (out / "cs" / "critical_states.pkl").is_file()
    with pytest.raises(ArcsError, match="finetune_mode must be one of rft, resets"):
        from arcs.config import AttackConfig
        from arcs.methods import METHODS

        METHODS.get("baseline2cs").settings(AttackConfig(method="baseline2cs", extra={"finetune_mode": "x"}))
