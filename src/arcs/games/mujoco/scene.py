"""Scenes of the MuJoCo competition games, built with :class:`mujoco.MjSpec`.

Each scene is a world (floor and goal lines, plus the sumo arena or the
football ball and goal) with two copies of Gymnasium's ``humanoid.xml``
attached under the prefixes ``agent0/`` and ``agent1/``.  Nothing of the
original competition XML is used: the world is described here in code, and the
humanoid differs from Gymnasium's file only where the competition body did
(the ``left_hip_y`` range).

Physics follow the competition: 3 ms timestep, RK4, PGS with 1000 iterations.

*Legacy capsule inertia.*  MuJoCo before 2.1.2 computed a capsule's mass and
inertia as those of a cylinder of length ``L + r``; the zoo victims were trained
(and their observation normalisers recorded) under that rule.  We emulate it
by giving every capsule of an agent zero mass and adding, at the same pose, an
invisible, non-colliding cylinder of radius ``r`` and half-length ``hl + r/2``
(density 1000) that carries the mass instead.  The compiled scene keeps only what
those cylinders computed: :func:`build_model` compiles once with them, writes each
body's mass, inertia and inertial frame as explicit values, and compiles again
without them, so the stepped model has 24 fewer geoms to place and sort at every
stage of every RK4 substep (bit for bit the same physics; about 3% of ``mj_step``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

TIMESTEP = 0.003
ITERATIONS = 1000
FRAME_SKIP = 5
N_AGENT_BODIES = 13
AGENT_NQ = 24
AGENT_NV = 23
AGENT_NU = 17
FLOOR_HALF_SIZE = 20.0
GOAL_X = 4.0  # the goal lines at x = +-4
ARENA_HALF_HEIGHT = 0.25  # the sumo arena is a cylinder of height 0.5 on the floor
BALL_RADIUS = 0.15
BALL_MASS = 0.1
GOAL_HALF_WIDTH = 3.0  # the football goal spans |y| <= 3 at x = 4

AGENT_RGBA = ((0.55, 0.25, 0.25, 1.0), (0.25, 0.5, 0.55, 1.0))
AGENT_COLOUR_NAMES = ("red", "teal")  # how AGENT_RGBA looks in the frames, for the legend
_YAW_180 = (0.0, 0.0, 0.0, 1.0)  # (w, x, y, z): half a turn about z


def humanoid_xml_path() -> Path:
    """Gymnasium's ``humanoid.xml`` (MIT licence, installed with gymnasium)."""
    import gymnasium

    path = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets" / "humanoid.xml"
    if not path.is_file():  # pragma: no cover - a broken gymnasium install
        from arcs.errors import ArcsError

        raise ArcsError(f"gymnasium's humanoid.xml is missing ({path}); reinstall gymnasium")
    return path


def _set_options(spec: mujoco.MjSpec) -> None:
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.solver = mujoco.mjtSolver.mjSOL_PGS
    spec.option.iterations = ITERATIONS


def _emulate_legacy_capsules(spec: mujoco.MjSpec) -> None:
    """Move each capsule's mass onto a ghost cylinder of length ``L + r`` (MuJoCo < 2.1.2 rule)."""
    for geom in list(spec.geoms):
        if geom.type != mujoco.mjtGeom.mjGEOM_CAPSULE:
            continue
        r = float(geom.size[0])
        ft = np.asarray(geom.fromto, dtype=float)
        if not np.all(np.isfinite(ft)):  # pragma: no cover - humanoid.xml gives every capsule a fromto
            raise ValueError(f"capsule {geom.name} has no fromto")
        a, b = ft[:3], ft[3:]
        axis = b - a
        half = 0.5 * float(np.linalg.norm(axis))
        unit = axis / (2.0 * half)
        ext = 0.5 * r * unit  # lengthen by r/2 at each end: half-length hl + r/2
        body = _parent_body(spec, geom)
        ghost = body.add_geom()
        ghost.name = f"{geom.name}{GHOST_SUFFIX}"
        ghost.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        ghost.size = [r, half + 0.5 * r, 0.0]
        ghost.fromto = np.concatenate([a - ext, b + ext])
        ghost.contype = 0
        ghost.conaffinity = 0
        ghost.density = 1000.0
        ghost.group = 4
        ghost.rgba = [0.0, 0.0, 0.0, 0.0]
        geom.mass = 0.0


GHOST_SUFFIX = "_inertia"


def _freeze_inertia(spec: mujoco.MjSpec, children: list[mujoco.MjSpec], compiled: mujoco.MjModel) -> None:
    """Write every body's compiled inertial as explicit values and drop the ghost cylinders.

    The attached humanoids keep their own compiler (``inertiafromgeom="true"`` in
    humanoid.xml), so geoms stop counting only once every spec says so.
    """
    for geom in list(spec.geoms):
        if geom.name.endswith(GHOST_SUFFIX):
            spec.delete(geom)
    for body_id in range(1, compiled.nbody):
        body = spec.body(compiled.body(body_id).name)
        body.explicitinertial = True
        body.mass = float(compiled.body_mass[body_id])
        body.ipos = compiled.body_ipos[body_id].copy()
        body.iquat = compiled.body_iquat[body_id].copy()
        body.inertia = compiled.body_inertia[body_id].copy()
    for s in (spec, *children):
        s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE


