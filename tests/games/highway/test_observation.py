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
def test_fast_road_answers_what_highway_envs_road_answers(name):
    from highway_env.road.road import Road

    g = make_game(name)
    rng = np.random.default_rng(2)
    asked = 0
    for ep in range(2):
        g.reset(seed=ep)
        road = g.env.road
        assert type(road).__name__ == "FastRoad"
        while True:
            for v in road.vehicles:
                lanes = [v.lane_index, *road.network.side_lanes(v.lane_index)] if v.lane_index else [None]
                for lane in lanes:
                    assert road.neighbour_vehicles(v, lane) == Road.neighbour_vehicles(road, v, lane)
                    asked += 1
            if g.step(rng.integers(5), rng.integers(5)).done:
                break
    assert asked > 100


@pytest.mark.parametrize("name", GAMES)
def test_fast_and_stock_roads_give_the_same_episodes(name):
    fast, stock = make_game(name), make_game(name, fast_road=False)
    for ep in range(2):
        rng = np.random.default_rng(ep)
        a, b = fast.reset(seed=ep), stock.reset(seed=ep)
        np.testing.assert_array_equal(a[0], b[0])
        crashes = 0
        while True:
            acts = rng.integers(5, size=2)
            ra, rb = fast.step(*acts), stock.step(*acts)
            np.testing.assert_array_equal(ra.victim_obs, rb.victim_obs)
            np.testing.assert_array_equal(ra.attacker_obs, rb.attacker_obs)
            assert (ra.done, ra.outcome) == (rb.done, rb.outcome)
            crashes += sum(v.crashed for v in fast.env.road.vehicles)
            if ra.done:
                break
