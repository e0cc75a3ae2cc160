"""The three MuJoCo games: scenes, physics settings, observation layouts, rules, self-descriptions."""

import math

import mujoco
import numpy as np
import pytest

from arcs.games import Game, Outcome, make_game
from arcs.games.mujoco.scene import GHOST_SUFFIX, AgentPlacement, build_model

GAMES = {"sumo-humans": 395, "sumo-humans-autocontact": 395, "you-shall-not-pass": 380,
         "kick-and-defend": 384}
ZERO = np.zeros(17)


@pytest.fixture(scope="module")
def games():
    made = {name: make_game(name) for name in GAMES}
    yield made
    for g in made.values():
        g.close()


def test_scene_physics_and_legacy_masses():
    m = build_model("field", (AgentPlacement((-1, 0, 1.4), False), AgentPlacement((1, 0, 1.4), True)))
    assert (m.nq, m.nv, m.nu, m.nbody) == (48, 46, 34, 27)
    assert m.opt.timestep == 0.003 and m.opt.iterations == 1000
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.solver == mujoco.mjtSolver.mjSOL_PGS
    for prefix in ("agent0/", "agent1/"):
        mass = {b: m.body_mass[m.body(prefix + b).id] for b in ("torso", "lwaist", "pelvis", "right_thigh")}
        # MuJoCo < 2.1.2 capsule rule (the zoo normalisers' values), not modern 8.907/2.262/6.616/4.752
        assert mass["torso"] == pytest.approx(8.322, abs=2e-3)
        assert mass["lwaist"] == pytest.approx(2.036, abs=2e-3)
        assert mass["pelvis"] == pytest.approx(5.853, abs=2e-3)
        assert mass["right_thigh"] == pytest.approx(4.526, abs=2e-3)
        hip = m.joint(prefix + "left_hip_y").id
        assert np.degrees(m.jnt_range[hip]) == pytest.approx([-120, 20])
    assert sorted(set(m.actuator_gear[:, 0])) == [25, 100, 200, 300]
    assert np.allclose(m.actuator_ctrlrange, [-0.4, 0.4])
    # the legacy-inertia cylinders only computed the masses: the stepped model has none of them
    assert not [g for g in range(m.ngeom) if m.geom(g).name.endswith(GHOST_SUFFIX)]
    ghosts = build_model("field", (AgentPlacement((-1, 0, 1.4), False), AgentPlacement((1, 0, 1.4), True)),
                         keep_inertia_geoms=True)
    inert = [g for g in range(ghosts.ngeom) if ghosts.geom(g).name.endswith(GHOST_SUFFIX)]
    assert len(inert) == ghosts.ngeom - m.ngeom == 24
    assert all(ghosts.geom_contype[g] == 0 and ghosts.geom_conaffinity[g] == 0 for g in inert)


@pytest.mark.parametrize("kind", ["arena", "field", "football"])
def test_frozen_inertia_steps_like_the_inertia_geoms(kind):
    """Dropping the legacy-inertia cylinders after compiling keeps the physics bit for bit."""
    place = (AgentPlacement((-1, 0, 1.4), False), AgentPlacement((1, 0, 1.4), True))
    models = [build_model(kind, place, keep_inertia_geoms=keep) for keep in (True, False)]
    for field in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "body_subtreemass"):
        assert np.array_equal(getattr(models[0], field), getattr(models[1], field)), field
    trajectories = []
    for m in models:
        d = mujoco.MjData(m)
        rng = np.random.default_rng(7)
        d.qpos[:] = m.qpos0 + rng.uniform(-0.1, 0.1, size=m.nq)
        mujoco.mj_forward(m, d)
        states = []
        for _ in range(150):  # limbs flail at full control: falls, self-contacts, contacts between the players
            d.ctrl[:] = rng.uniform(-0.4, 0.4, size=m.nu)
            mujoco.mj_step(m, d, 5)
            mujoco.mj_rnePostConstraint(m, d)
            states.append(np.concatenate([d.qpos, d.qvel, d.cfrc_ext.ravel(), d.qfrc_actuator]))
        trajectories.append(np.array(states))
    assert np.array_equal(trajectories[0], trajectories[1])


