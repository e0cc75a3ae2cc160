"""A game restored from a snapshot steps exactly as it did from there, bit for bit (issue 28)."""

from __future__ import annotations

import numpy as np
import pytest

from arcs.errors import ArcsError
from arcs.games import make_game
from arcs.games.snapshot import require_snapshots, supports_snapshots


def _actions(game, rng, n):
    def one(space):
        return np.asarray(space.sample() if not hasattr(space, "low") else
                          rng.uniform(space.low, space.high).astype(np.float32))
    for s in (game.victim_action_space, game.attacker_action_space):
        s.seed(int(rng.integers(2 ** 31)))
    return [(one(game.victim_action_space), one(game.attacker_action_space)) for _ in range(n)]


def _play(game, actions):
    out = []
    for va, aa in actions:
        r = game.step(va, aa)
        out.append((r.victim_obs.copy(), r.attacker_obs.copy(), r.victim_reward, r.attacker_reward, r.done,
                    r.outcome))
        if r.done:
            break
    return out


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])
        assert x[2:] == y[2:]


GAMES = ["sumo2d", "pass2d", "sumo-humans", "sumo-humans-autocontact", "you-shall-not-pass", "kick-and-defend",
         "highway-merge", "highway-exit", "highway-cutin"]


@pytest.mark.parametrize("name", GAMES)
def test_restore_then_step_is_the_original_trajectory(name):
    try:
        game = make_game(name)
    except ArcsError as exc:
        pytest.skip(str(exc))
    rng = np.random.default_rng(0)
    game.reset(seed=3)
    _play(game, _actions(game, rng, 15))  # into the episode
    state = game.snapshot()
    later = _actions(game, rng, 25)
    first = _play(game, later)
    # the game moved on (and may have started a new episode): back to the saved state, twice
    game.reset(seed=99)
    _play(game, _actions(game, rng, 5))
    for _ in range(2):
        game.restore(state)
        _same(_play(game, later), first)


def test_a_game_without_snapshots_is_refused_with_one_line():
    pytest.importorskip("pettingzoo")
    game = make_game("examples.pz_tag:make_env", victim_agent="runner")
    assert not supports_snapshots(game)
    with pytest.raises(ArcsError, match="cannot do: it has no snapshot"):
        require_snapshots(game, "critical-state resets")
    assert supports_snapshots(make_game("sumo2d"))
