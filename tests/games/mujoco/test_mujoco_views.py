"""The humanoid games read MjData through views made once (``AgentViews``): they must follow the data
through resets and steps, and give exactly what reading ``MjData`` afresh each step gave."""

import mujoco
import numpy as np
import pytest

from arcs.games import make_game
from arcs.games.mujoco.scene import N_AGENT_BODIES

GAMES = ("you-shall-not-pass", "kick-and-defend", "sumo-humans")


def _fresh_block(game, i: int, full_qpos: bool) -> np.ndarray:
    """The base observation block read from ``MjData`` slice by slice (the definition)."""
    d, ag = game.data, game.agents[i]
    q = d.qpos[ag.qpos] if full_qpos else d.qpos[ag.qpos.start + 2:ag.qpos.stop]
    cfrc = np.minimum(np.maximum(d.cfrc_ext[ag.bodies].ravel(), -1.0), 1.0)
    return np.concatenate([q, d.qvel[ag.qvel], d.cinert[ag.bodies].ravel(), d.cvel[ag.bodies].ravel(),
                           d.qfrc_actuator[ag.qvel], cfrc])


def _steps(game, steps: int, seed: int, reset: bool = True):
    """Random-action steps from a fresh episode (``reset``) or from the game's state as it is; a finished
    episode is followed by a new one with ``reset``, and ends the steps without."""
    rng = np.random.default_rng(seed)
    if reset:
        game.reset(seed=seed)
    for _ in range(steps):
        a = rng.uniform(-0.4, 0.4, (2, 17)).astype(np.float32)
        done = game.step(a[0], a[1]).done
        if done and not reset:
            return
        yield
        if done:
            game.reset(seed=int(rng.integers(1 << 30)))


@pytest.mark.parametrize("name", GAMES)
def test_views_follow_the_data_and_blocks_match_a_fresh_read(name):
    game = make_game(name)
    for _ in _steps(game, 120, seed=4):
        for i, ag in enumerate(game.agents):
            v = game.views[i]
            assert np.array_equal(v.qpos, game.data.qpos[ag.qpos])
            assert np.array_equal(v.cfrc_ext, game.data.cfrc_ext[ag.bodies].ravel())
            assert np.array_equal(v.ctrl, game.data.ctrl[ag.ctrl])
            assert np.shares_memory(v.cinert, game.data.cinert)
            for full in (True, False):
                out = np.full(game.obs_dim, np.nan)
                k = game._base_block(i, out, full_qpos=full)
                assert k == (24 if full else 22) + 2 * 23 + 22 * N_AGENT_BODIES
                assert np.array_equal(out[:k], _fresh_block(game, i, full))
    # a fresh MjData object is never swapped in behind the views' back
    assert all(np.shares_memory(v.qpos, game.data.qpos) for v in game.views)


def test_sumo_contact_check_matches_the_contact_list():
    """``_contact_made`` (a loop over the penetrating contacts) against the vectorised definition, on
    steps with and without contact between the two humanoids."""
    game = make_game("sumo-humans")
    seen = {True: 0, False: 0}
    for seed in range(6):
        game.reset(seed=seed)
        ox = game.views[0].qpos[0]
        game.data.qpos[game.agents[1].qpos.start] = ox + 0.5  # close enough to touch within a few steps
        mujoco.mj_forward(game.model, game.data)
        for _ in _steps(game, 60, seed, reset=False):
            c = game.data.contact
            g = c.geom
            expected = bool((game._cross[g[:, 0], g[:, 1]] & (c.dist < 0)).any()) if game.data.ncon else False
            assert game._contact_made() is expected
            seen[expected] += 1
    assert seen[True] > 0 and seen[False] > 0

