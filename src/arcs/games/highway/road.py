"""A road network and a road whose per-vehicle searches skip, with numpy, what cannot matter.

Every vehicle looks up its closest lane after every simulation frame; highway-env
does it lane by lane in Python (most of a step's time on the six-lane exit
road).  :class:`FastRoadNetwork` computes the same weighted position-and-heading
distance for all straight lanes at once with numpy and falls back to the lane's
own method for curved lanes; it returns the same lane index (the first
minimum, as ``np.argmin`` over highway-env's list does).

The IDM/MOBIL drivers ask the road for their neighbours on a lane many times per
frame, and the road checks every pair of vehicles for a collision after it;
highway-env walks all vehicles for each question.  :class:`FastRoad` first finds,
with numpy over every vehicle at once, those that could be on the lane (or close
enough to collide), with a margin far wider than any rounding, and then asks
highway-env's own per-vehicle code about those only, in the same order: the
answers are exactly highway-env's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.objects import Landmark

_EPS = 1e-6  # metres: the numpy pre-selection's margin, far above its rounding (~1e-10 m at 1 km)


class FastRoadNetwork(RoadNetwork):
    """A :class:`RoadNetwork` with a vectorised :meth:`get_closest_lane_index`."""

    @classmethod
    def copy_of(cls, network: RoadNetwork) -> FastRoadNetwork:
        fast = cls()
        fast.graph = network.graph
        return fast

    def _tables(self):
        n = sum(len(lanes) for to in self.graph.values() for lanes in to.values())
        cache = getattr(self, "_cache", None)
        if cache is not None and cache[0] == n:
            return cache
        indexes, lanes = [], []
        for _from, to_dict in self.graph.items():
            for _to, ls in to_dict.items():
                for _id, lane in enumerate(ls):
                    indexes.append((_from, _to, _id))
                    lanes.append(lane)
        straight = np.array([type(lane) is StraightLane for lane in lanes])  # SineLane subclasses it
        s_idx = np.flatnonzero(straight)
        start = np.array([lanes[i].start for i in s_idx], dtype=float).reshape(-1, 2)
        direction = np.array([lanes[i].direction for i in s_idx], dtype=float).reshape(-1, 2)
        length = np.array([lanes[i].length for i in s_idx], dtype=float)
        heading = np.array([lanes[i].heading for i in s_idx], dtype=float)
        curved = [(i, lanes[i]) for i in np.flatnonzero(~straight)]
        self._cache = (n, indexes, s_idx, start, direction, length, heading, curved)
        return self._cache

    def get_closest_lane_index(self, position: np.ndarray, heading: float | None = None):
        _, indexes, s_idx, start, direction, length, lane_heading, curved = self._tables()
        dist = np.empty(len(indexes))
        delta = np.asarray(position, dtype=float) - start
        s = delta[:, 0] * direction[:, 0] + delta[:, 1] * direction[:, 1]
        r = delta[:, 0] * -direction[:, 1] + delta[:, 1] * direction[:, 0]
        d = np.abs(r) + np.maximum(s - length, 0) + np.maximum(0 - s, 0)
        if heading is not None:
            d = d + np.abs((heading - lane_heading + np.pi) % (2 * np.pi) - np.pi)
        dist[s_idx] = d
        for i, lane in curved:
            dist[i] = lane.distance_with_heading(position, heading)
        return indexes[int(np.argmin(dist))]


class FastRoad(Road):
    """A :class:`Road` whose neighbour search and collision checks skip far vehicles first (see the
    module docstring); :meth:`adopt` turns a road in place, so its vehicles keep their reference."""

    @classmethod
    def adopt(cls, road: Road) -> FastRoad:
        road.__class__ = cls
        return road  # type: ignore[return-value]

    def neighbour_vehicles(self, vehicle: Any, lane_index: Any = None) -> tuple[Any, Any]:
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        lane = self.network.get_lane(lane_index)
        if self.neighbour_vehicles_connected_lanes or type(lane) is not StraightLane:
            return super().neighbour_vehicles(vehicle, lane_index)
        others = [v for v in self.vehicles + self.objects if v is not vehicle and not isinstance(v, Landmark)]
        if not others:
            return None, None
        pos = np.array([v.position for v in others], dtype=float).reshape(-1, 2)
        dx, dy = pos[:, 0] - lane.start[0], pos[:, 1] - lane.start[1]
        s_v = dx * lane.direction[0] + dy * lane.direction[1]
        lat = dx * lane.direction_lateral[0] + dy * lane.direction_lateral[1]
        length = lane.VEHICLE_LENGTH
        half = lane.width / 2 + 1  # on_lane's margin=1
        maybe = (np.abs(lat) <= half + _EPS) & (s_v >= -length - _EPS) & (s_v < lane.length + length + _EPS)
        sure = (np.abs(lat) <= half - _EPS) & (s_v >= -length + _EPS) & (s_v < lane.length + length - _EPS)
        s = lane.local_coordinates(vehicle.position)[0]
        # the nearest vehicle surely ahead and surely behind bound the bands the answers lie in
        ahead, behind = s_v[sure & (s_v >= s + _EPS)], s_v[sure & (s_v < s - _EPS)]
        hi = ahead.min() + 2 * _EPS if ahead.size else np.inf
        lo = behind.max() - 2 * _EPS if behind.size else -np.inf
        maybe &= (s_v >= lo) & (s_v <= hi)
        s_front = s_rear = None
        v_front = v_rear = None
        for k in np.flatnonzero(maybe):  # highway-env's own test and choice, on the candidates, in order
            v = others[k]
            sv, latv = lane.local_coordinates(v.position)
            if not lane.on_lane(v.position, sv, latv, margin=1):
                continue
            if s <= sv and (s_front is None or sv <= s_front):
                s_front, v_front = sv, v
            if sv < s and (s_rear is None or sv > s_rear):
                s_rear, v_rear = sv, v
        return v_front, v_rear

    def step(self, dt: float) -> None:
        for vehicle in self.vehicles:
            vehicle.step(dt)
        vehicles = self.vehicles
        n = len(vehicles)
        near = np.zeros((n, n), dtype=bool)
        if n > 1:
            pos = np.array([v.position for v in vehicles], dtype=float).reshape(-1, 2)
            diag = np.array([v.diagonal for v in vehicles], dtype=float)
            speed = np.array([v.speed for v in vehicles], dtype=float)
            gap = np.sqrt(((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1))
            # handle_collisions returns at once (changing nothing) past this distance
            near = gap <= (diag[:, None] + diag[None, :]) / 2 + speed[:, None] * dt + _EPS
        for i, vehicle in enumerate(vehicles):
            for j in np.flatnonzero(near[i, i + 1:]):
                vehicle.handle_collisions(vehicles[i + 1 + j], dt)
            for other in self.objects:
                vehicle.handle_collisions(other, dt)
