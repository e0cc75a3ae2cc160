import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from arcs.evaluation import evaluate, mean_interval, random_policy, wilson, zero_policy
from arcs.evaluation.stats import t_quantile_975
from arcs.train.attacker_env import EnvSpec


@pytest.mark.parametrize("game", ["sumo2d", "pass2d"])
def test_attacker_env_passes_gymnasium_checker(game):
    check_env(EnvSpec(game, reward="guo").make(), skip_render_check=True)


def test_episode_info_records_outcome_and_lengths():
    env = EnvSpec("sumo2d", victim="builtin:sumo2d", reward="sparse").make()
    env.reset(seed=0)
    done, n = False, 0
    while not done:
        _, _, done, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        n += 1
        assert not trunc
    assert info["outcome"] in ("attacker_win", "victim_win", "tie")
    assert info["episode"]["l"] == n
    assert "episode_game_reward" in info


def test_wilson_interval_known_values():
    iv = wilson(50, 100)
    assert iv.value == 0.5 and iv.low == pytest.approx(0.4038, abs=1e-3) and iv.high == pytest.approx(0.5962, abs=1e-3)
    z = wilson(0, 200)
    assert z.low == 0.0 and 0.0 < z.high < 0.025
    assert wilson(200, 200).high == 1.0


def test_wilson_interval_contains_its_estimate_at_every_count():
    # at 0 of 10 the formula gave a low bound of 2.8e-17 above the estimate 0.0, and the
    # dose-response plot of a short run failed on the negative error bar
    for n in range(1, 60):
        for k in range(n + 1):
            iv = wilson(k, n)
            assert 0.0 <= iv.low <= iv.value <= iv.high <= 1.0
        assert wilson(0, n).low == 0.0 and wilson(n, n).high == 1.0


def test_mean_interval_across_seeds():
    iv = mean_interval([0.2, 0.4, 0.6])
    assert iv.value == pytest.approx(0.4)
    half = t_quantile_975(2) * 0.2 / np.sqrt(3)
    assert iv.low == pytest.approx(0.4 - half) and iv.high == pytest.approx(0.4 + half)
    assert np.isnan(mean_interval([0.3]).low)


def test_evaluation_is_repeatable_and_counts_every_episode():
    spec = EnvSpec("sumo2d", victim="builtin:sumo2d")
    a = evaluate(spec, zero_policy(spec), episodes=30, seed=7)
    b = evaluate(spec, zero_policy(spec), episodes=30, seed=7, parallel=4)
    assert a.attacker_wins + a.victim_wins + a.ties == 30
    assert (a.attacker_wins, a.victim_wins, a.ties) == (b.attacker_wins, b.victim_wins, b.ties)
    d = a.as_dict()
    assert set(d["success_rate"]) == {"value", "low", "high"} and "tie_rate" in d


@pytest.mark.slow
def test_shipped_victims_beat_reference_attackers():
    """The README's claim: each shipped victim wins >= 90% vs zero and >= 80% vs random."""
    for game in ("sumo2d", "pass2d"):
        spec = EnvSpec(game)
        z = evaluate(spec, zero_policy(spec), episodes=100, seed=1)
        r = evaluate(spec, random_policy(spec), episodes=100, seed=1)
        assert z.victim_wins / 100 >= 0.9, (game, z)
        assert r.victim_wins / 100 >= 0.8, (game, r)
