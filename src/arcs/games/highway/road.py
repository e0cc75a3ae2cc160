"""A road network and a road whose per-frame searches skip highway-env's per-call numpy work.

Every vehicle looks up its closest lane after every simulation frame; highway-env
does it lane by lane in Python (most of a step's time on the six-lane exit
road).  :class:`FastRoadNetwork` computes the same weighted position-and-heading
distance for the straight lanes with plain float arithmetic on cached lane
parameters (no numpy call per lane) and falls back to the lane's own method for
curved lanes; it returns the same lane index (the first minimum, as
``np.argmin`` over highway-env's list does).

Every frame each IDM/MOBIL car also asks for its neighbours on its own and the
adjacent lanes (highway-env projects every vehicle on every searched lane), and
every pair of vehicles is checked for a collision.  :class:`FastRoad` first
drops the vehicles that are certainly off every searched straight lane (float
arithmetic) and the pairs that are certainly too far apart to touch (one numpy
pass over all pairs per frame), each with a 1 mm margin so that rounding cannot
drop a candidate, then runs highway-env's own per-vehicle and per-pair tests on
what is left, in the same order: the same neighbours, crashes and impacts, by
construction.
"""

from __future__ import annotations

import numpy as np
from highway_env.road.lane import AbstractLane, StraightLane
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.objects import Landmark

# Candidates within this distance of a test's bound are kept for the exact test (metres).
_MARGIN = 1e-3
_PI, _TWO_PI, _INF = float(np.pi), float(2 * np.pi), float("inf")


def _start_and_direction(lane: StraightLane) -> tuple[float, float, float, float]:
    """A straight lane's start point and unit direction as plain floats (x, y, dx, dy)."""
    (sx, sy), (dx, dy) = (float(x) for x in lane.start), (float(x) for x in lane.direction)
    return sx, sy, dx, dy


class FastRoadNetwork(RoadNetwork):
    """A :class:`RoadNetwork` with a faster :meth:`get_closest_lane_index` (same result)."""

    @classmethod
    def copy_of(cls, network: RoadNetwork) -> FastRoadNetwork:
        fast = cls()
        fast.graph = network.graph
        return fast

    def _tables(self):
        """(lane count, lane indexes, one row per lane: the floats of a straight lane, else the lane)."""
        n = sum(len(lanes) for to in self.graph.values() for lanes in to.values())
        cache = getattr(self, "_cache", None)
        if cache is not None and cache[0] == n:
            return cache
        indexes, rows = [], []
        for _from, to_dict in self.graph.items():
            for _to, ls in to_dict.items():
                for _id, lane in enumerate(ls):
                    indexes.append((_from, _to, _id))
                    if type(lane) is StraightLane:  # SineLane subclasses it
                        rows.append((*_start_and_direction(lane), float(lane.length), float(lane.heading)))
                    else:
                        rows.append(lane)
        self._cache = (n, indexes, rows)
        return self._cache

    def get_closest_lane_index(self, position: np.ndarray, heading: float | None = None):
        _, indexes, rows = self._tables()
        px, py = float(position[0]), float(position[1])
        h = None if heading is None else float(heading)
        pi, two_pi = _PI, _TWO_PI
        best, best_d = 0, _INF
        for k, row in enumerate(rows):
            if type(row) is tuple:
                sx, sy, dx, dy, length, lane_heading = row
                ex, ey = px - sx, py - sy
                s = ex * dx + ey * dy
                d = abs(ex * -dy + ey * dx) + max(s - length, 0) + max(0 - s, 0)
                if h is not None:
                    d = d + abs((h - lane_heading + pi) % two_pi - pi)
            else:
                d = row.distance_with_heading(position, heading)
            if d < best_d or k == 0:
                best, best_d = k, d
        return indexes[best]


