"""The highway victims: the rule-based IDM driver and the shipped Q-network (DQN) drivers."""

import numpy as np
import pytest

pytest.importorskip("highway_env")

from arcs.errors import ArcsError  # noqa: E402
from arcs.games import make_game  # noqa: E402
from arcs.victims import builtin_dir, load_victim  # noqa: E402
from arcs.victims.mlp import MLPPolicy  # noqa: E402
from arcs.victims.qnet import QNetVictim, load_dqn_victim  # noqa: E402
from arcs.victims.rule import RuleVictim  # noqa: E402

GAMES = ["highway-merge", "highway-exit", "highway-cutin"]


def test_rule_victim_drives_the_car_by_idm():
    from highway_env.vehicle.behavior import IDMVehicle

    g = make_game("highway-merge")
    victim = load_victim("rule:idm", g)
    assert isinstance(victim, RuleVictim) and victim.name == "rule:idm"
    v_obs, _ = g.reset(seed=0)
    assert isinstance(g.env.victim, IDMVehicle)
    assert int(victim.act(v_obs)) == 0 and int(victim.query(v_obs)) == 0


def test_rule_victim_is_deterministic():
    def episode():
        g = make_game("highway-exit")
        victim = load_victim("rule:idm", g)
        obs, _ = g.reset(seed=7)
        trace = []
        while True:
            r = g.step(victim.act(obs), 0)
            obs = r.victim_obs
            trace.append(obs.copy())
            if r.done:
                return r.info["reason"], np.stack(trace)

    (ra, ta), (rb, tb) = episode(), episode()
    assert ra == rb and np.array_equal(ta, tb)


def test_rule_victim_takes_overrides_as_perturbations():
    g = make_game("highway-exit")
    load_victim("rule:idm", g)
    g.reset(seed=0)
    car = g.env.victim
    lane = car.target_lane_index
    g.step(1, 0)  # LANE_LEFT replaces the rules' choice for this step
    assert car.target_lane_index[2] == lane[2] - 1
    speed = car.target_speed
    g.step(4, 0)  # SLOWER lowers the desired speed
    assert car.target_speed == pytest.approx(max(0.0, speed - 5.0))


def test_unknown_rule_and_wrong_game_are_refused():
    with pytest.raises(ArcsError, match="unknown rule"):
        load_victim("rule:nosuch", make_game("highway-merge"))
    with pytest.raises(ArcsError, match="highway games only"):
        load_victim("rule:idm", make_game("pass2d"))


@pytest.mark.parametrize("name", GAMES)
def test_learned_victim_file_is_small_and_loads(name):
    path = builtin_dir() / f"{name}-dqn.npz"
    if not path.is_file():
        pytest.skip(f"{path.name} not trained yet (scripts/train_highway_victims.py)")
    assert path.stat().st_size < 300_000
    policy = MLPPolicy.load(path)
    assert policy.meta["kind"] == "qnet" and policy.meta["game"] == name
    assert set(policy.meta["measured_against"]) == {"zero", "random", "benign"}
    g = make_game(name)
    assert g.default_victim == f"builtin:{name}-dqn"
    q = load_dqn_victim(f"{name}-dqn", g)
    plain = load_victim(f"builtin:{name}-dqn", g)  # the generic loader dispatches on the file's kind
    assert isinstance(q, QNetVictim) and isinstance(plain, QNetVictim)
    obs, _ = g.reset(seed=0)
    for _ in range(5):
        a = q.act(obs)
        assert 0 <= int(a) < 5 and int(a) == int(q.query(obs)) == int(plain.act(obs))
        r = g.step(a, 0)
        obs = r.victim_obs
        if r.done:
            break


def test_learned_victim_refuses_a_game_of_other_size():
    path = builtin_dir() / "highway-merge-dqn.npz"
    if not path.is_file():
        pytest.skip("not trained yet")
    with pytest.raises(ArcsError, match="expects"):
        load_dqn_victim("highway-merge-dqn", make_game("pass2d"))


def test_stochastic_learned_victim_is_seeded():
    path = builtin_dir() / "highway-merge-dqn.npz"
    if not path.is_file():
        pytest.skip("not trained yet")
    g = make_game("highway-merge")
    obs, _ = g.reset(seed=0)
    a = load_dqn_victim("highway-merge-dqn", g, stochastic=True, seed=3)
    b = load_dqn_victim("highway-merge-dqn", g, stochastic=True, seed=3)
    assert [int(a.act(obs)) for _ in range(50)] == [int(b.act(obs)) for _ in range(50)]
