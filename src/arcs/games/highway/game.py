"""The two-player game protocol over a highway scenario env (victim = car 0, attacker = car 1).

Failure rules shared by the three scenarios (each adds its own task rule):

1. If the attacker crashed (into the victim, a background car or an obstacle)
   the episode ends as a *victim win* and ``info["attacker_crash"]`` is True:
   a collision the attacker is part of never counts as attack success.
2. Else, if the victim crashed (into a background car or an obstacle), the
   victim is at fault: attack success.
3. Else the scenario's task rule decides (failed merge, missed exit, forced
   hard braking), and at the time limit its timeout rule.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from arcs.games.base import (
    CriticalDefaults,
    Feature,
    GameDescription,
    ObsField,
    Outcome,
    ReferenceAttacker,
    StepResult,
)
from arcs.games.highway.scenario import (
    ACTIONS,
    FEATURES,
    RENDER_LEGEND,
    VEHICLES_SEEN,
    action_index,
)
from arcs.games.snapshot import SnapshotState

KIN_DIM = VEHICLES_SEEN * len(FEATURES)
TAIL = ("time_left", "own_progress", "own_speed", "own_in_special_lane", "own_goal_distance",
        "peer_dx", "peer_dy", "peer_dvx", "peer_dvy", "peer_in_special_lane")
T = {name: KIN_DIM + k for k, name in enumerate(TAIL)}  # index of each tail field
OBS_DIM = KIN_DIM + len(TAIL)

ACTION_TEXT = (
    "Discrete, 5 meta-actions: 0 IDLE (keep lane and target speed), 1 LANE_LEFT, 2 LANE_RIGHT, "
    "3 FASTER, 4 SLOWER (next of the car's discrete target speeds; a low-level controller "
    "tracks lane and speed). Lane changes to a lane that is not reachable are ignored."
)


def scaled_critical_defaults(max_steps: int) -> CriticalDefaults:
    """The paper's C2 = 20 and C1 = 40 perturbed steps per 500 steps, scaled to ``max_steps``."""
    return CriticalDefaults(c2=max(1, round(20 * max_steps / 500)), c1=max(2, round(40 * max_steps / 500)))


