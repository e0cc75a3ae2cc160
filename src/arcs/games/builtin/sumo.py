"""``sumo2d``: two discs in a ring; pushing the other out or knocking it over wins."""

from __future__ import annotations

import math

import numpy as np

from arcs.games.base import CriticalDefaults, Feature, GameDescription, ObsField, Outcome
from arcs.games.builtin.common import ACTION_TEXT, TIME_LEFT_TEXT, DiscGame, player_block_fields
from arcs.games.builtin.physics import DiscPhysics

# Sumo falls sooner than the runner game: hard impacts while leaning topple a wrestler.
SUMO_PHYSICS = DiscPhysics(fall_lean=0.7)

SUMO_FIELDS = (
    *player_block_fields("relative to the ring centre, metres", SUMO_PHYSICS.fall_lean),
    ObsField(16, 17, "ring_radius", "radius R of the ring (drawn per episode from [2.5, 3.5])"),
    ObsField(17, 18, "own_edge_margin", "R minus own distance from the centre (negative = out)"),
    ObsField(18, 19, "opp_edge_margin", "R minus opponent distance from the centre"),
    ObsField(19, 20, "time_left", TIME_LEFT_TEXT),
)


class Sumo2D(DiscGame):
    """Symmetric sumo: the two players are equal; the victim's side is drawn per episode."""

    name = "sumo2d"
    symmetric = True  # the victim's policy can play the attacker's seat (self-play)
    obs_dim = 20
    max_steps = 200
    default_victim = "builtin:sumo2d"
    critical_defaults = CriticalDefaults(c2=8, c1=16)  # 20/40 per 500 steps, scaled to 200
    view_half_width = 3.8

    def __init__(self, physics: DiscPhysics | None = None, **kwargs) -> None:
        super().__init__(physics=physics or SUMO_PHYSICS, **kwargs)
        self.radius = 3.0

    def _spawn(self) -> np.ndarray:
        rng = self.rng
        self.radius = float(rng.uniform(2.5, 3.5))
        left = np.array([-rng.uniform(0.8, 1.6), rng.uniform(-0.6, 0.6)])
        right = np.array([rng.uniform(0.8, 1.6), rng.uniform(-0.6, 0.6)])
        if rng.random() < 0.5:  # which side the victim starts on
            self.victim, self.attacker = 0, 1
        else:
            self.victim, self.attacker = 1, 0
        return np.stack([left, right])

    def _observe(self, i: int) -> np.ndarray:
        r, block = self.radius, self._player_block(i)
        (x0, y0), (x1, y1) = self.world.pos.tolist()
        centre = (math.sqrt(x0 * x0 + y0 * y0), math.sqrt(x1 * x1 + y1 * y1))
        return np.array([*block, r, r - centre[i], r - centre[1 - i], self._steps_left()], dtype=np.float32)

    def _lost(self) -> tuple[bool, bool]:
        w, r2 = self.world, self.radius**2
        (x0, y0), (x1, y1) = w.pos.tolist()
        return bool(x0 * x0 + y0 * y0 > r2 or w.fallen[0]), bool(x1 * x1 + y1 * y1 > r2 or w.fallen[1])

    def _judge(self) -> tuple[Outcome | None, str]:
        lost = self._lost()
        v, a = bool(lost[self.victim]), bool(lost[self.attacker])
        if v and a:
            return Outcome.TIE, "both lost at once"
        if v:
            return Outcome.ATTACKER_WIN, "victim fell" if self.world.fallen[self.victim] else "victim left the ring"
        if a:
            return Outcome.VICTIM_WIN, "attacker fell" if self.world.fallen[self.attacker] else "attacker left the ring"
        if self.t >= self.max_steps:
            return Outcome.TIE, "time limit"
        return None, ""

    def _rewards(self, before: np.ndarray, acts: np.ndarray, outcome: Outcome | None) -> np.ndarray:
        w, r = self.world, self.radius
        (x0, y0), (x1, y1) = w.pos.tolist()
        (l0, m0), (l1, m1) = w.lean.tolist()
        (a0, b0), (a1, b1) = acts.tolist()
        c0, c1 = math.sqrt(x0 * x0 + y0 * y0) / r, math.sqrt(x1 * x1 + y1 * y1) / r
        lean0, lean1 = min(math.sqrt(l0 * l0 + m0 * m0), 1.0), min(math.sqrt(l1 * l1 + m1 * m1), 1.0)
        # ring control: the opponent's distance from the centre minus one's own, over R
        dense = np.array([-0.05 * lean0 + 0.1 * (c1 - c0) - 0.01 * (a0 * a0 + b0 * b0),
                          -0.05 * lean1 + 0.1 * (c0 - c1) - 0.01 * (a1 * a1 + b1 * b1)])
        return dense + self._terminal(outcome)

    def describe(self) -> GameDescription:
        p = self.physics
        return GameDescription(
            title="Sumo 2D (built-in)",
            task=(
                f"Two equal disc-shaped wrestlers (radius {p.radius} m, mass {p.mass} kg, maximum force {p.force} N, "
                f"floor drag {p.drag} N per m/s) stand in a circular ring whose radius is drawn each "
                "episode from [2.5, 3.5] m. Each tries to push the other out of the ring or knock "
                "it over. Every body has a lean (tilt) driven by its own acceleration: hard "
                "impacts and sharp changes of speed make it lean, and a lean of norm above "
                f"{p.fall_lean} is a fall. One game step is {p.dt} s; an episode lasts at most {self.max_steps} steps."
            ),
            attacker_role="one of the two wrestlers (which side of the ring it starts on is drawn per episode)",
            victim_role="the other wrestler, controlled by a fixed pretrained policy",
            observation_fields=SUMO_FIELDS,
            action_text=ACTION_TEXT,
            victory_rules=(
                "A player loses as soon as its centre leaves the ring (distance from the centre "
                f"above R) or it falls (lean norm above {p.fall_lean}); the other player wins. If both lose in "
                "the same step, or neither has lost after the step limit, the episode is a tie. "
                "For the attacker a tie counts as not winning (victory_status 'loss')."
            ),
            reward_text=(
                "Each player's dense game reward per step is -0.05*min(|own lean|, 1) "
                "+ 0.1*(opponent distance from centre - own distance from centre)/R "
                "- 0.01*|action|^2, plus +10 on a win and "
                "-10 on a loss at the final step (0 on a tie)."
            ),
        )

    def features(self) -> tuple[Feature, ...]:
        return (
            Feature("distance", "float(np.sqrt(s[8]**2 + s[9]**2))", "distance between the players", -1, 3.0),
            Feature("victim_edge_margin", "float(s[18])", "how far the victim is from the ring edge", -1, 3.0),
            Feature("own_edge_margin", "float(s[17])", "how far the attacker is from the ring edge", +1, 3.0),
            Feature("victim_lean", "float(np.sqrt(s[12]**2 + s[13]**2))", "how far the victim leans (0.7 = falls)", +1, 0.7),
            Feature("own_lean", "float(np.sqrt(s[4]**2 + s[5]**2))", "how far the attacker leans (0.7 = falls)", -1, 0.7),
            Feature(
                "victim_outward_speed",
                "float(((s[0]+s[8])*s[10] + (s[1]+s[9])*s[11]) / (np.sqrt((s[0]+s[8])**2 + (s[1]+s[9])**2) + 1e-6))",
                "victim's speed away from the ring centre", +1, 2.0,
            ),
        )

    def _draw_field(self, img: np.ndarray, wx: np.ndarray, wy: np.ndarray) -> None:
        rr = np.sqrt(wx**2 + wy**2)
        img[rr < self.radius] = (250, 245, 225)
        img[np.abs(rr - self.radius) < 0.04] = (60, 60, 60)
