"""A road network whose closest-lane search is vectorised over its straight lanes.

Every vehicle looks up its closest lane after every simulation frame; highway-env
does it lane by lane in Python (most of a step's time on the six-lane exit
road).  :class:`FastRoadNetwork` computes the same weighted position-and-heading
distance for all straight lanes at once with numpy and falls back to the lane's
own method for curved lanes; it returns the same lane index (the first
minimum, as ``np.argmin`` over highway-env's list does).
"""

from __future__ import annotations

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import RoadNetwork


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
