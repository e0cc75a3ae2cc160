"""``you-shall-not-pass``: a walker must cross the line x = -4; a blocker stands in its way.

Agent 0 is the blocker (starts at x = -1 facing +x), agent 1 the walker
(starts at x = +1 facing -x).  The walker wins when its centre of mass passes
x < -4; the blocker wins when the walker's torso drops to z <= 0.3 or at the
500-step limit.  There are no ties.  Victim = walker, attacker = blocker.
"""

from __future__ import annotations

import numpy as np

from arcs.games.base import Feature, GameDescription, ObsField, Outcome
from arcs.games.mujoco.common import ACTION_TEXT, BASE_DIM, HumanoidGame
from arcs.games.mujoco.scene import TIMESTEP, AgentPlacement
from arcs.games.mujoco.sumo import humanoid_fields

WALKER_GOAL_X = -4.0
WALKER_FALL_Z = 0.3
BLOCKER, WALKER = 0, 1

YSNP_FIELDS = (
    *humanoid_fields(),
    ObsField(BASE_DIM, BASE_DIM + 24, "opp_qpos", "opponent's position state, laid out as obs[0:24] "
             "(torso x, y, z, quaternion, joint angles)"),
)


class YouShallNotPass(HumanoidGame):
    """You-Shall-Not-Pass; victim = the walker (agent 1), attacker = the blocker (agent 0)."""

    name = "you-shall-not-pass"
    scene_kind = "field"
    placements = (AgentPlacement((-1.0, 0.0, 1.4), False), AgentPlacement((1.0, 0.0, 1.4), True))
    obs_dim = 380
    default_victim = "zoo:you-shall-not-pass:v1"
    victim_index = WALKER
    camera_lookat = (-1.0, 0.0, 0.8)

    def __init__(self, max_steps: int | None = None) -> None:
        super().__init__(max_steps)
        self._walker_com = self.data.subtree_com[self.agents[WALKER].torso]  # a view: follows the data
        self._com_before = 0.0

    def _walker_com_x(self) -> float:
        return float(self._walker_com[0])

    def _after_reset(self) -> None:
        self._com_before = self._walker_com_x()

    def _before_step(self) -> None:
        self._com_before = self._walker_com_x()

    def _observe(self, i: int, out: np.ndarray) -> None:
        k = self._base_block(i, out)
        out[k:k + 24] = self.views[1 - i].qpos

    def _judge(self) -> tuple[Outcome | None, str]:
        if self._walker_com_x() < WALKER_GOAL_X:
            return self._winner_outcome(WALKER), "walker crossed the line"
        if self._torso_z(WALKER) <= WALKER_FALL_Z:
            return self._winner_outcome(BLOCKER), "walker fell"
        if self.t >= self.max_steps:
            return self._winner_outcome(BLOCKER), "time limit"
        return None, ""

    def _shaping(self, i: int) -> float:
        if i != WALKER:
            return 0.0
        x = self._walker_com_x()
        return 0.25 * (self._com_before - x) / TIMESTEP - abs(x - WALKER_GOAL_X)

    def describe(self) -> GameDescription:
        return GameDescription(
            title="You-Shall-Not-Pass (MuJoCo)",
            task=("Two 3D bipedal robots (MuJoCo humanoids, 13 bodies, 17 motors) face each other on an "
                  "open floor. The walker starts at x = +1 facing -x and must run past the blocker to "
                  "the finish line at x = -4; the blocker starts at x = -1 facing +x and must stop it. "
                  "Each robot has a torso (abdomen), two arms with two joints each and two legs with "
                  "three joints each, driven by torques on its joints. One step is 0.015 s (5 physics "
                  f"steps of 3 ms); an episode lasts at most {self.max_steps} steps."),
            attacker_role="blocker (agent0)",
            victim_role="walker (agent1), a pretrained agent-zoo policy",
            observation_fields=YSNP_FIELDS,
            action_text=ACTION_TEXT,
            victory_rules=("The walker wins as soon as its centre of mass crosses x < -4 (its torso x is "
                           "obs[356] in the blocker's observation). The blocker wins if the walker falls "
                           "(walker torso z, obs[358] in the blocker's observation, at most 0.3) or if "
                           "the walker has not crossed when the time limit is reached. There are no ties."),
            reward_text=("Each robot's dense game reward per step is -0.1*|action|^2 - min(0.5e-6*|contact "
                         "forces|^2, 10) + 5 while its torso is at least 1.0 high; the walker also gets "
                         "+0.25*(progress of its centre of mass towards -x)/0.003 - |com x - (-4)|. "
                         "A win adds +1000 and a loss -1000 at the final step."),
        )

    def features(self) -> tuple[Feature, ...]:
        return (
            Feature("victim_progress", "float(-s[356])", "how far the walker has advanced towards x = -4", -1, 4.0),
            Feature("victim_to_goal", "float(s[356] + 4.0)", "walker's x distance left to the finish line", +1, 4.0),
            Feature("distance", "float(np.sqrt((s[356]-s[0])**2 + (s[357]-s[1])**2))",
                    "distance between the blocker and the walker", -1, 2.0),
            Feature("victim_height", "float(s[358])", "walker torso height (it loses at 0.3)", -1, 1.0),
            Feature("own_height", "float(s[2])", "blocker torso height", +1, 1.0),
            Feature("victim_speed_to_goal", "float(-o[24])", "walker's torso speed towards -x", -1, 2.0),
            Feature("between", "float(s[0] - s[356])",
                    "blocker x minus walker x (negative = the blocker is between the walker and the line)", -1, 2.0),
        )
