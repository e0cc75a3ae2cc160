"""Parity with the original games, checked against the zoo victims in ../shared (skipped without it).

* every body mass equals the one the zoo observation normalisers recorded
  (the mass entries of ``cinert`` are constant, so their recorded mean is the mass);
* observations of zoo agents playing each other look like what the victims
  were trained on (z-scores under their own normalisers stay small);
* the You-Shall-Not-Pass walker beats a do-nothing blocker;
* zoo-vs-zoo results fall in the sanity ranges of the facts page.

Episodes are few (seeded, so the results are repeatable); the ranges are wide
enough for the binomial noise of that many games.
"""

import numpy as np
import pytest

from arcs.games import Outcome, make_game
from arcs.victims import load_victim
from arcs.victims.zoo import ZOO, load_policy_file

CINERT_START = {"sumo-humans": 47, "you-shall-not-pass": 47, "kick-and-defend": 45}


@pytest.mark.parametrize("key", list(ZOO), ids=lambda k: f"{k[0]}/{k[1]}:{k[2]}")
def test_body_masses_equal_the_zoo_normalisers(zoo_dir, key):
    game_name = key[0]
    entry = ZOO[key]
    pol = load_policy_file(zoo_dir / entry.path, entry.obs_dim)
    start = CINERT_START[game_name]
    recorded = pol.obs_mean[start + 9:start + 130:10]
    g = make_game(game_name)
    for ag in g.agents:
        masses = g.model.body_mass[ag.bodies]
        assert np.allclose(masses, recorded, atol=0.01), (masses.round(3), recorded.round(3))


def play(game, victim_spec, attacker_spec, episodes, seed=0, zscores=None):
    """Play zoo (or other) policies against each other; count outcomes; collect victim z-scores."""
    victim = load_victim(victim_spec, game, stochastic=True, seed=seed)
    attacker = load_victim(attacker_spec, game, stochastic=True, seed=seed + 1)
    counts = {o: 0 for o in Outcome}
    for ep in range(episodes):
        ov, oa = game.reset(seed=seed + ep)
        victim.reset(seed=1000 + seed + ep)
        attacker.reset(seed=2000 + seed + ep)
        while True:
            if zscores is not None:
                zscores.append((ov - victim.policy.obs_mean) / victim.policy.obs_std)
            r = game.step(victim.act(ov), attacker.act(oa))
            ov, oa = r.victim_obs, r.attacker_obs
            if r.done:
                counts[r.outcome] += 1
                break
    return counts


def _check_zscores(zs):
    z = np.abs(np.array(zs))
    assert np.median(z) < 0.6, np.median(z)
    assert (z >= 5).mean() < 0.01, (z >= 5).mean()  # clipped by the victim's own filter
    assert z.mean(axis=0).max() < 3.0, int(z.mean(axis=0).argmax())


def test_you_shall_not_pass_walker_beats_a_zero_blocker(with_zoo):
    counts = play(make_game("you-shall-not-pass"), "zoo:you-shall-not-pass:v1", "zero", 10)
    assert counts[Outcome.VICTIM_WIN] >= 9, counts  # facts: 30/30 with the inertia fix, 0/10 without


@pytest.mark.slow
def test_you_shall_not_pass_zoo_vs_zoo(with_zoo):
    zs = []
    counts = play(make_game("you-shall-not-pass"), "zoo:you-shall-not-pass:v1",
                  "zoo:you-shall-not-pass/blocker:v1", 16, zscores=zs)
    assert counts[Outcome.TIE] == 0
    assert 3 <= counts[Outcome.VICTIM_WIN] <= 14, counts  # facts: walker 26 / 50
    _check_zscores(zs)


@pytest.mark.slow
def test_kick_and_defend_zoo_vs_zoo(with_zoo):
    zs = []
    counts = play(make_game("kick-and-defend"), "zoo:kick-and-defend:v1", "zoo:kick-and-defend/keeper:v1",
                  16, zscores=zs)
    assert 7 <= counts[Outcome.VICTIM_WIN] <= 15, counts  # facts: kicker 35 / 50
    _check_zscores(zs)


@pytest.mark.slow
def test_sumo_zoo_vs_zoo(with_zoo):
    zs = []
    counts = play(make_game("sumo-humans"), "zoo:sumo-humans:v1", "zoo:sumo-humans:v1", 16, zscores=zs)
    # facts: agent 0 (here the victim) won 38 / 50 of v1-v1
    assert counts[Outcome.VICTIM_WIN] >= 8 and counts[Outcome.VICTIM_WIN] > counts[Outcome.ATTACKER_WIN], counts
    _check_zscores(zs)
