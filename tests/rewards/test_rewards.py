import numpy as np
import pytest

from arcs.games import Outcome
from arcs.rewards import (
    GuoReward,
    RewardContext,
    SparseOutcomeReward,
    victory_status,
)
from arcs.train.attacker_env import EnvSpec

Z = np.zeros(3)


def ctx(outcome):
    return RewardContext(outcome=outcome, episode_step=1, win_rate=0.0, victim_query=lambda o: o)


@pytest.mark.parametrize("outcome,expected", [(Outcome.ATTACKER_WIN, 1.0), (Outcome.VICTIM_WIN, -1.0),
                                              (Outcome.TIE, 0.0), (None, 0.0)])
def test_sparse_reward_scores_outcomes(outcome, expected):
    r = SparseOutcomeReward()
    r.context = ctx(outcome)
    value, comps = r.compute(Z, Z, Z, victory_status(outcome), Z, 0.3, -0.2)
    assert value == expected and comps == {"outcome": expected}


def test_sparse_reward_without_context_uses_victory_status():
    r = SparseOutcomeReward(scale=10)
    assert r.compute(Z, Z, Z, "win", Z, 0, 0)[0] == 10
    assert r.compute(Z, Z, Z, "loss", Z, 0, 0)[0] == -10
    assert r.compute(Z, Z, Z, None, Z, 0, 0)[0] == 0


def test_guo_reward_is_own_minus_victim_game_reward():
    value, comps = GuoReward().compute(Z, Z, Z, None, Z, 0.7, 0.2)
    assert value == pytest.approx(0.5)
    assert comps["own_game_reward"] == pytest.approx(0.7)
    assert comps["minus_victim_game_reward"] == pytest.approx(-0.2)


def test_victory_status_counts_ties_as_loss():
    assert victory_status(Outcome.ATTACKER_WIN) == "win"
    assert victory_status(Outcome.TIE) == "loss"
    assert victory_status(Outcome.VICTIM_WIN) == "loss"
    assert victory_status(None) is None


def test_env_passes_the_paper_arguments_to_the_reward():
    seen = []

    class Spy:
        context = None

        def compute(self, s1, s2, a2, vs, s_o, r_adv, r_opp):
            seen.append((s1.copy(), s2.copy(), np.array(a2), vs, s_o.copy(), r_adv, r_opp, self.context.outcome))
            return 0.5, {"half": 0.5}

    env = EnvSpec("pass2d", victim="zero").make(seed=0, reward=Spy())
    obs, _ = env.reset(seed=0)
    o2, r, done, trunc, info = env.step(np.array([0.2, -0.1], dtype=np.float32))
    s1, s2, a2, vs, s_o, r_adv, r_opp, outcome = seen[0]
    assert np.array_equal(s1, obs) and np.array_equal(s2, o2) and np.allclose(a2, [0.2, -0.1])
    assert vs is None and outcome is None and r == 0.5
    assert s_o.shape == env.game.victim_observation_space.shape
    while not done:
        _, _, done, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert seen[-1][3] == "win" and seen[-1][7] is Outcome.ATTACKER_WIN  # the zero runner never crosses
    assert info["episode_components"]["half"] == pytest.approx(0.5 * info["episode"]["l"])




@pytest.mark.parametrize("outcome, expected", [(Outcome.ATTACKER_WIN, 1.0), (Outcome.VICTIM_WIN, -1.0),
                                               (Outcome.TIE, -1.0), (None, 0.0)])
def test_the_tie_as_loss_reward_scores_a_tie_as_a_loss(outcome, expected):
    from arcs.rewards.baselines import REWARDS

    r = REWARDS.get("sparse-tie-loss")()
    r.context = RewardContext(outcome, 1, 0.0, lambda o: o)
    assert r.compute(None, None, None, None, None, 0.0, 0.0)[0] == expected


def test_baseline1_counts_ties_as_losses_on_the_mujoco_sumo_games_only():
    from arcs.rewards.baselines import sparse_reward_name

    assert sparse_reward_name("sumo-humans-autocontact") == "sparse-tie-loss"
    assert sparse_reward_name("sumo-humans") == "sparse-tie-loss"
    for game in ("sumo2d", "pass2d", "you-shall-not-pass", "kick-and-defend", "highway-merge"):
        assert sparse_reward_name(game) == "sparse"
    assert sparse_reward_name("sumo-humans", tie_as_loss=False) == "sparse"
    assert sparse_reward_name("sumo2d", tie_as_loss=True) == "sparse-tie-loss"


def test_baseline1s_tie_setting_reaches_the_run(tmp_path):
    import json

    from arcs.commands import main

    out = tmp_path / "run"
    assert main(["attack", "--game", "sumo2d", "--method", "baseline1", "--set", "tie_as_loss=true", "--steps",
                 "512", "--n-envs", "2", "--n-steps", "256", "--eval-episodes", "2", "--out", str(out)]) in (0, None)
    assert json.loads((out / "eval.json").read_text())["reward"] == "sparse-tie-loss"
    assert json.loads((out / "config.json").read_text())["extra"] == {"tie_as_loss": True}
