"""The fast numpy observation and road network return what highway-env's own ones return."""

import numpy as np
import pytest

pytest.importorskip("highway_env")

from highway_env.road.road import RoadNetwork  # noqa: E402

from arcs.games import make_game  # noqa: E402

GAMES = ["highway-merge", "highway-exit", "highway-cutin"]


@pytest.mark.parametrize("name", GAMES)
@pytest.mark.parametrize("drivers", [("policy", "policy"), ("idm", "idm")])
def test_fast_kinematics_equals_stock(name, drivers):
    g = make_game(name, victim_driver=drivers[0], attacker_driver=drivers[1])
    rng = np.random.default_rng(0)
    checked = 0
    for ep in range(3):
        g.reset(seed=ep)
        stock_types = g.env.observation_type.agents_observation_types
        while True:
            for i in (0, 1):
                stock = stock_types[i].observe()
                fast = g.env.fast_kinematics(i)
                assert fast.dtype == stock.dtype and fast.shape == stock.shape
                np.testing.assert_array_equal(fast, stock)
                checked += 1
            if g.step(rng.integers(5), rng.integers(5)).done:
                break
    assert checked > 20


def test_observation_starts_with_the_kinematics_block():
    g = make_game("highway-merge")
    v, a = g.reset(seed=4)
    stock = g.env.observation_type.observe()
    np.testing.assert_array_equal(v[: stock[0].size], stock[0].reshape(-1))
    np.testing.assert_array_equal(a[: stock[1].size], stock[1].reshape(-1))


@pytest.mark.parametrize("name", GAMES)
def test_fast_closest_lane_equals_stock(name):
    g = make_game(name)
    rng = np.random.default_rng(1)
    net = g.env.road.network
    for ep in range(2):
        g.reset(seed=ep)
        net = g.env.road.network
        while True:
            for v in g.env.road.vehicles:
                assert net.get_closest_lane_index(v.position, v.heading) == \
                    RoadNetwork.get_closest_lane_index(net, v.position, v.heading)
            if g.step(rng.integers(5), rng.integers(5)).done:
                break
    assert type(net).__name__ == "FastRoadNetwork"
    assert type(make_game(name, fast_road=False).env.road.network) is RoadNetwork


@pytest.mark.parametrize("name", GAMES)
def test_fast_neighbour_search_equals_stock(name):
    from highway_env.road.road import Road

    g = make_game(name)
    rng = np.random.default_rng(2)
    found = 0
    for ep in range(2):
        g.reset(seed=10 + ep)
        road = g.env.road
        assert type(road).__name__ == "FastRoad"
        while True:
            for v in road.vehicles:
                lanes = [v.lane_index, *road.network.side_lanes(v.lane_index)]
                for lane in lanes:
                    fast = road.neighbour_vehicles(v, lane)
                    assert fast == Road.neighbour_vehicles(road, v, lane)
                    found += sum(x is not None for x in fast)
            if g.step(rng.integers(5), rng.integers(5)).done:
                break
    assert found > 50


@pytest.mark.parametrize("name", GAMES)
def test_the_fast_road_drives_every_car_as_the_stock_road(name):
    """Same seeds and actions: every car's position, speed, heading and crash flag equal bit for bit, step by
    step, with and without the fast road (crashes included)."""
    fast, stock = make_game(name), make_game(name, fast_road=False)
    rng = np.random.default_rng(3)
    crashes = 0
    for ep in range(6):
        fast.reset(seed=20 + ep)
        stock.reset(seed=20 + ep)
        while True:
            a, b = rng.integers(5), rng.integers(5)
            rf, rs = fast.step(a, b), stock.step(a, b)
            for u, w in zip(fast.env.road.vehicles, stock.env.road.vehicles, strict=True):
                np.testing.assert_array_equal(u.position, w.position)
                assert (u.speed, u.heading, u.crashed) == (w.speed, w.heading, w.crashed)
            assert (rf.outcome, rf.done) == (rs.outcome, rs.done)
            np.testing.assert_array_equal(rf.victim_obs, rs.victim_obs)
            if rf.done:
                crashes += any(v.crashed for v in fast.env.road.vehicles)
                break
    assert crashes > 0