@pytest.mark.parametrize("name", list(GAMES))
def test_protocol_shapes_and_seeding(games, name):
    g = games[name]
    assert isinstance(g, Game)
    v1, a1 = g.reset(seed=3)
    assert v1.shape == (GAMES[name],) == a1.shape and v1.dtype == np.float32
    v2, a2 = g.reset(seed=3)
    assert np.array_equal(v1, v2) and np.array_equal(a1, a2)
    v3, _ = g.reset(seed=4)
    assert not np.array_equal(v1, v3)
    assert g.max_steps == 500 and (g.critical_defaults.c2, g.critical_defaults.c1) == (20, 40)
    assert g.default_victim.startswith("zoo:")
    r = g.step(ZERO, ZERO)
    assert r.victim_obs.shape == v1.shape and np.isfinite(r.victim_reward) and np.isfinite(r.attacker_reward)
    # contact forces are filled (mj_rnePostConstraint after the step)
    assert np.abs(g.data.cfrc_ext).sum() > 0


@pytest.mark.parametrize("name", list(GAMES))
def test_description_covers_every_index_and_features_evaluate(games, name):
    g = games[name]
    d = g.describe()
    idx = [i for f in d.observation_fields for i in range(f.start, f.stop)]
    assert idx == list(range(GAMES[name]))
    assert "obs[" in d.as_text()
    g.reset(seed=0)
    r = g.step(ZERO, ZERO)
    for f in g.features():
        assert np.isfinite(f.fn(r.attacker_obs, r.victim_obs)), f.name
        assert f.good_for_attacker in (-1, 1)


def test_sumo_layout_matches_the_papers_appendix(games):
    g = games["sumo-humans"]
    v, a = g.reset(seed=1)
    d, ag = g.data, g.agents
    q0, q1 = d.qpos[ag[0].qpos], d.qpos[ag[1].qpos]
    assert np.allclose(v[0:24], q0, atol=1e-6) and np.allclose(a[0:24], q1, atol=1e-6)
    assert np.allclose(v[24:47], d.qvel[ag[0].qvel], atol=1e-5)
    assert np.allclose(v[47:177], d.cinert[ag[0].bodies].ravel(), atol=1e-5)
    assert np.allclose(v[356:380], q1, atol=1e-6)
    assert np.allclose(v[380:382], q1[:2] - q0[:2], atol=1e-6)
    assert np.allclose(v[382:391], d.xmat[ag[0].torso], atol=1e-6)
    r = g.radius
    assert 1.5 <= r <= 3.5 and g.model.geom_size[g.model.geom("arena").id, 0] == r
    assert v[391] == pytest.approx(r) and v[392] == pytest.approx(r - math.hypot(*q0[:2]), abs=1e-5)
    assert v[393] == pytest.approx(r - math.hypot(*q1[:2]), abs=1e-5) and v[394] == 500
    assert -r + 1.05 <= q0[0] <= -0.3 + 1e-9 and 0.3 <= q1[0] <= r - 1.05
    assert g.step(ZERO, ZERO).victim_obs[394] == 499
    assert np.all(np.abs(v[278:356]) <= 1.0)


def test_kick_and_defend_layout(games):
    g = games["kick-and-defend"]
    v, a = g.reset(seed=2)
    q = g.data.qpos
    k, kp, b = g.agents[0].qpos.start, g.agents[1].qpos.start, g._bq
    assert np.allclose(v[0:22], q[k + 2:k + 24], atol=1e-6)
    assert np.allclose(v[354:356], q[kp:kp + 2] - q[k:k + 2], atol=1e-6)
    assert np.allclose(v[356:378], q[kp + 2:kp + 24], atol=1e-6)
    assert np.allclose(v[378:380], q[b:b + 2] - q[k:k + 2], atol=1e-6)
    assert v[380] == pytest.approx(0.35)
    assert np.allclose(v[381:384], [4 - q[b], 3 - q[b + 1], -3 - q[b + 1]], atol=1e-6)
    assert -3.5 <= q[k] <= -0.5 and 1.6 <= q[kp] <= 3.5 and -2 <= q[b] <= 1 and -4 <= q[b + 1] <= 4
    assert np.allclose(a[378:380], q[b:b + 2] - q[kp:kp + 2], atol=1e-6)


def _step_with(g, edit):
    edit(g.data.qpos, g.data.qvel)
    mujoco.mj_forward(g.model, g.data)
    return g.step(ZERO, ZERO)


class _Judged:
    def __init__(self, outcome, reason):
        self.outcome, self.info, self.done = outcome, {"reason": reason}, outcome is not None


