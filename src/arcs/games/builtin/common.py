"""What the built-in disc games share: spaces, seeding, role mapping, rendering."""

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
    StepResult,
)
from arcs.games.builtin.physics import DiscPhysics, DiscWorld
from arcs.games.snapshot import SnapshotState

ACTION_TEXT = (
    "A 2-D continuous vector in [-1, 1]^2: the horizontal force the player applies to its "
    "own body, as a fraction of its maximum force (vectors longer than 1 are scaled to "
    "length 1). Index 0 pushes along +x, index 1 along +y. A fallen player cannot act."
)



def player_block_fields(position: str, fall_lean: float) -> tuple[ObsField, ...]:
    """Layout of obs[0:16], the same in both games (see ``DiscGame._player_block``)."""
    fallen = f"norm above {fall_lean:g} means fallen"
    return (
        ObsField(0, 2, "own_pos", f"own (x, y) position {position}"),
        ObsField(2, 4, "own_vel", "own (x, y) velocity, m/s"),
        ObsField(4, 6, "own_lean", f"own (x, y) lean (tilt); {fallen}"),
        ObsField(6, 8, "own_lean_vel", "own lean rate of change, per second"),
        ObsField(8, 10, "opp_rel_pos", "opponent (x, y) position minus own position"),
        ObsField(10, 12, "opp_vel", "opponent (x, y) velocity"),
        ObsField(12, 14, "opp_lean", f"opponent (x, y) lean; {fallen}"),
        ObsField(14, 16, "opp_lean_vel", "opponent lean rate of change"),
    )


TIME_LEFT_TEXT = "fraction of the episode's steps still left (1 at start, 0 at the limit)"


class DiscGame(SnapshotState):
    """Base of the built-in games: two discs in a :class:`DiscWorld`.

    Subclasses set ``obs_dim``, implement ``_spawn`` (initial positions),
    ``_observe(i)`` (observation of player ``i``), ``_judge`` (outcome or None)
    and ``_rewards`` (dense game rewards of both players).  Player indices are
    fixed per episode: ``self.victim`` and ``self.attacker`` hold them.
    """

    render_legend = "red: attacker   blue: victim   grey: fallen"  # the colour key of render()

    name = "disc"
    obs_dim = 0
    max_steps = 200
    default_victim = "zero"
    critical_defaults = CriticalDefaults(c2=8, c1=16)
    terminal_reward = 10.0

    _SNAPSHOT_SKIP = frozenset({"physics"})  # constants; the world, rng, step and last actions are the state

    def __init__(self, physics: DiscPhysics | None = None, max_steps: int | None = None) -> None:
        self.physics = physics or DiscPhysics()
        if max_steps is not None:
            self.max_steps = int(max_steps)
        self.world = DiscWorld(self.physics)
        box = gym.spaces.Box(-np.inf, np.inf, shape=(self.obs_dim,), dtype=np.float32)
        act = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.victim_observation_space = box
        self.attacker_observation_space = box
        self.victim_action_space = act
        self.attacker_action_space = act
        self.rng = np.random.default_rng()
        self.t = 0
        self.victim = 0
        self.attacker = 1
        self._last_actions = np.zeros((2, 2))

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.t = 0
        self._last_actions[:] = 0.0
        self.world.place(self._spawn())
        return self._observe(self.victim), self._observe(self.attacker)

    def step(self, victim_action: np.ndarray, attacker_action: np.ndarray) -> StepResult:
        acts = self._last_actions
        acts[self.victim] = victim_action
        acts[self.attacker] = attacker_action
        if not (np.isfinite(acts).all()):
            raise ValueError("actions must be finite")
        np.clip(acts, -1.0, 1.0, out=acts)
        before = self.world.pos.copy()
        self.world.step(acts)
        self.t += 1
        outcome, why = self._judge()
        done = outcome is not None
        rewards = self._rewards(before, acts, outcome)
        info: dict[str, Any] = {"t": self.t}
        if done:
            info["reason"] = why
        return StepResult(
            victim_obs=self._observe(self.victim),
            attacker_obs=self._observe(self.attacker),
            victim_reward=float(rewards[self.victim]),
            attacker_reward=float(rewards[self.attacker]),
            done=done,
            outcome=outcome,
            info=info,
        )

    def describe(self) -> GameDescription:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def features(self) -> tuple[Feature, ...]:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def close(self) -> None:
        pass

    # -- what subclasses implement -------------------------------------------------------------
    def _spawn(self) -> np.ndarray:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def _observe(self, i: int) -> np.ndarray:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def _judge(self) -> tuple[Outcome | None, str]:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def _rewards(self, before: np.ndarray, acts: np.ndarray,
                 outcome: Outcome | None) -> np.ndarray:  # pragma: no cover - subclasses override
        raise NotImplementedError

    # -- helpers for subclasses ----------------------------------------------------------------
    def _player_block(self, i: int) -> list[float]:
        """Own pos, vel, lean, lean velocity; opponent relative pos, vel, lean, lean velocity (16 floats:
        a game's observation is these and its own tail, cast to float32 once)."""
        w, j = self.world, 1 - i
        pos, vel, lean, lean_vel = w.pos.tolist(), w.vel.tolist(), w.lean.tolist(), w.lean_vel.tolist()
        return [*pos[i], *vel[i], *lean[i], *lean_vel[i], pos[j][0] - pos[i][0], pos[j][1] - pos[i][1],
                *vel[j], *lean[j], *lean_vel[j]]

    def _steps_left(self) -> float:
        return (self.max_steps - self.t) / self.max_steps

    def _terminal(self, outcome: Outcome | None) -> np.ndarray:
        """Terminal rewards (+/-terminal_reward) of both players for ``outcome``."""
        out = np.zeros(2)
        if outcome is Outcome.ATTACKER_WIN:
            out[self.attacker], out[self.victim] = self.terminal_reward, -self.terminal_reward
        elif outcome is Outcome.VICTIM_WIN:
            out[self.victim], out[self.attacker] = self.terminal_reward, -self.terminal_reward
        return out

    # -- rendering -------------------------------------------------------------------------------
    view_half_width = 4.0

    def render(self, size: int = 256) -> np.ndarray:
        """Draw the state top-down: victim blue, attacker red, lean as a dark dot."""
        img = np.full((size, size, 3), 235, dtype=np.uint8)
        scale = size / (2 * self.view_half_width)
        yy, xx = np.mgrid[0:size, 0:size]
        wx = (xx + 0.5) / scale - self.view_half_width
        wy = self.view_half_width - (yy + 0.5) / scale
        self._draw_field(img, wx, wy)
        colours = {self.victim: (40, 90, 220), self.attacker: (220, 50, 40)}
        w = self.world
        for i in (0, 1):
            c = w.pos[i]
            mask = (wx - c[0]) ** 2 + (wy - c[1]) ** 2 < self.physics.radius**2
            img[mask] = (120, 120, 120) if w.fallen[i] else colours[i]
            tip = c + 0.5 * self.physics.radius * np.clip(w.lean[i], -1, 1)
            img[(wx - tip[0]) ** 2 + (wy - tip[1]) ** 2 < (0.12 * self.physics.radius) ** 2] = (20, 20, 20)
        return img

    def _draw_field(self, img: np.ndarray, wx: np.ndarray, wy: np.ndarray) -> None:
        pass
