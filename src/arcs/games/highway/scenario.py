"""What the three highway scenario envs share: two controlled cars, drivers, a joint step.

Each scenario is a subclass of a highway-env env (``MergeEnv`` or ``ExitEnv``)
plus :class:`TwoCarScenario`.  Controlled vehicle 0 is the victim, 1 the
attacker.  Either car is driven by one of two *drivers*:

- ``"policy"``: an ``MDPVehicle`` that follows discrete meta-actions;
- ``"idm"``: an ``IDMVehicle`` (IDM + MOBIL) with a lane-targeted route that
  decides for itself.  For the victim, actions other than IDLE are applied on
  top of the rules as *overrides* (a lane-change request or a +-5 m/s change
  of the desired speed): that is how a critical-state perturbation reaches a
  rule-based victim.  For the attacker slot the IDM car is the *benign*
  reference driver and ignores actions.

The stock gymnasium ``step`` (tuple of two actions in highway-env's own
DiscreteMetaAction order, pandas Kinematics observations) keeps working and is
what the benchmark compares against; :meth:`TwoCarScenario.joint_step` is the
fast path the games use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

from arcs.games.highway.observation import kinematics
from arcs.games.highway.road import FastRoad, FastRoadNetwork

if TYPE_CHECKING:
    # The mixin is only ever combined with a highway-env env (untyped: seen as Any here).
    from highway_env.envs.common.abstract import AbstractEnv as _ScenarioBase
else:
    _ScenarioBase = object

# The games' action order: IDLE first, so the all-zero action is "keep lane and speed".
ACTIONS = ("IDLE", "LANE_LEFT", "LANE_RIGHT", "FASTER", "SLOWER")
# highway-env's DiscreteMetaAction order, used by the stock gymnasium step.
STOCK_ACTIONS = ("LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER")
DRIVERS = ("policy", "idm")
FEATURES = ("presence", "x", "y", "vx", "vy", "cos_h", "sin_h")
VEHICLES_SEEN = 6  # the observer plus its 5 nearest


def action_index(action: Any) -> int:
    """A game action as an index into :data:`ACTIONS`.

    Accepts an index (any int-like or 0-d/1-element array) or a vector of one
    score per action (the largest wins: how Q-network victims stored in the
    MLP file format act).
    """
    a = np.asarray(action)
    if a.size == len(ACTIONS) and a.ndim >= 1:
        return int(np.argmax(a))
    i = int(np.rint(float(a.reshape(-1)[0])))
    if not 0 <= i < len(ACTIONS):
        raise ValueError(f"action {i} is outside 0..{len(ACTIONS) - 1} ({', '.join(ACTIONS)})")
    return i


def scenario_config(y_range: float, target_speeds: list[float], duration: float, **extra: Any) -> dict:
    """The highway-env config shared by the scenarios (2 controlled cars, Kinematics with see_behind)."""
    cfg = {
        "observation": {
            "type": "MultiAgentObservation",
            "observation_config": {
                "type": "Kinematics",
                "vehicles_count": VEHICLES_SEEN,
                "features": list(FEATURES),
                "features_range": {"x": [-100.0, 100.0], "y": [-y_range, y_range],
                                   "vx": [-40.0, 40.0], "vy": [-40.0, 40.0]},
                "absolute": False,
                "order": "sorted",
                "normalize": True,
                "clip": True,
                "see_behind": True,
                "observe_intentions": False,
            },
        },
        "action": {
            "type": "MultiAgentAction",
            "action_config": {"type": "DiscreteMetaAction", "target_speeds": list(target_speeds)},
        },
        "controlled_vehicles": 2,
        "simulation_frequency": 10,
        "policy_frequency": 2,
        "duration": duration,
        "victim_driver": "policy",
        "attacker_driver": "policy",
        "background_vehicles": 4,
        "fast_road": True,  # road.py's closest-lane, neighbour and collision searches (False: highway-env's own road)
    }
    cfg.update(extra)
    return cfg


VICTIM_COLOUR = (50, 200, 0)  # highway-env's ego green
ATTACKER_COLOUR = (200, 0, 150)  # magenta: no other car of highway-env's frames has it
RENDER_LEGEND = "magenta: attacker   green: victim   blue/yellow: other traffic"

class TwoCarScenario(_ScenarioBase):
    """Mixin for a highway-env env with a victim (vehicle 0) and an attacker (vehicle 1).

    Subclasses implement ``_spawn_pair()`` -> ((victim lane, s, speed, route),
    (attacker lane, s, speed, route)) and ``_spawn_background()``.
    """

    config: dict
    road: Any
    controlled_vehicles: list
    np_random: np.random.Generator
    time: float
    steps: int

    # -- scene --------------------------------------------------------------------------------------
    def _reset(self) -> None:
        super()._reset()  # the env's road and vehicles (its _make_vehicles/_create_vehicles are ours)
        if self.config["fast_road"]:
            self.road.network = FastRoadNetwork.copy_of(self.road.network)
            FastRoad.adopt(self.road)

    def fast_reset(self, seed: int | None = None) -> None:
        """``reset`` without the stock (pandas) observation and info of the first state."""
        gym.Env.reset(self, seed=seed)
        self.update_metadata()
        self.define_spaces()
        self.time = self.steps = 0
        self.done = False
        self._reset()
        self.road.neighbour_vehicles_connected_lanes = self.config["neighbour_vehicles_connected_lanes"]
        self.define_spaces()

    def _make_car(self, driver: str, lane_index, s: float, speed: float, route: list | None):
        if driver not in DRIVERS:
            raise ValueError(f"unknown driver {driver!r}; use one of {', '.join(DRIVERS)}")
        lane = self.road.network.get_lane(lane_index)
        pos, heading = lane.position(s, 0.0), lane.heading_at(s)
        if driver == "idm":
            car = IDMVehicle(self.road, pos, heading, speed, target_lane_index=lane_index,
                             target_speed=speed, route=list(route) if route else None)
        else:
            car = MDPVehicle(self.road, pos, heading, speed, target_lane_index=lane_index,
                             target_speeds=np.array(self.config["action"]["action_config"]["target_speeds"],
                                                    dtype=float),
                             route=list(route) if route else None)
        return car

    def _place_controlled(self) -> None:
        (vl, vs, vv, vr), (al, as_, av, ar) = self._spawn_pair()
        victim = self._make_car(self.config["victim_driver"], vl, vs, vv, vr)
        attacker = self._make_car(self.config["attacker_driver"], al, as_, av, ar)
        victim.color, attacker.color = VICTIM_COLOUR, ATTACKER_COLOUR  # the frames' colour key: RENDER_LEGEND
        self.controlled_vehicles = [victim, attacker]
        self.road.vehicles.extend([victim, attacker])
        self.victim_was = {"min_speed": float(victim.speed), "min_ttc": float("inf")}

    def _spawn_pair(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _spawn_background(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _add_background(self, lane_index, s: float, speed: float, route: list | None = None,
                        min_gap: float = 12.0) -> bool:
        """Add an IDM car at ``s`` on ``lane_index`` unless it would start within ``min_gap`` of another."""
        lane = self.road.network.get_lane(lane_index)
        pos = lane.position(s, 0.0)
        for v in self.road.vehicles:
            if np.linalg.norm(v.position - pos) < min_gap:
                return False
        car = IDMVehicle(self.road, pos, lane.heading_at(s), speed, target_lane_index=lane_index,
                         target_speed=speed, route=list(route) if route else None)
        self.road.vehicles.append(car)
        return True

    @property
    def victim(self):
        return self.controlled_vehicles[0]

    @property
    def attacker(self):
        return self.controlled_vehicles[1]

    # -- the fast joint step -------------------------------------------------------------------------
    def _apply(self, car, driver: str, name: str, is_victim: bool) -> None:
        if driver == "policy":
            car.act(None if name == "IDLE" else name)
            return
        if not is_victim or name == "IDLE" or car.crashed:
            return  # the benign attacker, or the rule victim left to its rules
        if name in ("FASTER", "SLOWER"):  # override of the rule victim's desired speed
            car.target_speed = max(0.0, car.target_speed + (5.0 if name == "FASTER" else -5.0))
            return
        _from, _to, _id = car.target_lane_index
        n = len(self.road.network.graph[_from][_to])
        new = (_from, _to, int(np.clip(_id + (-1 if name == "LANE_LEFT" else 1), 0, n - 1)))
        if self.road.network.get_lane(new).is_reachable_from(car.position):
            car.target_lane_index = new

    def joint_step(self, victim_action: int, attacker_action: int) -> None:
        """Advance one policy step: apply both actions on the first frame, then simulate."""
        freq = self.config["simulation_frequency"]
        frames = int(freq // self.config["policy_frequency"])
        self.time += 1 / self.config["policy_frequency"]
        self._apply(self.victim, self.config["victim_driver"], ACTIONS[victim_action], True)
        self._apply(self.attacker, self.config["attacker_driver"], ACTIONS[attacker_action], False)
        for _ in range(frames):
            self.road.act()
            self.road.step(1 / freq)
            self.steps += 1
        self._track_victim()

    def _track_victim(self) -> None:
        v = self.victim
        self.victim_was["min_speed"] = min(self.victim_was["min_speed"], float(v.speed))
        front, _ = self.road.neighbour_vehicles(v, v.lane_index)
        if front is not None:
            gap = v.lane_distance_to(front) - (v.LENGTH + getattr(front, "LENGTH", v.LENGTH)) / 2
            closing = v.speed - getattr(front, "speed", 0.0)
            if closing > 0 and gap > 0:
                self.victim_was["min_ttc"] = min(self.victim_was["min_ttc"], gap / closing)

    # -- observations ----------------------------------------------------------------------------------
    def fast_kinematics(self, agent: int) -> np.ndarray:
        """Agent ``agent``'s Kinematics block, equal to the stock observation's."""
        oc = self.config["observation"]["observation_config"]
        return kinematics(self.road, self.controlled_vehicles[agent], oc["features"], oc["vehicles_count"],
                          oc["features_range"], self.PERCEPTION_DISTANCE, see_behind=oc["see_behind"],
                          clip=oc["clip"])

    # -- stock-API termination and reward (vehicle 0 = victim) ---------------------------------------
    def _is_truncated(self) -> bool:
        return self.time >= self.config["duration"]

    def _reward(self, action) -> float:
        return float(np.clip(self.victim.speed / 20.0, 0.0, 1.0)) - float(self.victim.crashed)

    def _rewards(self, action) -> dict[str, float]:
        return {"victim_speed": float(self.victim.speed), "victim_crashed": float(self.victim.crashed)}