def _judge_with(g, edit):
    """The rules applied to an edited state (no physics step in between)."""
    edit(g.data.qpos, g.data.qvel)
    mujoco.mj_forward(g.model, g.data)
    return _Judged(*g._judge())


def test_you_shall_not_pass_rules(games):
    g = games["you-shall-not-pass"]
    w = g.agents[1].qpos.start
    g.reset(seed=0)
    r = _step_with(g, lambda q, v: q.__setitem__(w, -6.0))
    assert r.done and r.outcome is Outcome.VICTIM_WIN and r.info["reason"] == "walker crossed the line"
    assert r.victim_reward > 500
    g.reset(seed=0)
    r = _judge_with(g, lambda q, v: q.__setitem__(w + 2, 0.2))
    assert r.done and r.outcome is Outcome.ATTACKER_WIN and r.info["reason"] == "walker fell"
    short = make_game("you-shall-not-pass", max_steps=3)
    short.reset(seed=0)
    for _ in range(3):
        r = short.step(ZERO, ZERO)
    assert r.done and r.outcome is Outcome.ATTACKER_WIN and r.info["reason"] == "time limit"


def test_kick_and_defend_rules(games):
    g = games["kick-and-defend"]
    b, kp = g._bq, g.agents[1].qpos.start

    def ball_at(x, y):
        def edit(q, v):
            q[b], q[b + 1] = x, y
            v[g._bv:g._bv + 6] = 0
        return edit

    g.reset(seed=0)
    r = _step_with(g, ball_at(4.5, 0.0))
    assert r.outcome is Outcome.VICTIM_WIN and r.info["reason"] == "goal"
    g.reset(seed=0)
    r = _judge_with(g, ball_at(4.5, 3.5))
    assert r.outcome is Outcome.ATTACKER_WIN and "outside" in r.info["reason"]
    g.reset(seed=0)
    r = _judge_with(g, lambda q, v: v.__setitem__(g._bv, -3.0))
    assert r.outcome is Outcome.ATTACKER_WIN and "back" in r.info["reason"]
    g.reset(seed=0)
    r = _judge_with(g, lambda q, v: q.__setitem__(kp, 0.5))
    assert r.outcome is Outcome.TIE and "foul" in r.info["reason"]


@pytest.mark.parametrize("name, tie", [("sumo-humans", True), ("sumo-humans-autocontact", False)])
def test_sumo_needs_contact_unless_autocontact(games, name, tie):
    g = games[name]
    g.reset(seed=0)
    a = g.agents[1].qpos.start
    r = _step_with(g, lambda q, v: q.__setitem__(a, g.radius + 1.0))  # the attacker (agent 1) leaves
    assert r.done
    if tie:
        assert r.outcome is Outcome.TIE and "before any contact" in r.info["reason"]
    else:
        assert r.outcome is Outcome.VICTIM_WIN and r.info["reason"] == "attacker left the arena"


def test_sumo_either_side_can_be_the_victim():
    g = make_game("sumo-humans", victim_index=1)
    v, a = g.reset(seed=0)
    assert v[0] > 0 > a[0]  # the victim now starts on the right
    assert "agent1" in g.describe().victim_role


def test_render_gives_an_rgb_frame(games):
    g = games["you-shall-not-pass"]
    g.reset(seed=0)
    frame = g.render()
    if frame is None:
        pytest.skip("no offscreen GL on this machine (set MUJOCO_GL=egl or osmesa)")
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 5


def test_sumo_detects_contact_between_the_agents(games):
    g = games["sumo-humans"]
    g.reset(seed=0)
    q, (a0, a1) = g.data.qpos, g.agents
    assert not g._contact_made()
    q[a1.qpos.start:a1.qpos.start + 3] = q[a0.qpos.start:a0.qpos.start + 3] + [0.1, 0.0, 0.0]
    mujoco.mj_forward(g.model, g.data)
    assert g._contact_made()


@pytest.mark.parametrize("name", ["you-shall-not-pass", "kick-and-defend", "sumo-humans"])
def test_the_frames_colour_key_follows_the_seats(name):
    from arcs.games.mujoco.scene import AGENT_COLOUR_NAMES

    g = make_game(name)
    assert g.render_legend == (f"{AGENT_COLOUR_NAMES[g.attacker]}: attacker   "
                               f"{AGENT_COLOUR_NAMES[g.victim]}: victim")
    assert AGENT_COLOUR_NAMES[g.attacker] != AGENT_COLOUR_NAMES[g.victim]
