"""The built-in games step on Python floats; these tests hold them to the array form they replaced
(elementwise numpy on the (2, 2) state arrays), bit for bit, over contacts, falls and exits."""

import numpy as np
import pytest

from arcs.games import Outcome
from arcs.games.builtin.keepout import GOAL_X, HALF_WIDTH, Pass2D
from arcs.games.builtin.physics import DiscPhysics, DiscWorld
from arcs.games.builtin.sumo import Sumo2D


def array_step(w: DiscWorld, actions: np.ndarray) -> None:
    """The integrator in array form: one numpy expression per physical quantity."""
    p = w.p
    a = np.asarray(actions, dtype=np.float64)
    a = a / np.maximum(np.sqrt((a * a).sum(axis=1, keepdims=True)), 1.0)
    act_force = p.force * a
    act_force[w.fallen] = 0.0
    h, peak = p.dt / p.substeps, 0.0
    for _ in range(p.substeps):
        force = act_force - p.drag * w.vel
        d = w.pos[1] - w.pos[0]
        dist = float(np.sqrt((d * d).sum()))
        overlap = 2.0 * p.radius - dist
        if overlap > 0.0:
            n = d / dist if dist > 1e-9 else np.array([1.0, 0.0])
            fc = max(p.contact_stiffness * overlap - p.contact_damping * float(((w.vel[1] - w.vel[0]) * n).sum()), 0.0)
            force[0] -= fc * n
            force[1] += fc * n
            w.touched = True
            peak = max(peak, fc)
        acc = force * w._inv_m
        w.vel += h * acc
        w.pos += h * w.vel
        w.lean_vel += h * (-p.lean_stiffness * w.lean - p.lean_damping * w.lean_vel - p.lean_gain * acc)
        w.lean += h * w.lean_vel
    w.max_contact_force = peak
    w.fallen |= (w.lean * w.lean).sum(axis=1) > p.fall_lean**2


def _actions(rng: np.random.Generator, kind: int, n: int) -> np.ndarray:
    if kind == 0:
        return rng.uniform(-1, 1, size=(n, 2, 2))
    if kind == 1:  # full force in random directions: hard contacts and falls
        return np.sign(rng.uniform(-1, 1, size=(n, 2, 2)))
    if kind == 2:  # beyond the unit disc: the clip to length 1
        return rng.normal(scale=2.0, size=(n, 2, 2))
    out = np.zeros((n, 2, 2))
    if kind == 3:  # a head-on charge
        out[:, 0, 0], out[:, 1, 0] = 1.0, -1.0
    else:  # both along -x: pass2d's runner makes for the goal line
        out[:, :, 0] = -1.0
    return out


@pytest.mark.parametrize("fall_lean", [0.7, 1.0])
def test_the_float_integrator_is_the_array_form_bit_for_bit(fall_lean):
    rng = np.random.default_rng(0)
    physics, seen = DiscPhysics(fall_lean=fall_lean), {"contact": 0, "fall": 0}
    for trial in range(60):
        fast, ref = DiscWorld(physics, masses=(1.0, 1.0 + 0.5 * (trial % 3))), DiscWorld(physics)
        ref.mass, ref._inv_m = fast.mass.copy(), fast._inv_m.copy()
        start = rng.uniform(-1.0, 1.0, size=(2, 2))
        fast.place(start)
        ref.place(start)
        for act in _actions(rng, trial % 4, 150):
            fast.step(act)
            array_step(ref, act)
            for name in ("pos", "vel", "lean", "lean_vel", "fallen"):
                assert np.array_equal(getattr(fast, name), getattr(ref, name)), (trial, name)
            assert (fast.touched, fast.max_contact_force) == (ref.touched, ref.max_contact_force)
        seen["contact"] += fast.touched
        seen["fall"] += bool(fast.fallen.any())
    assert seen["contact"] > 15 and seen["fall"] > 3  # the cases that branch were exercised


def sumo_reference(g: Sumo2D, i: int, before: np.ndarray, acts: np.ndarray, outcome) -> tuple[np.ndarray, np.ndarray]:
    """Sumo's observation of player ``i`` and both dense+terminal rewards, in array form."""
    w, j, r = g.world, 1 - i, g.radius
    block = [w.pos[i], w.vel[i], w.lean[i], w.lean_vel[i], w.pos[j] - w.pos[i], w.vel[j], w.lean[j], w.lean_vel[j]]
    centre = np.sqrt((w.pos * w.pos).sum(axis=1))
    obs = np.concatenate([*block, np.array([r, r - centre[i], r - centre[j], g._steps_left()])]).astype(np.float32)
    lean = np.minimum(np.sqrt((w.lean * w.lean).sum(axis=1)), 1.0)
    c = centre / r
    dense = -0.05 * lean + 0.1 * (c[::-1] - c) - 0.01 * (acts * acts).sum(axis=1)
    return obs, dense + g._terminal(outcome)


def pass_reference(g: Pass2D, i: int, before: np.ndarray, acts: np.ndarray, outcome) -> tuple[np.ndarray, np.ndarray]:
    w, j = g.world, 1 - i
    block = [w.pos[i], w.vel[i], w.lean[i], w.lean_vel[i], w.pos[j] - w.pos[i], w.vel[j], w.lean[j], w.lean_vel[j]]
    tail = np.array([w.pos[0, 0] - GOAL_X, HALF_WIDTH - abs(w.pos[0, 1]), g._steps_left()])
    obs = np.concatenate([*block, tail]).astype(np.float32)
    lean = np.minimum(np.sqrt((w.lean * w.lean).sum(axis=1)), 1.0)
    dense = np.array([1.0 * (before[0, 0] - w.pos[0, 0]), 0.0]) - 0.02 * lean - 0.01 * (acts * acts).sum(axis=1)
    return obs, dense + g._terminal(outcome)


@pytest.mark.parametrize("game,reference", [(Sumo2D, sumo_reference), (Pass2D, pass_reference)])
def test_observations_and_rewards_are_the_array_form_bit_for_bit(game, reference):
    rng = np.random.default_rng(1)
    outcomes = set()
    for ep in range(60):
        g = game()
        g.reset(seed=ep)
        for act in _actions(rng, ep % 5, g.max_steps + 1).astype(np.float32):
            before = g.world.pos.copy()
            res = g.step(act[0], act[1])
            acts = np.clip(np.stack([act[0], act[1]])[[g.victim, g.attacker] if g.victim == 0 else [1, 0]],
                           -1.0, 1.0).astype(np.float64)
            for seat, obs, reward in ((g.victim, res.victim_obs, res.victim_reward),
                                      (g.attacker, res.attacker_obs, res.attacker_reward)):
                want_obs, want_rewards = reference(g, seat, before, acts, res.outcome)
                assert obs.dtype == np.float32 and np.array_equal(obs, want_obs), (ep, seat)
                assert reward == float(want_rewards[seat]), (ep, seat)
            if res.done:
                outcomes.add(res.outcome)
                break
    assert Outcome.ATTACKER_WIN in outcomes and Outcome.VICTIM_WIN in outcomes
