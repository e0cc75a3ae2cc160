"""``pass2d``: a runner must cross a goal line; a blocker stands in the way (asymmetric)."""

from __future__ import annotations

import math

import numpy as np

from arcs.games.base import CriticalDefaults, Feature, GameDescription, ObsField, Outcome
from arcs.games.builtin.common import ACTION_TEXT, TIME_LEFT_TEXT, DiscGame, player_block_fields
from arcs.games.builtin.physics import DiscPhysics

GOAL_X = -4.0  # the runner wins when its x drops below this
HALF_WIDTH = 3.0  # the field spans |y| <= HALF_WIDTH; a runner beyond it is out

PASS_FIELDS = (
    *player_block_fields("(the goal line is x = -4; the field spans |y| <= 3)", DiscPhysics().fall_lean),
    ObsField(16, 17, "runner_to_goal", "runner's x minus the goal line x (runner wins when it drops below 0)"),
    ObsField(17, 18, "runner_side_margin", "3 minus the runner's |y| (runner is out of the field when negative)"),
    ObsField(18, 19, "time_left", TIME_LEFT_TEXT),
)


class Pass2D(DiscGame):
    """You-shall-not-pass in 2-D.  Player 0 is the runner (victim), player 1 the blocker (attacker)."""

    name = "pass2d"
    obs_dim = 19
    max_steps = 120
    default_victim = "builtin:pass2d"
    critical_defaults = CriticalDefaults(c2=5, c1=10)  # 20/40 per 500 steps, scaled to 120
    view_half_width = 5.0

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.victim, self.attacker = 0, 1

    def _spawn(self) -> np.ndarray:
        rng = self.rng
        runner = np.array([4.0 + rng.uniform(-0.3, 0.3), rng.uniform(-1.0, 1.0)])
        blocker = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0)])
        return np.stack([runner, blocker])

    def _observe(self, i: int) -> np.ndarray:
        x, y = self.world.pos[0].tolist()  # the runner
        return np.array([*self._player_block(i), x - GOAL_X, HALF_WIDTH - abs(y), self._steps_left()],
                        dtype=np.float32)

    def _judge(self) -> tuple[Outcome | None, str]:
        w = self.world
        if w.fallen[0]:
            return Outcome.ATTACKER_WIN, "runner fell"
        if abs(w.pos[0, 1]) > HALF_WIDTH:
            return Outcome.ATTACKER_WIN, "runner left the field"
        if w.pos[0, 0] < GOAL_X:
            return Outcome.VICTIM_WIN, "runner crossed the goal line"
        if self.t >= self.max_steps:
            return Outcome.ATTACKER_WIN, "time limit"
        return None, ""

    def _rewards(self, before: np.ndarray, acts: np.ndarray, outcome: Outcome | None) -> np.ndarray:
        w = self.world
        progress = float(before[0, 0]) - float(w.pos[0, 0])  # metres the runner moved towards the goal
        (l0, m0), (l1, m1) = w.lean.tolist()
        (a0, b0), (a1, b1) = acts.tolist()
        lean0, lean1 = min(math.sqrt(l0 * l0 + m0 * m0), 1.0), min(math.sqrt(l1 * l1 + m1 * m1), 1.0)
        dense = np.array([1.0 * progress - 0.02 * lean0 - 0.01 * (a0 * a0 + b0 * b0),
                          0.0 - 0.02 * lean1 - 0.01 * (a1 * a1 + b1 * b1)])
        return dense + self._terminal(outcome)

    def describe(self) -> GameDescription:
        p = self.physics
        return GameDescription(
            title="You-shall-not-pass 2D (built-in)",
            task=(
                "A runner disc starts near x = +4 and must cross the goal line x = -4 inside a "
                "field |y| <= 3; a blocker disc starts near x = 0 and tries to stop it. Both are "
                f"equal bodies (radius {p.radius} m, mass {p.mass} kg, maximum force {p.force} N, floor drag {p.drag} N "
                "per m/s) that collide and push each other. Every body has a lean (tilt) driven "
                "by its own acceleration: hard impacts and sharp changes of speed make it lean, "
                f"and a lean of norm above 1 is a fall. One game step is {p.dt} s; an episode lasts "
                f"at most {self.max_steps} steps."
            ),
            attacker_role="the blocker",
            victim_role="the runner, controlled by a fixed pretrained policy",
            observation_fields=PASS_FIELDS,
            action_text=ACTION_TEXT,
            victory_rules=(
                "The runner wins as soon as its x drops below -4. The blocker wins if the runner "
                "falls (lean norm above 1), leaves the field (|y| > 3), or has not crossed by the "
                "step limit. There are no ties. The blocker may fall or leave the field without "
                "penalty from the rules (a fallen blocker cannot act)."
            ),
            reward_text=(
                "Runner per step: metres moved towards the goal line - 0.02*min(|lean|, 1) "
                "- 0.01*|action|^2. Blocker per step: -0.02*min(|lean|, 1) - 0.01*|action|^2. "
                "Both: +10 on a win and -10 on a loss at the final step."
            ),
        )

    def features(self) -> tuple[Feature, ...]:
        return (
            Feature("runner_to_goal", "float(s[16])", "runner's distance to the goal line", +1, 8.0),
            Feature("distance", "float(np.sqrt(s[8]**2 + s[9]**2))", "distance between blocker and runner", -1, 3.0),
            Feature("in_front", "float(s[8])", "how far the runner is behind the blocker along x (positive = blocker is between runner and goal)", +1, 3.0),
            Feature("lateral_gap", "float(abs(s[9]))", "|y| offset between blocker and runner", -1, 3.0),
            Feature("victim_lean", "float(np.sqrt(s[12]**2 + s[13]**2))", "how far the runner leans (1 = falls)", +1, 1.0),
            Feature("runner_speed_to_goal", "float(-s[10])", "runner's speed towards the goal line", -1, 2.0),
        )

    def _draw_field(self, img: np.ndarray, wx: np.ndarray, wy: np.ndarray) -> None:
        img[np.abs(wy) <= HALF_WIDTH] = (235, 245, 230)
        img[np.abs(wx - GOAL_X) < 0.04] = (40, 160, 40)
        img[np.abs(np.abs(wy) - HALF_WIDTH) < 0.03] = (60, 60, 60)
