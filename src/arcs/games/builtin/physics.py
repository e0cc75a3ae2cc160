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

import math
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
        """Advance one game step with ``actions`` of shape (2, 2), each in [-1, 1]^2.

        The sub-steps run on Python floats (the arrays are read once and written back once): the
        same IEEE operations in the same order as elementwise numpy on these (2, 2) arrays, so the
        same bits (``tests/games/builtin/test_scalar_physics.py`` keeps the array form to compare), at a
        fraction of the cost of numpy's per-call overhead on arrays of four numbers.
        """
        p = self.p
        (a00, a01), (a10, a11) = np.asarray(actions, dtype=np.float64).tolist()
        m0 = max(math.sqrt(a00 * a00 + a01 * a01), 1.0)  # clip each action to the unit disc
        m1 = max(math.sqrt(a10 * a10 + a11 * a11), 1.0)
        f00, f01, f10, f11 = p.force * (a00 / m0), p.force * (a01 / m0), p.force * (a10 / m1), p.force * (a11 / m1)
        fallen0, fallen1 = bool(self.fallen[0]), bool(self.fallen[1])
        if fallen0:  # a fallen player cannot push
            f00 = f01 = 0.0
        if fallen1:
            f10 = f11 = 0.0
        (x00, x01), (x10, x11) = self.pos.tolist()
        (v00, v01), (v10, v11) = self.vel.tolist()
        (l00, l01), (l10, l11) = self.lean.tolist()
        (w00, w01), (w10, w11) = self.lean_vel.tolist()
        im0, im1 = float(self._inv_m[0, 0]), float(self._inv_m[1, 0])
        h, r_sum, drag = self._h, 2.0 * p.radius, p.drag
        ks, kd = p.contact_stiffness, p.contact_damping
        nls, ld, lg = -p.lean_stiffness, p.lean_damping, p.lean_gain
        peak = 0.0
        for _ in range(p.substeps):
            g00, g01, g10, g11 = f00 - drag * v00, f01 - drag * v01, f10 - drag * v10, f11 - drag * v11
            d0, d1 = x10 - x00, x11 - x01
            dist = math.sqrt(d0 * d0 + d1 * d1)
            overlap = r_sum - dist
            if overlap > 0.0:
                e0, e1 = (d0 / dist, d1 / dist) if dist > 1e-9 else (1.0, 0.0)
                fc = max(ks * overlap - kd * ((v10 - v00) * e0 + (v11 - v01) * e1), 0.0)
                g00, g01, g10, g11 = g00 - fc * e0, g01 - fc * e1, g10 + fc * e0, g11 + fc * e1
                self.touched = True
                peak = max(peak, fc)
            c00, c01, c10, c11 = g00 * im0, g01 * im0, g10 * im1, g11 * im1
            v00, v01, v10, v11 = v00 + h * c00, v01 + h * c01, v10 + h * c10, v11 + h * c11
            x00, x01, x10, x11 = x00 + h * v00, x01 + h * v01, x10 + h * v10, x11 + h * v11
            w00 += h * (nls * l00 - ld * w00 - lg * c00)
            w01 += h * (nls * l01 - ld * w01 - lg * c01)
            w10 += h * (nls * l10 - ld * w10 - lg * c10)
            w11 += h * (nls * l11 - ld * w11 - lg * c11)
            l00, l01, l10, l11 = l00 + h * w00, l01 + h * w01, l10 + h * w10, l11 + h * w11
        self.pos[:] = ((x00, x01), (x10, x11))
        self.vel[:] = ((v00, v01), (v10, v11))
        self.lean[:] = ((l00, l01), (l10, l11))
        self.lean_vel[:] = ((w00, w01), (w10, w11))
        self.max_contact_force = peak
        fall2 = p.fall_lean**2
        self.fallen[0] = fallen0 or l00 * l00 + l01 * l01 > fall2
        self.fallen[1] = fallen1 or l10 * l10 + l11 * l11 > fall2