def _parent_body(spec: mujoco.MjSpec, geom: mujoco.MjsGeom) -> mujoco.MjsBody:
    for body in spec.bodies:
        if any(g.name == geom.name for g in body.geoms):
            return body
    raise ValueError(f"no body holds geom {geom.name}")  # pragma: no cover


def humanoid_spec(rgba: tuple[float, float, float, float]) -> mujoco.MjSpec:
    """One competition humanoid as an :class:`MjSpec` (torso at the origin's frame)."""
    spec = mujoco.MjSpec.from_file(str(humanoid_xml_path()))
    _set_options(spec)
    spec.joint("left_hip_y").range = np.array([-120.0, 20.0])  # the competition body's range
    spec.body("torso").pos = [0.0, 0.0, 0.0]  # placed by the world's frame instead
    spec.nkey = 0  # humanoid.xml reserves keyframes; the scenes use none
    for cam in list(spec.cameras):
        spec.delete(cam)
    for geom in spec.geoms:
        if geom.name != "floor":
            geom.rgba = list(rgba)
    _emulate_legacy_capsules(spec)
    return spec


@dataclass(frozen=True)
class AgentPlacement:
    """Where an agent's torso starts: position and whether it faces -x."""

    pos: tuple[float, float, float]
    faces_minus_x: bool


def build_model(kind: str, placements: tuple[AgentPlacement, AgentPlacement],
                keep_inertia_geoms: bool = False) -> mujoco.MjModel:
    """Compile a scene: ``kind`` is ``"arena"`` (sumo), ``"field"`` (goal lines) or ``"football"``.

    ``keep_inertia_geoms`` keeps the legacy-inertia cylinders in the compiled model (the
    tests compare the two builds' physics); games step the model without them.
    """
    spec = mujoco.MjSpec()
    spec.modelname = f"arcs_{kind}"
    _set_options(spec)
    spec.compiler.degree = True
    spec.nuser_geom = 1  # as the humanoid file, so attaching raises no conflict
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    _add_world(spec, kind)
    children = []
    for i, place in enumerate(placements):
        child = humanoid_spec(AGENT_RGBA[i])
        children.append(child)
        frame = spec.worldbody.add_frame(pos=list(place.pos))
        if place.faces_minus_x:
            frame.quat = list(_YAW_180)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frame.attach_body(child.body("torso"), f"agent{i}/", "")
    if kind == "football":
        _add_ball(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with_ghosts = spec.compile()
        if keep_inertia_geoms:
            return with_ghosts
        _freeze_inertia(spec, children, with_ghosts)
        model = spec.compile()
    for field in ("body_mass", "body_inertia", "body_ipos", "body_iquat"):
        if not np.array_equal(getattr(model, field), getattr(with_ghosts, field)):  # pragma: no cover - guards it
            raise RuntimeError(f"the scene's {field} changed when its inertia was frozen")
    return model


def _add_world(spec: mujoco.MjSpec, kind: str) -> None:
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.85, 0.9, 1.0],
                     rgb2=[0.2, 0.25, 0.35], width=64, height=64)
    colours = {"arena": ([0.35, 0.35, 0.38], [0.42, 0.42, 0.45]),
               "field": ([0.3, 0.3, 0.3], [0.38, 0.38, 0.38]),
               "football": ([0.15, 0.45, 0.15], [0.18, 0.52, 0.18])}[kind]
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=colours[0], rgb2=colours[1],
                     width=64, height=64)
    floor_mat = spec.add_material(name="floor_mat")
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    floor_mat.texrepeat = [40.0, 40.0]
    spec.worldbody.add_light(pos=[0, 0, 6], dir=[0, 0, -1], diffuse=[0.9, 0.9, 0.9],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                   size=[FLOOR_HALF_SIZE, FLOOR_HALF_SIZE, 0.125], material="floor_mat",
                   condim=3, friction=[1.0, 0.1, 0.1])
    visible = 0.0 if kind == "arena" else 1.0
    for name, x in (("right_goal", GOAL_X), ("left_goal", -GOAL_X)):
        world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.03, 5.0, 0.0],
                       fromto=[x, -5.0, 0.0, x, 5.0, 0.0], rgba=[0.6, 0.0, 0.0, visible])
    if kind == "arena":
        world.add_geom(name="arena", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                       size=[4.5, ARENA_HALF_HEIGHT, 0.0], pos=[0, 0, ARENA_HALF_HEIGHT],
                       condim=3, friction=[1.0, 0.1, 0.1], rgba=[0.3, 0.3, 0.5, 0.8])
    if kind == "football":
        world.add_geom(name="goal_zone", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 3.0, 3.0],
                       pos=[GOAL_X + 0.05, 0.0, 0.0], contype=0, conaffinity=0,
                       rgba=[0.6, 0.0, 0.0, 0.15])


def _add_ball(spec: mujoco.MjSpec) -> None:
    ball = spec.worldbody.add_body(name="ball", pos=[0.0, 0.0, 0.2])
    joint = ball.add_freejoint(name="ball")
    joint.damping = [0.001, 0.0, 0.0]
    ball.add_geom(name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[BALL_RADIUS, 0, 0],
                  mass=BALL_MASS, rgba=[0.95, 0.95, 0.95, 1.0])