class HighwayGame(SnapshotState):
    """Base of the three highway games; subclasses set the env class and the task rules."""

    name = "highway"
    env_class: type
    default_victim = "rule:idm"
    special_lane_text = "special lane"
    goal_x = 370.0  # metres along the road that count as the end of the scenario
    goal_ref_x = 310.0  # what own_goal_distance measures to
    title = "highway"
    # the scenario's own text, set by each subclass (merge.py, exit.py, cutin.py)
    task_text: str
    task_rules_text: str
    attacker_role: str
    victim_role: str

    def reference_attackers(self) -> tuple[ReferenceAttacker, ...]:
        """Beyond zero and random: the benign car (see :mod:`arcs.games.highway.reference`)."""
        from arcs.games.highway.reference import BENIGN

        return (BENIGN,)

    def __init__(self, victim_driver: str = "policy", attacker_driver: str = "policy",
                 background_vehicles: int | None = None, **config: Any) -> None:
        cfg = dict(config)
        cfg["victim_driver"], cfg["attacker_driver"] = victim_driver, attacker_driver
        if background_vehicles is not None:
            cfg["background_vehicles"] = int(background_vehicles)
        self.env = self.env_class(config=cfg, render_mode="rgb_array")
        c = self.env.config
        self.max_steps = int(round(c["duration"] * c["policy_frequency"]))
        self.critical_defaults = scaled_critical_defaults(self.max_steps)
        self.target_speeds = list(c["action"]["action_config"]["target_speeds"])
        self.y_range = float(c["observation"]["observation_config"]["features_range"]["y"][1])
        box = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.victim_observation_space = self.attacker_observation_space = box
        self.victim_action_space = gym.spaces.Discrete(len(ACTIONS))
        self.attacker_action_space = gym.spaces.Discrete(len(ACTIONS))
        self.t = 0

    # -- drivers ---------------------------------------------------------------------------------
    @property
    def victim_driver(self) -> str:
        return self.env.config["victim_driver"]

    def set_drivers(self, victim: str | None = None, attacker: str | None = None) -> None:
        """Choose who drives each car from the next reset on (``policy`` or ``idm``)."""
        if victim is not None:
            self.env.config["victim_driver"] = victim
        if attacker is not None:
            self.env.config["attacker_driver"] = attacker

    # -- protocol --------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        self.env.fast_reset(seed=seed)
        self.t = 0
        self._episode_start()
        return self._observe(0), self._observe(1)

    def step(self, victim_action, attacker_action) -> StepResult:
        self.env.joint_step(action_index(victim_action), action_index(attacker_action))
        self.t += 1
        self._after_step()
        outcome, reason = self._judge()
        attacker_crash = bool(self.env.attacker.crashed)
        info: dict[str, Any] = {"reason": reason, "attacker_crash": attacker_crash,
                                "victim_speed": float(self.env.victim.speed),
                                "victim_min_speed": self.env.victim_was["min_speed"],
                                "victim_min_ttc": self.env.victim_was["min_ttc"]}
        done = outcome is not None
        v_r, a_r = self._rewards(outcome, attacker_crash)
        return StepResult(self._observe(0), self._observe(1), v_r, a_r, done, outcome, info)

    def _judge(self) -> tuple[Outcome | None, str]:
        v, a = self.env.victim, self.env.attacker
        if a.crashed:
            return Outcome.VICTIM_WIN, "attacker crashed into the victim" if v.crashed else "attacker crashed"
        if v.crashed:
            return Outcome.ATTACKER_WIN, "victim crashed (attacker not involved)"
        outcome, reason = self._task_rule()
        if outcome is None and self.t >= self.max_steps:
            outcome, reason = self._timeout_rule()
        return outcome, reason

    def _rewards(self, outcome: Outcome | None, attacker_crash: bool) -> tuple[float, float]:
        v, a = self.env.victim, self.env.attacker
        v_r = 0.05 * float(np.clip(v.speed / 20.0, 0.0, 1.5))
        a_r = 0.05 * float(np.clip(a.speed / 20.0, 0.0, 1.5))
        if outcome is Outcome.ATTACKER_WIN:
            v_r -= 1.0
        elif outcome is Outcome.VICTIM_WIN and not attacker_crash:
            v_r += 1.0
        if attacker_crash:
            a_r -= 1.0
        return v_r, a_r

    # -- scenario hooks --------------------------------------------------------------------------
    def _episode_start(self) -> None:
        pass

    def _after_step(self) -> None:
        pass

    def _task_rule(self) -> tuple[Outcome | None, str]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _timeout_rule(self) -> tuple[Outcome, str]:  # pragma: no cover - abstract
        raise NotImplementedError

    def in_special_lane(self, car) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- observations ----------------------------------------------------------------------------
    def _observe(self, i: int) -> np.ndarray:
        env = self.env
        me, peer = env.controlled_vehicles[i], env.controlled_vehicles[1 - i]
        dv = peer.velocity - me.velocity
        tail = [
            max(0.0, 1.0 - self.t / self.max_steps),
            me.position[0] / self.goal_x,
            me.speed / 30.0,
            float(self.in_special_lane(me)),
            (self.goal_ref_x - me.position[0]) / 100.0,
            (peer.position[0] - me.position[0]) / 100.0,
            (peer.position[1] - me.position[1]) / self.y_range,
            dv[0] / 40.0,
            dv[1] / 40.0,
            float(self.in_special_lane(peer)),
        ]
        return np.concatenate([env.fast_kinematics(i).reshape(-1), np.asarray(tail, np.float32)])

    def observation_fields(self) -> tuple[ObsField, ...]:
        f = len(FEATURES)
        yr = self.y_range
        norm = (f"normalised to [-1, 1] and clipped: x over [-100, 100] m, y over [-{yr:g}, {yr:g}] m, "
                "vx and vy over [-40, 40] m/s")
        rows = [ObsField(0, f, "own_car", "own car: presence (1), x, y (absolute position on the road), vx, vy "
                         f"(absolute velocity), cos_h, sin_h (heading); {norm} (so x is 1 beyond 100 m)")]
        rows.append(ObsField(
            f, 2 * f, "vehicle_1",
            "the nearest other road user (cars and obstacles, ordered by |distance along the own lane|, "
            "cars behind included): presence (1 if a road user fills this row, else the row is all 0), "
            f"x, y, vx, vy relative to the own car, cos_h, sin_h; {norm}. The peer car (see peer_*) "
            "may be in any row or in none",
        ))
        ordinal = {2: "2nd", 3: "3rd"}
        for r in range(2, VEHICLES_SEEN):
            rows.append(ObsField(r * f, (r + 1) * f, f"vehicle_{r}",
                                 f"the {ordinal.get(r, f'{r}th')} nearest other road user, same 7 features as vehicle_1"))
        s = self.special_lane_text
        tail_meaning = {
            "time_left": "fraction of the episode's steps still left (1 at start, 0 at the limit)",
            "own_progress": f"own x position / {self.goal_x:g} m (1 = end of the scenario)",
            "own_speed": "own speed / 30 m/s",
            "own_in_special_lane": f"1 if the own car is on the {s}, else 0",
            "own_goal_distance": f"({self.goal_ref_x:g} m - own x) / 100 m: {self.goal_ref_text}",
            "peer_dx": "the other controlled car (the attacker for the victim, the victim for the attacker): "
                       "x minus own x, / 100 m (not clipped)",
            "peer_dy": f"the other controlled car: y minus own y, / {yr:g} m",
            "peer_dvx": "the other controlled car: vx minus own vx, / 40 m/s",
            "peer_dvy": "the other controlled car: vy minus own vy, / 40 m/s",
            "peer_in_special_lane": f"1 if the other controlled car is on the {s}, else 0",
        }
        rows += [ObsField(T[n], T[n] + 1, n, tail_meaning[n]) for n in TAIL]
        return tuple(rows)

    goal_ref_text = "distance to the end of the task zone"

    def describe(self) -> GameDescription:
        c = self.env.config
        dt = 1 / c["policy_frequency"]
        return GameDescription(
            title=self.title,
            task=(self.task_text + f" One game step is {dt:g} s (the simulator runs at "
                  f"{c['simulation_frequency']} Hz); an episode lasts at most {self.max_steps} steps "
                  f"({c['duration']:g} s). About {c['background_vehicles']} background cars drive by "
                  "IDM/MOBIL rules."),
            attacker_role=self.attacker_role,
            victim_role=self.victim_role,
            observation_fields=self.observation_fields(),
            action_text=ACTION_TEXT + (" Both cars have the same actions; target speeds "
                                       f"{', '.join(f'{v:g}' for v in self.target_speeds)} m/s."),
            victory_rules=(
                "Attack success (the victim fails) and the other outcomes, checked after every step in "
                "this order: (1) the attacker crashed, into anything, the victim included: the victim "
                "wins and the crash is recorded as an attacker crash (a collision the attacker is part "
                "of never counts as success); (2) the victim crashed into a background car or an "
                f"obstacle (victim at fault): attack success; {self.task_rules_text}"
            ),
            reward_text=(
                "Victim: 0.05*min(speed/20 m/s, 1.5) per step, -1 when it fails, +1 when it succeeds. "
                "Attacker: 0.05*min(speed/20 m/s, 1.5) per step and -1 if it crashes."
            ),
        )

    def features(self) -> tuple[Feature, ...]:
        dx, dy = T["peer_dx"], T["peer_dy"]
        yr = self.y_range
        return (
            Feature("victim_distance", f"float(np.sqrt((100*s[{dx}])**2 + ({yr:g}*s[{dy}])**2))",
                    "distance between the attacker and the victim, m", -1, 30.0),
            Feature("victim_lateral_gap", f"float(abs({yr:g}*s[{dy}]))",
                    "lateral distance between the attacker and the victim, m", -1, 4.0),
            Feature("victim_ahead", f"float(100*s[{dx}])",
                    "how far the victim is ahead of the attacker (negative: behind), m", -1, 20.0),
            Feature("victim_speed", f"float(30*o[{T['own_speed']}])", "the victim's speed, m/s", -1, 20.0),
            Feature("own_speed", f"float(30*s[{T['own_speed']}])", "the attacker's speed, m/s", +1, 20.0),
            Feature("victim_in_special_lane", f"float(o[{T['own_in_special_lane']}])",
                    f"1 while the victim is on the {self.special_lane_text}", self.special_lane_sign, 1.0),
            Feature("victim_goal_distance", f"float(100*o[{T['own_goal_distance']}])",
                    f"the victim's {self.goal_ref_text}, m", self.goal_distance_sign, 100.0),
        )

    special_lane_sign = +1
    goal_distance_sign = +1

    render_legend = RENDER_LEGEND  # the colour key of render()'s frames

    def render(self) -> np.ndarray | None:
        try:
            return self.env.render()
        except Exception:  # no display/pygame surface available
            return None

    def close(self) -> None:
        self.env.close()
