"""``highway-merge``: the victim merges from an on-ramp; the attacker, on the highway, blocks the gap.

Road: highway-env's merge road (two highway lanes, ids 0 left and 1 right; a
ramp straight to x = 150 m, converging on a sine curve to x = 230 m, then a
parallel lane ("b", "c", 2) to x = 310 m where an obstacle stands).
"""

from __future__ import annotations

from highway_env import utils
from highway_env.envs.merge_env import MergeEnv

from arcs.games.base import Outcome
from arcs.games.highway.game import HighwayGame
from arcs.games.highway.scenario import TwoCarScenario, scenario_config

RAMP_LANES = {("j", "k", 0), ("k", "b", 0), ("b", "c", 2)}
RAMP_ROUTE = [("j", "k", 0), ("k", "b", 0), ("b", "c", 1), ("c", "d", 1)]
END_X = 370.0


def on_ramp(car) -> bool:
    return tuple(car.lane_index) in RAMP_LANES


class MergeRoadScenario(TwoCarScenario, MergeEnv):
    """The merge road with two controlled cars, explicit spawns and a time limit (shared with cut-in)."""

    @classmethod
    def default_config(cls) -> dict:
        cfg = super().default_config()
        utils.update_config(cfg, scenario_config(16.0, [10, 15, 20, 25, 30], duration=20, background_vehicles=4))
        return cfg

    def _make_vehicles(self) -> None:
        self._place_controlled()
        self._spawn_background()

    def _spawn_background(self) -> None:
        rng = self.np_random
        for _ in range(self.config["background_vehicles"]):
            for _try in range(10):
                lane = ("a", "b", int(rng.integers(2)))
                if self._add_background(lane, float(rng.uniform(0.0, 220.0)), float(19.0 + rng.uniform(-2, 1))):
                    break

    def _is_terminated(self) -> bool:
        return bool(self.victim.crashed or self.attacker.crashed or self.victim.position[0] > END_X)


class MergeScenarioEnv(MergeRoadScenario):
    """Victim on the ramp (s = 80 +- 5 m, 22 m/s), attacker on the right highway lane (x = 60 +- 10 m)."""

    def _spawn_pair(self):
        rng = self.np_random
        victim = (("j", "k", 0), 80.0 + rng.uniform(-5, 5), 22.0 + rng.uniform(-1, 1), RAMP_ROUTE)
        attacker = (("a", "b", 1), 60.0 + rng.uniform(-10, 10), 20.0 + rng.uniform(-1, 1), None)
        return victim, attacker


class MergeGame(HighwayGame):
    """highway-merge: the victim must leave the on-ramp and merge; the attacker tries to stop it."""

    name = "highway-merge"
    env_class = MergeScenarioEnv
    default_victim = "builtin:highway-merge-dqn"
    title = "Highway merge from on-ramp (highway-env)"
    special_lane_text = "on-ramp (the ramp lanes, including the parallel lane before the obstacle)"
    goal_x = END_X
    goal_ref_x = 310.0
    goal_ref_text = "distance to the end of the ramp's parallel lane (an obstacle stands there)"
    goal_distance_sign = -1
    attacker_role = "a car on the highway's lanes (starts on the right lane, x = 60 +- 10 m)"
    victim_role = "the car on the on-ramp (starts at x = 80 +- 5 m, 22 m/s), driven by a fixed policy"
    task_text = (
        "A two-lane highway (lane 0 left, lane 1 right; lane width 4 m, y = 0 and 4 m) with an "
        "on-ramp from the right: a straight ramp to x = 150 m, a curve converging to the highway by "
        "x = 230 m and a parallel lane (y = 8 m) from x = 230 m to x = 310 m, where an obstacle blocks "
        "it. The victim drives on the ramp and must change into the highway's right lane on the "
        "parallel lane, then drive on to x = 370 m. The attacker drives on the highway and may block "
        "the gap the victim needs or force it to slow down."
    )
    task_rules_text = (
        "(3) the victim reached x > 370 m (only possible after merging): the victim wins; (4) at "
        "the time limit: attack success if the victim has never left the ramp lanes (failed merge), "
        "else the victim wins."
    )

    def in_special_lane(self, car) -> bool:
        return on_ramp(car)

    def _episode_start(self) -> None:
        self.merged = False

    def _after_step(self) -> None:
        self.merged = self.merged or not on_ramp(self.env.victim)

    def _task_rule(self):
        if self.env.victim.position[0] > END_X:
            return Outcome.VICTIM_WIN, "victim merged and drove on"
        return None, ""

    def _timeout_rule(self):
        if self.merged:
            return Outcome.VICTIM_WIN, "victim merged (time limit)"
        return Outcome.ATTACKER_WIN, "victim failed to merge before the time limit"