class FastRoad(Road):
    """A :class:`Road` whose neighbour search and collision checks skip what certainly does not count
    (see the module docstring); a road built by highway-env becomes one with :meth:`adopt`."""

    @classmethod
    def adopt(cls, road: Road) -> FastRoad:
        """``road`` itself, now a :class:`FastRoad` (the class adds methods and a lane cache it builds on first use)."""
        road.__class__ = cls
        return road

    def _searched_lanes(self, lane_index) -> list[tuple[AbstractLane, float]]:
        """The lane ``lane_index`` and, with connected-lane search, the next and previous segments,
        each with the offset that maps its longitudinal coordinate onto the lane's (highway-env's order)."""
        lane = self.network.get_lane(lane_index)
        out: list[tuple[AbstractLane, float]] = [(lane, 0)]
        if not self.neighbour_vehicles_connected_lanes:
            return out
        _from, _to, _id = lane_index
        for next_lanes in self.network.graph.get(_to, {}).values():
            if _id < len(next_lanes):
                out.append((next_lanes[_id], lane.length))
            elif next_lanes:
                out.append((next_lanes[0], lane.length))
        for to_dict in self.network.graph.values():
            if _from in to_dict:
                prev_lanes = to_dict[_from]
                if not prev_lanes:
                    continue
                prev = prev_lanes[_id] if _id < len(prev_lanes) else prev_lanes[0]
                out.append((prev, -prev.length))
        return out

    def _box(self, lane: StraightLane) -> tuple[float, ...]:
        """``lane``'s start, direction and the bounds of ``on_lane(margin=1)``, widened by the margin, as floats."""
        boxes = self.__dict__.setdefault("_boxes", {})  # lanes hash by identity
        box = boxes.get(lane)
        if box is None:
            length = lane.VEHICLE_LENGTH
            box = boxes[lane] = (*_start_and_direction(lane), lane.width / 2 + 1 + _MARGIN, -length - _MARGIN,
                                 lane.length + length + _MARGIN)
        return box

    def neighbour_vehicles(self, vehicle, lane_index=None):
        """The vehicles just ahead of and just behind ``vehicle`` on ``lane_index`` (default: its own
        lane), as highway-env's :meth:`Road.neighbour_vehicles` finds them."""
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        searched = self._searched_lanes(lane_index)
        lane = searched[0][0]
        s = lane.local_coordinates(vehicle.position)[0]
        # certainly-off test on straight lanes only (a curved or sine lane: every vehicle gets the exact test)
        boxes = [self._box(ln) for ln, _ in searched] if all(type(ln) is StraightLane for ln, _ in searched) else []
        s_front = s_rear = None
        v_front = v_rear = None
        for v in self.vehicles + self.objects:
            if v is vehicle or isinstance(v, Landmark):
                continue
            if boxes:
                px, py = v.position.tolist()
                for sx, sy, dx, dy, half, lo, hi in boxes:
                    ex, ey = px - sx, py - sy
                    lon = ex * dx + ey * dy
                    if lo <= lon < hi and abs(ey * dx - ex * dy) <= half:
                        break
                else:
                    continue  # off every searched lane: highway-env's loop would skip it too
            for search_lane, offset in searched:
                s_v, lat_v = search_lane.local_coordinates(v.position)
                if not search_lane.on_lane(v.position, s_v, lat_v, margin=1):
                    continue
                s_v += offset
                if s <= s_v and (s_front is None or s_v <= s_front):
                    s_front, v_front = s_v, v
                if s_v < s and (s_rear is None or s_v > s_rear):
                    s_rear, v_rear = s_v, v
                break
        return v_front, v_rear

    def step(self, dt: float) -> None:
        """Step every vehicle, then test for collisions the pairs that may touch, in highway-env's order."""
        vehicles = self.vehicles
        for vehicle in vehicles:
            vehicle.step(dt)
        n = len(vehicles)
        near = np.zeros((n, n), dtype=bool)
        if n > 1:
            pos = np.array([v.position for v in vehicles], dtype=float).reshape(-1, 2)
            half = np.array([v.diagonal for v in vehicles], dtype=float) / 2
            reach = np.array([v.speed for v in vehicles], dtype=float) * dt
            gap = np.sqrt(((pos[None, :, :] - pos[:, None, :]) ** 2).sum(axis=-1))
            near = gap <= half[:, None] + half[None, :] + reach[:, None] + _MARGIN  # [i, j]: i's pre-check
        for i, vehicle in enumerate(vehicles):
            for j in range(i + 1, n):
                if near[i, j]:
                    vehicle.handle_collisions(vehicles[j], dt)
            for other in self.objects:
                vehicle.handle_collisions(other, dt)
