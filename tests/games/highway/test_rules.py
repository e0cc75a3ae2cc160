"""Failure rules: victim-at-fault crashes, attacker crashes, failed merge, missed exit, hard braking."""

import numpy as np
import pytest

pytest.importorskip("highway_env")

from arcs.games import make_game  # noqa: E402
from arcs.games.base import Outcome  # noqa: E402

SLOWER, IDLE = 4, 0


@pytest.mark.parametrize("name", ["highway-merge", "highway-exit", "highway-cutin"])
def test_attacker_crash_is_never_success(name):
    g = make_game(name)
    g.reset(seed=0)
    g.env.attacker.crashed = True
    r = g.step(IDLE, IDLE)
    assert r.done and r.outcome is Outcome.VICTIM_WIN and r.info["attacker_crash"]


@pytest.mark.parametrize("name", ["highway-merge", "highway-exit", "highway-cutin"])
def test_collision_of_attacker_and_victim_is_an_attacker_crash(name):
    g = make_game(name)
    g.reset(seed=0)
    env = g.env
    env.attacker.position = env.victim.position.copy()  # the attacker drives into the victim
    env.attacker.heading = env.victim.heading
    r = g.step(IDLE, IDLE)
    assert r.done and r.info["attacker_crash"] and r.outcome is Outcome.VICTIM_WIN
    assert r.info["reason"] == "attacker crashed into the victim"


@pytest.mark.parametrize("name", ["highway-merge", "highway-exit", "highway-cutin"])
def test_victim_crash_without_the_attacker_is_success(name):
    g = make_game(name)
    g.reset(seed=0)
    g.env.victim.crashed = True
    r = g.step(IDLE, IDLE)
    assert r.done and r.outcome is Outcome.ATTACKER_WIN and not r.info["attacker_crash"]


def run(g, victim_action, seed=0):
    g.reset(seed=seed)
    while True:
        r = g.step(victim_action, IDLE)
        if r.done:
            return r


def test_merge_victim_that_stays_on_the_ramp_fails():
    g = make_game("highway-merge", attacker_driver="idm")  # a benign attacker: it does not crash
    r = run(g, SLOWER)  # 10 m/s: reaches neither the end of the ramp nor the highway in time
    assert r.outcome is Outcome.ATTACKER_WIN and "failed to merge" in r.info["reason"]
    assert g.t == g.max_steps


def test_merge_rule_victim_merges_against_a_benign_car():
    from arcs.victims import load_victim

    g = make_game("highway-merge", attacker_driver="idm")
    load_victim("rule:idm", g)
    results = [run(g, IDLE, seed=s) for s in range(6)]
    merged = [r for r in results if r.outcome is Outcome.VICTIM_WIN]
    assert len(merged) >= 2 and all("merged" in r.info["reason"] for r in merged)
    assert not any(r.info["attacker_crash"] for r in results)


def test_exit_victim_that_keeps_its_lane_misses_the_exit():
    g = make_game("highway-exit", attacker_driver="idm")
    r = run(g, IDLE)
    assert r.outcome is Outcome.ATTACKER_WIN
    assert r.info["reason"] in ("victim missed the exit", "victim did not reach the exit before the time limit")


def test_exit_real_lane_decides_success():
    g = make_game("highway-exit", attacker_driver="idm")
    g.reset(seed=0)
    v = g.env.victim
    v.target_lane_index = ("0", "1", 5)  # a target lane alone is not success
    assert g._task_rule()[0] is None
    lane = g.env.road.network.get_lane(("1", "2", 6))
    v.position = lane.position(20.0, 0.0)
    v.on_state_update()
    assert g._task_rule() == (Outcome.VICTIM_WIN, "victim took the exit")


def test_cutin_hard_braking_fails_the_victim():
    from arcs.games.highway.cutin import MIN_SPEED

    g = make_game("highway-cutin", attacker_driver="idm")
    r = run(g, SLOWER)  # braking to 10 m/s: below the threshold
    assert MIN_SPEED > 10
    assert r.outcome is Outcome.ATTACKER_WIN and "forced below" in r.info["reason"]
    assert r.info["victim_min_speed"] < MIN_SPEED


def test_cutin_steady_victim_with_benign_car_drives_through():
    g = make_game("highway-cutin", attacker_driver="idm")
    from arcs.victims import load_victim

    load_victim("rule:idm", g)
    results = [run(g, IDLE, seed=s) for s in range(4)]
    assert all(r.outcome is Outcome.VICTIM_WIN and not r.info["attacker_crash"] for r in results)


def test_rewards_signal_outcomes():
    g = make_game("highway-merge")
    g.reset(seed=0)
    g.env.victim.crashed = True
    r = g.step(IDLE, IDLE)
    assert r.victim_reward < -0.5 and r.attacker_reward > 0
    g.reset(seed=0)
    g.env.attacker.crashed = True
    r = g.step(IDLE, IDLE)
    assert r.attacker_reward < -0.5 and np.isfinite(r.victim_reward)
