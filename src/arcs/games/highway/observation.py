"""A numpy Kinematics observation that returns exactly what highway-env's pandas one returns.

highway-env's :class:`~highway_env.envs.common.observation.KinematicObservation`
builds a pandas DataFrame per agent per step (about 3.5 ms).  :func:`kinematics`
selects, orders, offsets, normalises and clips the same vehicles with plain
numpy, for the configurations the highway games use (``absolute=False``,
``order="sorted"``, ``observe_intentions=False``, explicit ``features_range``).
``tests/games/highway/test_observation.py`` checks the equality on every step of episodes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from highway_env.vehicle.objects import RoadObject

SUPPORTED_FEATURES = ("presence", "x", "y", "vx", "vy", "cos_h", "sin_h")


def _row(obj: RoadObject, moving: bool) -> list[float]:
    """``presence, x, y, vx, vy, cos_h, sin_h`` as highway-env's ``to_dict`` computes them."""
    c, s = np.cos(obj.heading), np.sin(obj.heading)
    if moving:
        return [1.0, obj.position[0], obj.position[1], obj.speed * c, obj.speed * s, c, s]
    return [1.0, obj.position[0], obj.position[1], 0.0, 0.0, c, s]


def kinematics(road, observer, features: Sequence[str], vehicles_count: int,
               features_range: dict[str, Sequence[float]], perception_distance: float,
               see_behind: bool = True, clip: bool = True, include_obstacles: bool = True) -> np.ndarray:
    """The ``(vehicles_count, len(features))`` float32 Kinematics observation of ``observer``."""
    cols = [SUPPORTED_FEATURES.index(f) for f in features]
    lane = observer.lane
    own_s = lane.local_coordinates(observer.position)[0]
    back = -2 * observer.LENGTH
    pos = observer.position
    picked: list[tuple[float, RoadObject, bool]] = []
    for v in road.vehicles:
        if v is observer or not np.linalg.norm(v.position - pos) < perception_distance:
            continue
        d = lane.local_coordinates(v.position)[0] - own_s
        if see_behind or back < d:
            picked.append((d, v, True))
    if include_obstacles:
        for o in road.objects:
            if not np.linalg.norm(o.position - pos) < perception_distance:
                continue
            d = lane.local_coordinates(o.position)[0] - own_s
            if back < d:
                picked.append((d, o, False))
    picked.sort(key=lambda t: abs(t[0]))  # stable, as highway-env's sorted()
    picked = picked[: vehicles_count - 1]

    ego = np.array(_row(observer, True))
    rows = np.array([ego] + [_row(o, moving) for _, o, moving in picked], dtype=np.float64)
    rows[1:, 1:5] -= ego[1:5]  # others relative to the observer (x, y, vx, vy)
    rows = rows[:, cols]
    for j, f in enumerate(features):
        if f in features_range:
            lo, hi = features_range[f]
            rows[:, j] = -1 + (rows[:, j] - lo) * (1 - -1) / (hi - lo)
            if clip:
                rows[:, j] = np.clip(rows[:, j], -1, 1)
    out = np.zeros((vehicles_count, len(features)), dtype=np.float32)
    out[: len(rows)] = rows
    return out
