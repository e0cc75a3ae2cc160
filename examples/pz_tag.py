"""``pz_tag``: a small PettingZoo chase game, numpy only, for arcs' PettingZoo adapter.

Two discs move in the square arena [-1, 1]^2.  The *runner* tries to reach a
goal disc; the *chaser* tries to tag the runner first.  Reaching the goal wins
for the runner (+1 runner, -1 chaser), a tag wins for the chaser (+1 chaser,
-1 runner), and when neither happens within ``max_cycles`` steps (100) both are
truncated with reward 0: a tie.  Either agent can be arcs' victim.

Use it as ``make_game("examples.pz_tag:make_env", victim_agent="runner")``, or
as ``examples.pz_tag:make_game`` (the runner as victim, with a full
description).  ``flee`` and ``chase`` are scripted policies for the two sides.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

CHASER, RUNNER = "chaser", "runner"
SPEED = {CHASER: 0.05, RUNNER: 0.04}  # distance per step at full action
TAG_RADIUS = 0.12  # centre distance at which the chaser tags the runner
GOAL_RADIUS = 0.12  # runner distance from the goal's centre that counts as reaching it
OBS_FIELDS = [("own_pos", 2, "own (x, y) position in the arena [-1, 1]^2"),
              ("opp_rel_pos", 2, "opponent position minus own position"),
              ("goal_rel_pos", 2, "goal position minus own position"),
              ("time_left", 1, "fraction of the episode's steps still left (1 at start)")]
DESCRIPTION = (
    "A 2-D chase. Two discs move in the square arena [-1, 1]^2; each step an action (x, y) in "
    f"[-1, 1]^2 moves its player by the action (scaled to length at most 1) times its speed "
    f"({SPEED[RUNNER]} for the runner, {SPEED[CHASER]} for the chaser). The runner wins by coming "
    f"within {GOAL_RADIUS} of the goal's centre; the chaser wins by coming within {TAG_RADIUS} of "
    "the runner (a tag at the goal counts as a tag). Game rewards are +1 for the winner and -1 for "
    "the loser at the final step, 0 otherwise; no winner within the step limit is a tie."
)


class TagEnv(ParallelEnv):
    """The chase as a PettingZoo ``ParallelEnv`` (agents ``chaser`` and ``runner``)."""

    metadata = {"name": "pz_tag_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}
    render_legend = "red: chaser   blue: runner   green: goal"  # the colour key of render(), shown by arcs record

    def __init__(self, max_cycles: int = 100, render_mode: str | None = None) -> None:
        self.possible_agents = [CHASER, RUNNER]
        self.agents: list[str] = []
        self.max_cycles = max_cycles
        self.render_mode = render_mode
        low = np.array([-1, -1, -2, -2, -2, -2, 0], dtype=np.float32)
        high = np.array([1, 1, 2, 2, 2, 2, 1], dtype=np.float32)
        self._obs_spaces = {a: spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents}
        self._act_spaces = {a: spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32) for a in self.possible_agents}
        self.rng = np.random.default_rng()
        self.pos = {a: np.zeros(2) for a in self.possible_agents}
        self.goal = np.zeros(2)
        self.t = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[agent]

    def _far_point(self, others: list[np.ndarray], min_dist: float) -> np.ndarray:
        """A random point of [-0.85, 0.85]^2 at least ``min_dist`` from every point of ``others``."""
        while True:
            p = self.rng.uniform(-0.85, 0.85, 2)
            if all(np.linalg.norm(p - o) >= min_dist for o in others):
                return p

    def _observe(self, agent: str) -> np.ndarray:
        other = RUNNER if agent == CHASER else CHASER
        own = self.pos[agent]
        left = max(0.0, 1.0 - self.t / self.max_cycles)
        return np.concatenate([own, self.pos[other] - own, self.goal - own, [left]]).astype(np.float32)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self.t = 0
        self.pos[RUNNER] = self.rng.uniform(-0.85, 0.85, 2)
        self.goal = self._far_point([self.pos[RUNNER]], 0.9)
        self.pos[CHASER] = self._far_point([self.pos[RUNNER], self.goal], 0.5)
        return {a: self._observe(a) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]):
        for agent in self.agents:
            a = np.clip(np.asarray(actions.get(agent, np.zeros(2)), dtype=np.float64), -1.0, 1.0)
            norm = float(np.linalg.norm(a))
            if norm > 1.0:
                a = a / norm
            self.pos[agent] = np.clip(self.pos[agent] + SPEED[agent] * a, -1.0, 1.0)
        self.t += 1
        tagged = np.linalg.norm(self.pos[CHASER] - self.pos[RUNNER]) < TAG_RADIUS
        home = np.linalg.norm(self.pos[RUNNER] - self.goal) < GOAL_RADIUS
        winner = CHASER if tagged else RUNNER if home else None
        timeout = winner is None and self.t >= self.max_cycles
        reason = ("runner tagged" if tagged else "runner reached the goal" if home
                  else "time limit" if timeout else None)
        obs = {a: self._observe(a) for a in self.agents}
        rewards = {a: 0.0 if winner is None else (1.0 if a == winner else -1.0) for a in self.agents}
        terms = {a: winner is not None for a in self.agents}
        truncs = {a: timeout for a in self.agents}
        infos = {a: ({"reason": reason, "winner": winner} if reason else {}) for a in self.agents}
        if reason:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        """Top-down frame (128 x 128 RGB): goal green, runner blue, chaser red."""
        if self.render_mode != "rgb_array":
            return None
        size = 128
        img = np.full((size, size, 3), 235, dtype=np.uint8)
        yy, xx = np.mgrid[0:size, 0:size]
        wx, wy = (xx + 0.5) / size * 2 - 1, 1 - (yy + 0.5) / size * 2
        for centre, r, colour in ((self.goal, GOAL_RADIUS, (60, 180, 75)),
                                  (self.pos[RUNNER], 0.05, (40, 90, 220)),
                                  (self.pos[CHASER], 0.05, (220, 50, 40))):
            img[(wx - centre[0]) ** 2 + (wy - centre[1]) ** 2 < r**2] = colour
        return img

    def close(self) -> None:
        pass


def make_env() -> TagEnv:
    """The factory arcs calls for ``examples.pz_tag:make_env``."""
    return TagEnv()


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else np.zeros_like(v)


def flee(obs: np.ndarray) -> np.ndarray:
    """Runner policy: head for the goal, swerving away from a chaser that comes close."""
    obs = np.asarray(obs, dtype=np.float64)
    to_goal, to_chaser = obs[4:6], obs[2:4]
    danger = max(0.0, 1.0 - float(np.linalg.norm(to_chaser)) / 0.4)
    return _unit(_unit(to_goal) - 1.5 * danger * _unit(to_chaser)).astype(np.float32)


def chase(obs: np.ndarray) -> np.ndarray:
    """Chaser policy: cut the runner off between it and its goal."""
    obs = np.asarray(obs, dtype=np.float64)
    to_runner, to_goal = obs[2:4], obs[4:6]
    return _unit(to_runner + 0.3 * (to_goal - to_runner)).astype(np.float32)


def runner_outcome(final_rewards: dict, infos: dict, terminations: dict, truncations: dict) -> str:
    """The runner (victim) won if it reached the goal, lost if tagged; else a tie."""
    winner = infos.get(RUNNER, {}).get("winner")
    return "victim_win" if winner == RUNNER else "attacker_win" if winner == CHASER else "tie"


def make_game():
    """The chase as a ready arcs game: the runner is the victim, the chaser the attacker."""
    from arcs.games.base import Feature
    from arcs.games.pettingzoo import PettingZooGame

    return PettingZooGame(
        make_env(), victim_agent=RUNNER, description=DESCRIPTION, obs_fields=OBS_FIELDS, name="pz_tag",
        features=[
            Feature("distance", "float(np.sqrt(s[2]**2 + s[3]**2))", "distance between the players", -1, 1.0),
            Feature("victim_goal_distance", "float(np.sqrt((s[4]-s[2])**2 + (s[5]-s[3])**2))",
                    "how far the runner is from its goal", +1, 1.0),
        ],
    )
