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


