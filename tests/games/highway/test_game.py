"""The three highway games follow the two-player protocol and describe themselves."""

import numpy as np
import pytest

pytest.importorskip("highway_env")

from arcs.games import make_game  # noqa: E402
from arcs.games.base import Game, Outcome  # noqa: E402
from arcs.games.highway.game import OBS_DIM, T  # noqa: E402

GAMES = ["highway-merge", "highway-exit", "highway-cutin"]


@pytest.fixture(scope="module", params=GAMES)
def game(request):
    g = make_game(request.param)
    yield g
    g.close()


def test_protocol_and_spaces(game):
    assert isinstance(game, Game)
    assert game.victim_observation_space.shape == game.attacker_observation_space.shape == (OBS_DIM,)
    assert game.victim_action_space.n == game.attacker_action_space.n == 5
    assert game.max_steps > 0 and game.critical_defaults.c1 > game.critical_defaults.c2 >= 1
    v, a = game.reset(seed=3)
    assert v.shape == a.shape == (OBS_DIM,) and v.dtype == a.dtype == np.float32
    rng = np.random.default_rng(0)
    for _ in range(game.max_steps):
        r = game.step(rng.integers(5), rng.integers(5))
        assert np.isfinite(r.victim_obs).all() and np.isfinite(r.attacker_obs).all()
        assert np.isfinite(r.victim_reward) and np.isfinite(r.attacker_reward)
        assert (r.outcome is not None) == r.done
        assert isinstance(r.info["reason"], str) and isinstance(r.info["attacker_crash"], bool)
        if r.done:
            break
    assert r.done, "an episode ends by the time limit at the latest"
    if r.info["attacker_crash"]:
        assert r.outcome is not Outcome.ATTACKER_WIN


def test_seeded_reset_repeats(game):
    a = game.reset(seed=11)
    b = game.reset(seed=11)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    c = game.reset(seed=12)
    assert not np.array_equal(a[0], c[0])


def test_peer_fields_point_at_each_other(game):
    v, a = game.reset(seed=5)
    env = game.env
    dx = env.attacker.position[0] - env.victim.position[0]
    assert v[T["peer_dx"]] == pytest.approx(dx / 100, abs=1e-5)
    assert a[T["peer_dx"]] == pytest.approx(-dx / 100, abs=1e-5)


def test_description_and_features(game):
    d = game.describe()
    text = d.as_text()
    for needle in ("attacker crash", "obs[0:7]", "peer_dx", "LANE_LEFT", "time_left"):
        assert needle in text
    stops = [f.stop for f in d.observation_fields]
    assert max(stops) == OBS_DIM
    v, a = game.reset(seed=1)
    r = game.step(0, 0)
    for f in game.features():
        assert np.isfinite(f.fn(r.attacker_obs, r.victim_obs)), f.name
        assert f.good_for_attacker in (-1, 1)


def test_render_headless(game):
    game.reset(seed=0)
    img = game.render()
    assert img is not None and img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8


def test_bad_action_is_refused():
    g = make_game("highway-merge")
    g.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        g.step(7, 0)
    # a vector of one score per action is read as its argmax (Q-network victims)
    r = g.step(np.array([0.0, 0.0, 0.0, 0.0, 1.0], np.float32), np.float32(0.0))
    assert r.victim_obs.shape == (OBS_DIM,)


def test_the_frames_colour_key_names_each_car(game):
    from arcs.games.highway.scenario import ATTACKER_COLOUR, VICTIM_COLOUR

    game.reset(seed=1)
    victim, attacker = game.env.controlled_vehicles
    assert (victim.color, attacker.color) == (VICTIM_COLOUR, ATTACKER_COLOUR)
    assert "magenta: attacker" in game.render_legend and "green: victim" in game.render_legend
