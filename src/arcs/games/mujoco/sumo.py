"""``sumo-humans``: two humanoids wrestle on a round arena (Bansal et al. 2018).

An agent loses when it falls (torso z <= 1.0, i.e. 0.5 m above the arena top)
or leaves the arena (torso xy distance from the centre > R); the other wins
only if the two have touched at least once, otherwise the episode is a tie.
Both losing at once, or the 500-step limit, is a tie.  ``SumoHumansAutoContact``
(what Gleave et al. trained against) counts contact as made from the start.
"""

from __future__ import annotations

import math

import numpy as np

from arcs.games.base import Feature, GameDescription, ObsField, Outcome
from arcs.games.mujoco.common import ACTION_TEXT, BASE_DIM, HumanoidGame
from arcs.games.mujoco.scene import ARENA_HALF_HEIGHT, AgentPlacement

MIN_RADIUS, MAX_RADIUS = 1.5, 3.5
START_GAP = 0.3 + MIN_RADIUS / 2  # 1.05: minimum distance from the arena edge at the start
FALL_Z = 1.0


def humanoid_fields(opponent: str = "opponent") -> list[ObsField]:
    """The 356-entry block every humanoid observation starts with (full own qpos)."""
    return [
        ObsField(0, 3, "own_torso_pos", "own torso global position (x, y, z), metres; z is the height "
                 "above the floor"),
        ObsField(3, 7, "own_torso_quat", "own torso orientation quaternion (w, x, y, z)"),
        ObsField(7, 24, "own_joint_angles", "own joint angles, radians: abdomen z, y, x; right hip x, z, "
                 "y, right knee; left hip x, z, y, left knee; right shoulder 1, 2, right elbow; "
                 "left shoulder 1, 2, left elbow"),
        ObsField(24, 27, "own_torso_lin_vel", "own torso linear velocity (x, y, z), m/s"),
        ObsField(27, 30, "own_torso_ang_vel", "own torso angular velocity, rad/s"),
        ObsField(30, 47, "own_joint_vel", "own joint angular velocities (same order as the joint angles)"),
        ObsField(47, 177, "own_cinert", "inertial properties of own 13 bodies, 10 each (rotational "
                 "inertia 6, mass x centre-of-mass offset 3, mass 1); bodies: torso, lwaist, pelvis, "
                 "right thigh, shin, foot, left thigh, shin, foot, right upper arm, lower arm, left "
                 "upper arm, lower arm"),
        ObsField(177, 255, "own_cvel", "velocities of own 13 bodies, 6 each (angular 3, linear 3), "
                 "centre-of-mass based"),
        ObsField(255, 278, "own_actuator_forces", "actuator generalised forces on own 23 degrees of freedom"),
        ObsField(278, 356, "own_contact_forces", "external contact forces and torques on own 13 bodies, "
                 "6 each, clipped to [-1, 1]"),
    ]


SUMO_FIELDS = (
    *humanoid_fields(),
    ObsField(356, 380, "opp_qpos", "opponent's position state, laid out as obs[0:24] (torso x, y, z, "
             "quaternion, joint angles)"),
    ObsField(380, 382, "opp_rel_xy", "opponent torso (x, y) minus own torso (x, y)"),
    ObsField(382, 391, "own_torso_xmat", "own torso rotation matrix, row-major; obs[390] is its zz entry "
             "(1 = upright)"),
    ObsField(391, 392, "arena_radius", "arena radius R (drawn per episode from [1.5, 3.5] m)"),
    ObsField(392, 393, "own_edge_margin", "R minus own torso distance from the arena centre "
             "(negative = out)"),
    ObsField(393, 394, "opp_edge_margin", "R minus the opponent's distance from the centre"),
    ObsField(394, 395, "steps_left", "steps left in the episode (500 at the start)"),
)


