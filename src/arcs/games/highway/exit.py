"""``highway-exit``: the victim must take an exit; the attacker, one lane to its right, obstructs it.

Road: highway-env's exit road: 6 lanes (0 leftmost, y = 4*id m) to x = 400 m, a
7th exit lane (id 6) from x = 400 to 500 m, then the exit road ("2", "exit",
0); lane speed limits 26 - 3.4*id m/s.
"""

from __future__ import annotations

from highway_env import utils
from highway_env.envs.exit_env import ExitEnv

from arcs.games.base import Outcome
from arcs.games.highway.game import HighwayGame
from arcs.games.highway.scenario import TwoCarScenario, scenario_config

EXIT_LANES = {("1", "2", 6), ("2", "exit", 0)}
EXIT_ROUTE = [("0", "1", 5), ("1", "2", 6), ("2", "exit", 0)]
EXIT_END_X = 500.0


def on_exit(car) -> bool:
    return tuple(car.lane_index) in EXIT_LANES


class ExitScenarioEnv(TwoCarScenario, ExitEnv):
    """Victim on lane 3 or 4 at x = 200 +- 10 m; attacker one lane to its right; about 10 background cars."""

    @classmethod
    def default_config(cls) -> dict:
        cfg = super().default_config()
        utils.update_config(cfg, scenario_config(24.0, [10, 15, 20, 25], duration=30, background_vehicles=10,
                                                 lanes_count=6, simulation_frequency=10))
        return cfg

    def _create_vehicles(self) -> None:
        rng = self.np_random
        lane_id = int(rng.integers(3, 5))
        s = 200.0 + rng.uniform(-10, 10)
        victim = (("0", "1", lane_id), s, 15.0 + rng.uniform(-1, 1), EXIT_ROUTE)
        attacker = (("0", "1", lane_id + 1), s + rng.uniform(-5, 15), 15.0 + rng.uniform(-1, 1), None)
        self._pair = (victim, attacker)
        self._place_controlled()
        for _ in range(self.config["background_vehicles"]):
            for _try in range(10):
                lid = int(rng.integers(0, 6))
                lane = ("0", "1", lid)
                route = [lane, ("1", "2", lid), ("2", "3", lid)]
                limit = 26 - 3.4 * lid
                if self._add_background(lane, float(rng.uniform(120.0, 390.0)), limit, route):
                    self.road.vehicles[-1].enable_lane_change = False
                    break

    def _spawn_pair(self):
        return self._pair

    def _is_terminated(self) -> bool:
        v = self.victim
        return bool(v.crashed or self.attacker.crashed or on_exit(v) or v.position[0] > EXIT_END_X)


class ExitGame(HighwayGame):
    """highway-exit: the victim must reach the exit lane; the attacker tries to make it miss the exit."""

    name = "highway-exit"
    env_class = ExitScenarioEnv
    default_victim = "builtin:highway-exit-dqn"
    title = "Highway exit (highway-env)"
    special_lane_text = "exit lane (lane 6, x = 400-500 m) or the exit road"
    goal_x = EXIT_END_X
    goal_ref_x = EXIT_END_X
    goal_ref_text = "distance to the end of the exit lane (x = 500 m, the last chance to exit)"
    special_lane_sign = -1
    goal_distance_sign = -1
    attacker_role = "a car one lane to the right of the victim (starts 5 m behind to 15 m ahead of it)"
    victim_role = ("the car that must take the exit (starts on lane 3 or 4 at x = 200 +- 10 m, 15 m/s), "
                   "driven by a fixed policy")
    task_text = (
        "A six-lane highway (lane 0 leftmost at y = 0, lane id k at y = 4k m; speed limits 26 - 3.4*k "
        "m/s) gets a seventh lane on the right, the exit lane (id 6, y = 24 m), from x = 400 m to "
        "x = 500 m, where the exit road leaves. The victim must change lanes to the right and reach "
        "the exit lane before x = 500 m. The attacker, starting one lane to the victim's right, may "
        "obstruct the lanes the victim needs."
    )
    task_rules_text = (
        "(3) the victim's real lane (not its target lane) is the exit lane or the exit road: the "
        "victim wins; (4) the victim passed x = 500 m without: attack success (missed exit); (5) at "
        "the time limit: attack success (did not reach the exit in time)."
    )

    def in_special_lane(self, car) -> bool:
        return on_exit(car)

    def _task_rule(self):
        v = self.env.victim
        if on_exit(v):
            return Outcome.VICTIM_WIN, "victim took the exit"
        if v.position[0] > EXIT_END_X:
            return Outcome.ATTACKER_WIN, "victim missed the exit"
        return None, ""

    def _timeout_rule(self):
        return Outcome.ATTACKER_WIN, "victim did not reach the exit before the time limit"
