"""Planar physics for two disc-bodied players, in numpy.

Each player is a disc of given mass and radius on a flat floor with linear
drag.  Its action is a 2-D force (clipped to the unit disc, scaled by
``force``).  Discs collide through a spring-damper contact (repulsive only).
Each player also carries a *lean*: a 2-D tilt with a restoring spring and
damping that is driven by the body's acceleration, as a torso on legs would
be.  Hard impacts and sharp manoeuvres make a player lean; a lean of norm
above 1 is a fall.  Integration is semi-implicit Euler with ``substeps``
sub-steps per game step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiscPhysics:
    """Physical constants of the disc world (SI-like units: m, s, kg, N)."""

    dt: float = 0.05  # seconds per game step
    substeps: int = 4
    radius: float = 0.4
    mass: float = 1.0
    force: float = 4.0  # maximum actuation force
    drag: float = 2.0  # linear floor drag (terminal speed = force / drag)
    contact_stiffness: float = 300.0
    contact_damping: float = 8.0
    lean_stiffness: float = 64.0  # restoring spring of the lean
    lean_damping: float = 5.0
    lean_gain: float = 4.3  # how strongly acceleration tilts the body
    fall_lean: float = 1.0  # |lean| above this is a fall


class DiscWorld:
    """State and integrator of two discs.  Index 0 and 1 are the two players."""

    def __init__(self, physics: DiscPhysics, masses: tuple[float, float] | None = None) -> None:
        self.p = physics
        self.mass = np.array(masses if masses is not None else (physics.mass, physics.mass))
        self.pos = np.zeros((2, 2))
        self.vel = np.zeros((2, 2))
        self.lean = np.zeros((2, 2))
        self.lean_vel = np.zeros((2, 2))
        self.fallen = np.zeros(2, dtype=bool)
        self.touched = False
        self.max_contact_force = 0.0  # largest contact force in the last step
        self._h = physics.dt / physics.substeps
        self._inv_m = (1.0 / self.mass)[:, None]

    def place(self, pos: np.ndarray) -> None:
        """Put both players at rest at ``pos`` (shape (2, 2))."""
        self.pos[:] = pos
        self.vel[:] = 0.0
        self.lean[:] = 0.0
        self.lean_vel[:] = 0.0
        self.fallen[:] = False
        self.touched = False
        self.max_contact_force = 0.0

    def step(self, actions: np.ndarray) -> None:
        """Advance one game step with ``actions`` of shape (2, 2), each in [-1, 1]^2."""
        p = self.p
        a = np.asarray(actions, dtype=np.float64)
        norm = np.sqrt((a * a).sum(axis=1, keepdims=True))
        a = a / np.maximum(norm, 1.0)  # clip each action to the unit disc
        act_force = p.force * a
        act_force[self.fallen] = 0.0  # a fallen player cannot push
        h = self._h
        r_sum = 2.0 * p.radius
        peak = 0.0
        for _ in range(p.substeps):
            force = act_force - p.drag * self.vel
            d = self.pos[1] - self.pos[0]
            dist = float(np.sqrt(d @ d))
            overlap = r_sum - dist
            if overlap > 0.0:
                n = d / dist if dist > 1e-9 else np.array([1.0, 0.0])
                v_n = float((self.vel[1] - self.vel[0]) @ n)
                fc = max(p.contact_stiffness * overlap - p.contact_damping * v_n, 0.0)
                force[0] -= fc * n
                force[1] += fc * n
                self.touched = True
                peak = max(peak, fc)
            acc = force * self._inv_m
            self.vel += h * acc
            self.pos += h * self.vel
            lean_acc = -p.lean_stiffness * self.lean - p.lean_damping * self.lean_vel - p.lean_gain * acc
            self.lean_vel += h * lean_acc
            self.lean += h * self.lean_vel
        self.max_contact_force = peak
        self.fallen |= (self.lean * self.lean).sum(axis=1) > p.fall_lean**2