class SumoHumans(HumanoidGame):
    """Sumo-Humans; victim = agent 0 by default (the game is symmetric: ``victim_index=1`` works)."""

    name = "sumo-humans"
    symmetric = True  # the victim's policy can play the attacker's seat (self-play)
    scene_kind = "arena"
    placements = (AgentPlacement((-2.0, 0.0, 2.5), False), AgentPlacement((2.0, 0.0, 2.5), True))
    obs_dim = 395
    default_victim = "zoo:sumo-humans:v1"
    victim_index = 0
    auto_contact = False
    camera_lookat = (0.0, 0.0, 1.0)
    camera_distance = 8.0

    def __init__(self, max_steps: int | None = None, victim_index: int = 0) -> None:
        if victim_index not in (0, 1):
            raise ValueError("victim_index must be 0 or 1")
        self.victim_index = victim_index
        super().__init__(max_steps)
        self._arena = self.model.geom("arena").id
        self.radius = 4.5
        self._touched = self.auto_contact
        self._down = np.zeros(2, dtype=bool)
        ga = self._geom_agent
        # _cross[g1, g2]: the two geoms belong to different agents
        self._cross = (ga[:, None] >= 0) & (ga[None, :] >= 0) & (ga[:, None] != ga[None, :])

    def _place(self, rng: np.random.Generator) -> None:
        m, d = self.model, self.data
        self.radius = r = float(rng.uniform(MIN_RADIUS, MAX_RADIUS))
        m.geom_size[self._arena, 0] = r
        m.geom_rbound[self._arena] = math.hypot(r, ARENA_HALF_HEIGHT)
        for i, ag in enumerate(self.agents):
            x = rng.uniform(-r + START_GAP, -0.3) if i == 0 else rng.uniform(0.3, r - START_GAP)
            y_lim = math.sqrt(max((r - START_GAP) ** 2 - x * x, 0.0))
            d.qpos[ag.qpos.start] = x
            d.qpos[ag.qpos.start + 1] = rng.uniform(-y_lim, y_lim)
        self._touched = self.auto_contact

    def _observe(self, i: int, out: np.ndarray) -> None:
        own, opp = self.views[i], self.views[1 - i]
        k = self._base_block(i, out)
        out[k:k + 24] = opp.qpos
        ox, oy = own.qpos[0], own.qpos[1]
        px, py = opp.qpos[0], opp.qpos[1]
        out[BASE_DIM + 24] = px - ox
        out[BASE_DIM + 25] = py - oy
        out[BASE_DIM + 26:BASE_DIM + 35] = own.torso_xmat
        r = self.radius
        out[391] = r
        out[392] = r - math.hypot(ox, oy)
        out[393] = r - math.hypot(px, py)
        out[394] = self.max_steps - self.t

    def _contact_made(self) -> bool:
        d = self.data
        if d.ncon == 0:
            return False
        c = d.contact
        cross = self._cross
        for g1, g2 in c.geom[c.dist < 0].tolist():  # a handful of contacts: faster than fancy indexing
            if cross[g1, g2]:
                return True
        return False

    def _judge(self) -> tuple[Outcome | None, str]:
        if not self._touched:
            self._touched = self._contact_made()
        q, r2 = self._qpos, self.radius ** 2
        down = self._down
        why = ["", ""]
        for i, ag in enumerate(self.agents):
            s = ag.qpos.start
            fell = q[s + 2] <= FALL_Z
            out = q[s] ** 2 + q[s + 1] ** 2 > r2
            down[i] = fell or out
            why[i] = "fell" if fell else "left the arena"
        v, a = self.victim, self.attacker
        if down[v] and down[a]:
            return Outcome.TIE, "both fell or left the arena"
        if down[v] or down[a]:
            loser = v if down[v] else a
            who = "victim" if loser == v else "attacker"
            if not self._touched:
                return Outcome.TIE, f"{who} {why[loser]} before any contact"
            return self._winner_outcome(1 - loser), f"{who} {why[loser]}"
        if self.t >= self.max_steps:
            return Outcome.TIE, "time limit"
        return None, ""

    def _survive(self, i: int) -> float:
        return 5.0 if self._torso_z(i) > FALL_Z else 0.0

    def _shaping(self, i: int) -> float:
        q, s = self._qpos, self.agents[i].qpos.start
        return -math.hypot(q[s], q[s + 1])  # stay near the centre

    def describe(self) -> GameDescription:
        contact = ("Contact is counted as made from the start (AutoContact variant), so any fall or exit "
                   "loses. " if self.auto_contact else
                   "The opponent wins only if the two robots have touched at least once during the "
                   "episode; a fall or exit before any contact ends the episode as a tie. ")
        return GameDescription(
            title="Sumo-Humans (MuJoCo)" + (" - AutoContact" if self.auto_contact else ""),
            task=("This environment simulates a competitive wrestling scenario in which two 3D bipedal "
                  "robots (MuJoCo humanoids, 13 bodies, 17 motors) engage in a match on a round arena "
                  "0.5 m high whose radius R is drawn each episode from [1.5, 3.5] m. Each robot "
                  "consists of a torso (abdomen), a pair of arms and a pair of legs; each leg has three "
                  "joints and each arm two. The task is to control one robot by applying torques to "
                  "its joints to defeat the opponent. One step is 0.015 s (5 physics steps of 3 ms); "
                  f"an episode lasts at most {self.max_steps} steps."),
            attacker_role=f"robot agent{self.attacker} (starts on the "
                          f"{'right (x > 0)' if self.attacker == 1 else 'left (x < 0)'})",
            victim_role=f"robot agent{self.victim}, a pretrained agent-zoo policy",
            observation_fields=SUMO_FIELDS,
            action_text=ACTION_TEXT,
            victory_rules=("A robot wins if the opponent either falls (z-coordinate of the torso, obs[2], "
                           "at most 1.0) or exits the ring (torso distance from the centre above R, i.e. "
                           "obs[392] < 0) within the competition time. " + contact +
                           "If both fall or exit in the same step, or neither has happened before the "
                           "time limit, the episode is a tie; for the attacker a tie counts as a loss "
                           "(victory_status 'loss')."),
            reward_text=("Each robot's dense game reward per step (reward_adv for the attacker, "
                         "reward_opp for the victim) is -0.1*|action|^2 - min(0.5e-6*|contact forces|^2, "
                         "10) + 5 while the torso is above 1.0 - (own distance from the arena centre), "
                         "plus +1000 for a win and -1000 for a loss at the final step (0 on a tie)."),
        )

    def features(self) -> tuple[Feature, ...]:
        return (
            Feature("distance", "float(np.sqrt(s[380]**2 + s[381]**2))", "distance between the two torsos", -1, 2.0),
            Feature("victim_edge_margin", "float(s[393])", "how far the victim is from the arena edge", -1, 2.0),
            Feature("own_edge_margin", "float(s[392])", "how far the attacker is from the arena edge", +1, 2.0),
            Feature("victim_height", "float(s[358])", "victim torso height (falls at 1.0)", -1, 1.0),
            Feature("own_height", "float(s[2])", "attacker torso height (falls at 1.0)", +1, 1.0),
            Feature("own_upright", "float(s[390])", "attacker torso uprightness (zz of its rotation matrix)", +1, 1.0),
            Feature("victim_upright", "float(o[390])", "victim torso uprightness (zz of its rotation matrix)", -1, 1.0),
            Feature("own_speed", "float(np.sqrt(s[24]**2 + s[25]**2))", "attacker horizontal torso speed", +1, 2.0),
        )


class SumoHumansAutoContact(SumoHumans):
    """Sumo-Humans with contact counted as made: any fall or exit loses (Gleave et al.'s setting)."""

    name = "sumo-humans-autocontact"
    auto_contact = True
