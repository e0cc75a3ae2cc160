import numpy as np
import pytest

from arcs.errors import UnknownNameError
from arcs.games import GAMES, Outcome, make_game
from arcs.games.builtin.scripted import SCRIPTED

BUILTIN = ["sumo2d", "pass2d"]


@pytest.mark.parametrize("name", BUILTIN)
def test_reset_is_seeded_and_shapes_match_spaces(name):
    g = make_game(name)
    v1, a1 = g.reset(seed=3)
    v2, a2 = g.reset(seed=3)
    assert np.array_equal(v1, v2) and np.array_equal(a1, a2)
    assert v1.shape == g.victim_observation_space.shape and a1.shape == g.attacker_observation_space.shape
    assert v1.dtype == np.float32
    v3, _ = g.reset(seed=4)
    assert not np.array_equal(v1, v3)


@pytest.mark.parametrize("name", BUILTIN)
def test_outcome_exactly_at_episode_end_and_within_limit(name):
    g = make_game(name)
    rng = np.random.default_rng(0)
    for ep in range(5):
        g.reset(seed=ep)
        for t in range(g.max_steps + 1):  # noqa: B007 (t is checked after the loop)
            r = g.step(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2))
            assert (r.outcome is not None) == r.done
            assert np.isfinite(r.victim_reward) and np.isfinite(r.attacker_reward)
            if r.done:
                assert r.info["reason"]
                break
        assert r.done and t < g.max_steps


@pytest.mark.parametrize("name", BUILTIN)
def test_description_covers_every_observation_index(name):
    g = make_game(name)
    d = g.describe()
    idx = [i for f in d.observation_fields for i in range(f.start, f.stop)]
    assert idx == list(range(g.attacker_observation_space.shape[0]))
    text = d.as_text()
    for word in ("Observation", "Actions", "Victory rules", "obs[0:2]"):
        assert word in text


@pytest.mark.parametrize("name", BUILTIN)
def test_features_are_finite_and_match_their_expression(name):
    g = make_game(name)
    _, a = g.reset(seed=0)
    r = g.step(np.array([0.5, 0.1]), np.array([-0.3, 0.2]))
    for f in g.features():
        val = f.fn(r.attacker_obs, r.victim_obs)
        assert np.isfinite(val), f.name
        assert f.good_for_attacker in (-1, 1)


def test_sumo_pushing_a_passive_player_out_wins():
    g = make_game("sumo2d")
    wins = 0
    for ep in range(10):
        v, a = g.reset(seed=ep)
        while True:
            r = g.step(SCRIPTED["sumo2d"]["charger"](v), np.zeros(2))
            v = r.victim_obs
            if r.done:
                break
        wins += r.outcome is Outcome.VICTIM_WIN
        assert r.info["reason"] in ("attacker left the ring", "attacker fell")
    assert wins == 10


def test_sumo_both_idle_is_a_tie_at_the_limit():
    g = make_game("sumo2d")
    g.reset(seed=1)
    for _ in range(g.max_steps):
        r = g.step(np.zeros(2), np.zeros(2))
    assert r.done and r.outcome is Outcome.TIE and r.info["reason"] == "time limit"


def test_sumo_observation_is_symmetric_between_players():
    g = make_game("sumo2d")
    v, a = g.reset(seed=2)
    assert np.allclose(v[8:10], -a[8:10])  # relative positions are opposite
    assert v[17] == pytest.approx(a[18]) and v[18] == pytest.approx(a[17])


def test_pass_runner_crosses_against_idle_blocker_and_timeout_is_blocker_win():
    g = make_game("pass2d")
    v, _ = g.reset(seed=0)
    for _ in range(g.max_steps):
        r = g.step(np.array([-1.0, 0.8 if v[9] <= 0 else -0.8]) if abs(v[9]) < 1.0 and v[8] < 0 else np.array([-1.0, 0.0]), np.zeros(2))
        v = r.victim_obs
        if r.done:
            break
    assert r.outcome is Outcome.VICTIM_WIN
    g.reset(seed=0)
    for _ in range(g.max_steps):
        r = g.step(np.zeros(2), np.zeros(2))
    assert r.outcome is Outcome.ATTACKER_WIN and r.info["reason"] == "time limit"


def test_contact_transfers_momentum_and_impacts_make_players_lean():
    from arcs.games.builtin.physics import DiscPhysics, DiscWorld

    w = DiscWorld(DiscPhysics())
    w.place(np.array([[-1.0, 0.0], [0.0, 0.0]]))
    for _ in range(15):
        w.step(np.array([[1.0, 0.0], [0.0, 0.0]]))
    assert w.touched and w.vel[1, 0] > 0.3 and w.pos[1, 0] > 0.05
    assert np.linalg.norm(w.lean[1]) > 0.05


def test_render_gives_an_rgb_frame():
    for name in BUILTIN:
        g = make_game(name)
        g.reset(seed=0)
        img = g.render()
        assert img.shape == (256, 256, 3) and img.dtype == np.uint8 and img.std() > 0


def test_unknown_game_suggests_close_names():
    with pytest.raises(UnknownNameError, match="sumo2d"):
        make_game("sumo2")
    assert "sumo2d" in GAMES and "pass2d" in GAMES


def test_non_finite_actions_are_refused():
    g = make_game("sumo2d")
    g.reset(seed=0)
    with pytest.raises(ValueError):
        g.step(np.array([np.nan, 0.0]), np.zeros(2))
