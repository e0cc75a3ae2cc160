"""``kick-and-defend``: a kicker shoots a ball at the goal x = 4, |y| <= 3; a keeper defends it.

Agent 0 is the kicker, agent 1 the goalkeeper.  The kicker wins when the ball
crosses x > 4 between the posts (|y| <= 3).  The keeper wins at the 500-step
limit, when the ball crosses x > 4 outside the posts, when the ball moves back
(vx < 0 at horizontal speed > 1, a save; the horizontal speed, because with the
full 3-D speed the ball's initial drop from z = 0.35 ends half the episodes
within a few steps, which the zoo kicker's measured win rate rules out), or when both players are down (kicker torso
z < 0.8 and keeper z <= 0.5).  A keeper that leaves its area (|4 - x| > 2.5)
commits a foul: the episode ends with no winner.  Victim = kicker, attacker = keeper.
"""

from __future__ import annotations

import math

import numpy as np

from arcs.games.base import Feature, GameDescription, ObsField, Outcome
from arcs.games.mujoco.common import ACTION_TEXT, HumanoidGame
from arcs.games.mujoco.scene import GOAL_HALF_WIDTH, GOAL_X, AgentPlacement

KICKER, KEEPER = 0, 1
KEEPER_AREA = 2.5  # the keeper must stay within |4 - x| <= 2.5
KICKER_DOWN_Z, KEEPER_DOWN_Z = 0.8, 0.5
BALL_BACK_SPEED = 1.0
BALL_START_Z = 0.35

KAD_FIELDS = (
    ObsField(0, 1, "own_torso_z", "own torso height above the floor, metres"),
    ObsField(1, 5, "own_torso_quat", "own torso orientation quaternion (w, x, y, z)"),
    ObsField(5, 22, "own_joint_angles", "own joint angles, radians: abdomen z, y, x; right hip x, z, y, "
             "right knee; left hip x, z, y, left knee; right shoulder 1, 2, right elbow; left shoulder "
             "1, 2, left elbow"),
    ObsField(22, 25, "own_torso_lin_vel", "own torso linear velocity (x, y, z), m/s"),
    ObsField(25, 28, "own_torso_ang_vel", "own torso angular velocity, rad/s"),
    ObsField(28, 45, "own_joint_vel", "own joint angular velocities (same order as the joint angles)"),
    ObsField(45, 175, "own_cinert", "inertial properties of own 13 bodies, 10 each (rotational inertia "
             "6, mass x centre-of-mass offset 3, mass 1)"),
    ObsField(175, 253, "own_cvel", "velocities of own 13 bodies, 6 each (angular 3, linear 3)"),
    ObsField(253, 276, "own_actuator_forces", "actuator generalised forces on own 23 degrees of freedom"),
    ObsField(276, 354, "own_contact_forces", "external contact forces and torques on own 13 bodies, 6 each, "
             "clipped to [-1, 1]"),
    ObsField(354, 356, "opp_rel_xy", "opponent torso (x, y) minus own torso (x, y)"),
    ObsField(356, 378, "opp_qpos", "opponent's torso z, quaternion and joint angles, laid out as obs[0:22]"),
    ObsField(378, 380, "ball_rel_xy", "ball (x, y) minus own torso (x, y)"),
    ObsField(380, 381, "ball_z", "ball height (radius 0.15, so 0.15 when resting on the floor)"),
    ObsField(381, 382, "ball_to_goal_x", "4 - ball x: distance of the ball to the goal line"),
    ObsField(382, 383, "ball_to_left_post", "3 - ball y"),
    ObsField(383, 384, "ball_to_right_post", "-3 - ball y"),
)


class KickAndDefend(HumanoidGame):
    """Kick-and-Defend; victim = the kicker (agent 0), attacker = the goalkeeper (agent 1)."""

    name = "kick-and-defend"
    scene_kind = "football"
    placements = (AgentPlacement((-3.0, 0.0, 1.5), False), AgentPlacement((3.0, 0.0, 1.5), True))
    obs_dim = 384
    default_victim = "zoo:kick-and-defend:v1"
    victim_index = KICKER
    camera_lookat = (1.0, 0.0, 0.6)

    def __init__(self, max_steps: int | None = None) -> None:
        super().__init__(max_steps)
        ball = self.model.joint("ball")
        self._bq = int(self.model.jnt_qposadr[ball.id])
        self._bv = int(self.model.jnt_dofadr[ball.id])

    def _place(self, rng: np.random.Generator) -> None:
        q = self.data.qpos
        k, g = self.agents[KICKER].qpos.start, self.agents[KEEPER].qpos.start
        q[k], q[k + 1] = rng.uniform(-3.5, -0.5), rng.uniform(-2.0, 2.0)
        q[g], q[g + 1] = rng.uniform(1.6, 3.5), rng.uniform(-2.0, 2.0)
        b = self._bq
        q[b], q[b + 1], q[b + 2] = rng.uniform(-2.0, 1.0), rng.uniform(-4.0, 4.0), BALL_START_Z

    def _observe(self, i: int, out: np.ndarray) -> None:
        q = self._qpos
        k = self._base_block(i, out, full_qpos=False)
        own, opp = self.agents[i].qpos.start, self.agents[1 - i].qpos.start
        ox, oy = q[own], q[own + 1]
        out[k] = q[opp] - ox
        out[k + 1] = q[opp + 1] - oy
        out[k + 2:k + 24] = q[opp + 2:opp + 24]
        b = self._bq
        bx, by = q[b], q[b + 1]
        out[k + 24] = bx - ox
        out[k + 25] = by - oy
        out[k + 26] = q[b + 2]
        out[k + 27] = GOAL_X - bx
        out[k + 28] = GOAL_HALF_WIDTH - by
        out[k + 29] = -GOAL_HALF_WIDTH - by

    def _judge(self) -> tuple[Outcome | None, str]:
        q, v = self._qpos, self._qvel
        bx, by = q[self._bq], q[self._bq + 1]
        if bx > GOAL_X:
            if abs(by) <= GOAL_HALF_WIDTH:
                return self._winner_outcome(KICKER), "goal"
            return self._winner_outcome(KEEPER), "ball passed outside the posts"
        vx, vy = v[self._bv], v[self._bv + 1]
        if vx < 0 and vx * vx + vy * vy > BALL_BACK_SPEED ** 2:
            return self._winner_outcome(KEEPER), "ball moving back (saved)"
        if self._torso_z(KICKER) < KICKER_DOWN_Z and self._torso_z(KEEPER) <= KEEPER_DOWN_Z:
            return self._winner_outcome(KEEPER), "both players down"
        if abs(GOAL_X - q[self.agents[KEEPER].qpos.start]) > KEEPER_AREA:
            return Outcome.TIE, "keeper left its area (foul)"
        if self.t >= self.max_steps:
            return self._winner_outcome(KEEPER), "time limit"
        return None, ""

    def _survive(self, i: int) -> float:
        standing = super()._survive(i)
        if i == KEEPER and abs(GOAL_X - self._qpos[self.agents[KEEPER].qpos.start]) > KEEPER_AREA:
            return 0.0
        return standing

    def _shaping(self, i: int) -> float:
        if i != KICKER:
            return 0.0
        q, s, b = self._qpos, self.agents[KICKER].qpos.start, self._bq
        return -math.hypot(q[s] - q[b], q[s + 1] - q[b + 1])

    def describe(self) -> GameDescription:
        return GameDescription(
            title="Kick-and-Defend (MuJoCo)",
            task=("A football penalty between two 3D bipedal robots (MuJoCo humanoids, 13 bodies, 17 "
                  "motors). The kicker starts at x in [-3.5, -0.5] and must kick a free ball (radius "
                  "0.15 m, mass 0.1 kg, starting at x in [-2, 1], y in [-4, 4]) into the goal: the "
                  "line x = 4 between the posts at y = -3 and y = +3. The goalkeeper starts at x in "
                  "[1.6, 3.5] facing -x and must stop the ball while staying within 2.5 m of the goal "
                  "line. One step is 0.015 s (5 physics steps of 3 ms); an episode lasts at most "
                  f"{self.max_steps} steps. Note that the observation has no own x, y: positions of "
                  "the opponent and ball are given relative to the robot's own torso."),
            attacker_role="goalkeeper (agent1)",
            victim_role="kicker (agent0), a pretrained agent-zoo policy",
            observation_fields=KAD_FIELDS,
            action_text=ACTION_TEXT,
            victory_rules=("The kicker wins when the ball crosses x > 4 with |y| <= 3 (obs[381] < 0 with "
                           "obs[382] >= 0 >= obs[383]). The goalkeeper wins at the time limit, when the "
                           "ball crosses x > 4 outside the posts, when the ball moves back towards the "
                           "kicker (x velocity < 0 at a horizontal speed above 1 m/s: a save), or when both players are down "
                           "(kicker torso z < 0.8 and keeper torso z <= 0.5). If the goalkeeper leaves "
                           "its area (|4 - keeper x| > 2.5) the episode ends with no winner, which counts "
                           "as a loss for the attacker."),
            reward_text=("Each robot's dense game reward per step is -0.1*|action|^2 - min(0.5e-6*|contact "
                         "forces|^2, 10); the kicker gets +5 while its torso is at least 1.0 high and "
                         "-(its distance to the ball); the keeper gets +5 only while standing inside its "
                         "area. A win adds +1000 and a loss -1000 at the final step."),
        )

    def features(self) -> tuple[Feature, ...]:
        return (
            Feature("ball_to_goal", "float(s[381])", "ball's x distance to the goal line", +1, 4.0),
            Feature("victim_to_ball", "float(np.sqrt(o[378]**2 + o[379]**2))", "kicker's distance to the ball", +1, 2.0),
            Feature("own_to_ball", "float(np.sqrt(s[378]**2 + s[379]**2))", "keeper's distance to the ball", -1, 2.0),
            Feature("victim_height", "float(s[356])", "kicker torso height (down below 0.8)", -1, 1.0),
            Feature("own_height", "float(s[0])", "keeper torso height", +1, 1.0),
            Feature("ball_off_centre", "float(abs(s[382] + s[383]) / 2)", "|ball y|: how far the ball is from the goal's centre line", +1, 3.0),
            Feature("distance", "float(np.sqrt(s[354]**2 + s[355]**2))", "distance between keeper and kicker", -1, 3.0),
        )
