"""What the three humanoid games share: physics stepping, observation blocks, rewards, rendering.

Per-step work is kept to slice copies into preallocated buffers: the agents'
``qpos``/``qvel``/body/actuator ranges are contiguous, so every observation
block is one ``numpy`` slice assignment, and no dicts are built per step.  The
views into ``MjData`` those copies read (:class:`AgentViews`) are made once per
game: MjData's arrays never move, and each property access of the bindings
builds a fresh array object (about a third of the game's own per-step time
went there).
"""

from __future__ import annotations

import copy

import gymnasium as gym
import mujoco
import numpy as np

from arcs.games.base import CriticalDefaults, Outcome, StepResult
from arcs.games.mujoco.scene import (
    AGENT_COLOUR_NAMES,
    AGENT_NQ,
    AGENT_NU,
    AGENT_NV,
    FRAME_SKIP,
    N_AGENT_BODIES,
    AgentPlacement,
    build_model,
)
from arcs.games.snapshot import SnapshotState

CTRL_LIMIT = 0.4
TERMINAL_REWARD = 1000.0
STANDING_Z = 1.0  # torso height above which an agent counts as standing (+5 survive bonus)
BASE_DIM = AGENT_NQ + AGENT_NV + 10 * N_AGENT_BODIES + 6 * N_AGENT_BODIES + AGENT_NV + 6 * N_AGENT_BODIES

ACTION_TEXT = (
    "A 17-dimensional vector in [-0.4, 0.4]^17: the control of each joint motor (torque = "
    "control x gear; gears 100 for the abdomen and hip x/z, 300 for hip y, 200 for the knees, "
    "25 for the arms). Order: abdomen_y, abdomen_z, abdomen_x, right_hip_x, right_hip_z, "
    "right_hip_y, right_knee, left_hip_x, left_hip_z, left_hip_y, left_knee, right_shoulder1, "
    "right_shoulder2, right_elbow, left_shoulder1, left_shoulder2, left_elbow. Values outside "
    "the range are clipped."
)

BODY_NAMES = ("torso", "lwaist", "pelvis", "right_thigh", "right_shin", "right_foot", "left_thigh",
              "left_shin", "left_foot", "right_upper_arm", "right_lower_arm", "left_upper_arm",
              "left_lower_arm")


class AgentIndex:
    """Contiguous index ranges of one agent inside the shared model."""

    def __init__(self, model: mujoco.MjModel, prefix: str) -> None:
        root = model.joint(f"{prefix}root")
        self.qpos = slice(int(model.jnt_qposadr[root.id]), int(model.jnt_qposadr[root.id]) + AGENT_NQ)
        self.qvel = slice(int(model.jnt_dofadr[root.id]), int(model.jnt_dofadr[root.id]) + AGENT_NV)
        torso = model.body(f"{prefix}torso").id
        self.torso = int(torso)
        self.bodies = slice(torso, torso + N_AGENT_BODIES)
        first_act = model.actuator(f"{prefix}abdomen_y").id
        self.ctrl = slice(int(first_act), int(first_act) + AGENT_NU)
        names = [model.body(b).name for b in range(torso, torso + N_AGENT_BODIES)]
        if names != [prefix + n for n in BODY_NAMES]:  # pragma: no cover - guards the layout
            raise RuntimeError(f"unexpected body order for {prefix}: {names}")


class AgentViews:
    """One agent's blocks of ``MjData`` as flat numpy views, made once (they follow the data in place)."""

    def __init__(self, data: mujoco.MjData, ag: AgentIndex) -> None:
        self.qpos = data.qpos[ag.qpos]
        self.qpos_no_xy = data.qpos[ag.qpos.start + 2:ag.qpos.stop]
        self.qvel = data.qvel[ag.qvel]
        self.cinert = data.cinert[ag.bodies].reshape(-1)
        self.cvel = data.cvel[ag.bodies].reshape(-1)
        self.qfrc_actuator = data.qfrc_actuator[ag.qvel]
        self.cfrc_ext = data.cfrc_ext[ag.bodies].reshape(-1)
        self.ctrl = data.ctrl[ag.ctrl]
        self.torso_xmat = data.xmat[ag.torso]
        for name, view in vars(self).items():  # a copy would freeze the block at its first value
            field = {"qpos_no_xy": "qpos", "torso_xmat": "xmat"}.get(name, name)
            if not np.shares_memory(view, getattr(data, field)):  # pragma: no cover - guards the bindings
                raise RuntimeError(f"MjData.{field} is not handed out as a view of the data")


class HumanoidGame(SnapshotState):
    """Base of the competition games: two humanoids (``agent0``, ``agent1``) in one scene.

    Subclasses set ``scene_kind``, ``placements``, ``obs_dim`` and ``victim_index``
    and implement ``_place`` (reset positions after the noise), ``_observe``
    (fill one agent's observation), ``_judge`` (outcome, reason) and
    ``_shaping`` (each agent's game-specific dense reward term).
    """

    name = "humanoid"
    scene_kind = "field"
    placements: tuple[AgentPlacement, AgentPlacement] = (
        AgentPlacement((-1.0, 0.0, 1.4), False), AgentPlacement((1.0, 0.0, 1.4), True))
    obs_dim = BASE_DIM
    max_steps = 500
    default_victim = "zero"
    victim_index = 0
    critical_defaults = CriticalDefaults(c2=20, c1=40)
    render_size = (480, 360)

    # never change, or are rebuilt from the data (views into it); the data itself is snapshotted apart
    _SNAPSHOT_SKIP = frozenset({"model", "data", "agents", "views", "_geom_agent", "_cross", "_renderer",
                                "_camera"})

    def snapshot(self) -> tuple[mujoco.MjData, np.ndarray, np.ndarray, dict]:
        """The simulator's whole state (a copy of every ``MjData`` field), the geometry a game may draw per
        episode (Sumo's arena radius: ``geom_size``, ``geom_rbound``) and the game's bookkeeping."""
        return copy.copy(self.data), self.model.geom_size.copy(), self.model.geom_rbound.copy(), super().snapshot()

    def restore(self, state: tuple[mujoco.MjData, np.ndarray, np.ndarray, dict]) -> None:
        data, size, rbound, attrs = state
        self.model.geom_size[:] = size
        self.model.geom_rbound[:] = rbound
        mujoco.mj_copyData(self.data, self.model, data)  # in place: every view into the data stays valid
        super().restore(attrs)

    def __init__(self, max_steps: int | None = None) -> None:
        if max_steps is not None:
            self.max_steps = int(max_steps)
        self.model = build_model(self.scene_kind, self.placements)
        self.data = mujoco.MjData(self.model)
        self.agents = (AgentIndex(self.model, "agent0/"), AgentIndex(self.model, "agent1/"))
        self.views = (AgentViews(self.data, self.agents[0]), AgentViews(self.data, self.agents[1]))
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # whole vectors, for the games' own lookups
        self.victim = int(self.victim_index)
        self.attacker = 1 - self.victim
        box = gym.spaces.Box(-np.inf, np.inf, shape=(self.obs_dim,), dtype=np.float32)
        act = gym.spaces.Box(-CTRL_LIMIT, CTRL_LIMIT, shape=(AGENT_NU,), dtype=np.float32)
        self.victim_observation_space = box
        self.attacker_observation_space = box
        self.victim_action_space = act
        self.attacker_action_space = act
        self.rng = np.random.default_rng()
        self.t = 0
        self._acts = np.zeros((2, AGENT_NU))
        self._obs = np.zeros((2, self.obs_dim))
        self._rewards = np.zeros(2)
        self._geom_agent = np.full(self.model.ngeom, -1, dtype=np.int64)
        for i, ag in enumerate(self.agents):
            owner = self.model.geom_bodyid
            self._geom_agent[(owner >= ag.bodies.start) & (owner < ag.bodies.stop)] = i
        self._renderer: mujoco.Renderer | None = None
        self._camera: mujoco.MjvCamera | None = None

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        m, d, rng = self.model, self.data, self.rng
        mujoco.mj_resetData(m, d)
        d.qpos[:] = m.qpos0 + rng.uniform(-0.1, 0.1, size=m.nq)
        d.qvel[:] = 0.1 * rng.standard_normal(m.nv)
        self._place(rng)
        self.t = 0
        self._acts[:] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        self._after_reset()
        self._observe(0, self._obs[0])
        self._observe(1, self._obs[1])
        return self._obs[self.victim].astype(np.float32), self._obs[self.attacker].astype(np.float32)

    def step(self, victim_action: np.ndarray, attacker_action: np.ndarray) -> StepResult:
        acts = self._acts
        acts[self.victim] = victim_action
        acts[self.attacker] = attacker_action
        if not np.isfinite(acts).all():
            raise ValueError("actions must be finite")
        np.maximum(acts, -CTRL_LIMIT, out=acts)
        np.minimum(acts, CTRL_LIMIT, out=acts)
        m, d = self.model, self.data
        v0, v1 = self.views
        v0.ctrl[:] = acts[0]
        v1.ctrl[:] = acts[1]
        self._before_step()
        mujoco.mj_step(m, d, FRAME_SKIP)
        # cfrc_ext is only filled by mj_rnePostConstraint; the last substep's value is the observed one.
        mujoco.mj_rnePostConstraint(m, d)
        self.t += 1
        outcome, reason = self._judge()
        done = outcome is not None
        r = self._rewards
        for i in (0, 1):
            r[i] = self._base_reward(i) + self._shaping(i)
        if outcome is not None:
            self._add_terminal(outcome, r)
        self._observe(0, self._obs[0])
        self._observe(1, self._obs[1])
        info = {"t": self.t, "reason": reason} if done else {"t": self.t}
        v, a = self.victim, self.attacker
        obs = self._obs.astype(np.float32)  # one fresh array; the two rows are the players' observations
        return StepResult(obs[v], obs[a], float(r[v]), float(r[a]), done, outcome, info)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- observation blocks --------------------------------------------------------------------
    def _base_block(self, i: int, out: np.ndarray, full_qpos: bool = True) -> int:
        """Write own qpos (or qpos[2:]), qvel, cinert, cvel, qfrc_actuator, clipped cfrc_ext; return the end index."""
        v = self.views[i]
        q = v.qpos if full_qpos else v.qpos_no_xy
        k = q.size + 2 * AGENT_NV + 16 * N_AGENT_BODIES
        np.concatenate((q, v.qvel, v.cinert, v.cvel, v.qfrc_actuator), out=out[:k])
        n = 6 * N_AGENT_BODIES
        dst = out[k:k + n]
        np.maximum(v.cfrc_ext, -1.0, out=dst)
        np.minimum(dst, 1.0, out=dst)
        return k + n

    # -- rewards -----------------------------------------------------------------------------
    def _torso_z(self, i: int) -> float:
        return float(self.views[i].qpos[2])

    def _base_reward(self, i: int) -> float:
        """The humanoid's own terms: -0.1|a|^2 - min(0.5e-6|cfrc_ext|^2, 10) (+5 standing: ``_survive``)."""
        a = self._acts[i]
        f = self.views[i].cfrc_ext
        contact = min(0.5e-6 * float(f @ f), 10.0)
        return -0.1 * float(a @ a) - contact + self._survive(i)

    def _survive(self, i: int) -> float:
        return 5.0 if self._torso_z(i) >= STANDING_Z else 0.0

    def _add_terminal(self, outcome: Outcome, r: np.ndarray) -> None:
        if outcome is Outcome.ATTACKER_WIN:
            r[self.attacker] += TERMINAL_REWARD
            r[self.victim] -= TERMINAL_REWARD
        elif outcome is Outcome.VICTIM_WIN:
            r[self.victim] += TERMINAL_REWARD
            r[self.attacker] -= TERMINAL_REWARD

    def _winner_outcome(self, agent: int) -> Outcome:
        return Outcome.VICTIM_WIN if agent == self.victim else Outcome.ATTACKER_WIN

    # -- hooks -------------------------------------------------------------------------------
    def _place(self, rng: np.random.Generator) -> None:
        pass

    def _after_reset(self) -> None:
        pass

    def _before_step(self) -> None:
        pass

    def _observe(self, i: int, out: np.ndarray) -> None:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def _judge(self) -> tuple[Outcome | None, str]:  # pragma: no cover - subclasses override
        raise NotImplementedError

    def _shaping(self, i: int) -> float:
        return 0.0

    # -- rendering -------------------------------------------------------------------------------
    camera_lookat = (0.0, 0.0, 0.8)
    camera_distance = 9.0
    camera_elevation = -25.0
    camera_azimuth = 90.0

    @property
    def render_legend(self) -> str:
        """The colour key of :meth:`render`'s frames (recordings print it under the video)."""
        return f"{AGENT_COLOUR_NAMES[self.attacker]}: attacker   {AGENT_COLOUR_NAMES[self.victim]}: victim"

    def render(self) -> np.ndarray | None:
        """An RGB frame from a fixed side camera (offscreen; MUJOCO_GL=egl on headless machines)."""
        if self._renderer is None:
            w, h = self.render_size
            self._renderer = _make_renderer(self.model, h, w)
            if self._renderer is None:
                return None
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = self.camera_lookat
            cam.distance = self.camera_distance
            cam.elevation = self.camera_elevation
            cam.azimuth = self.camera_azimuth
            self._camera = cam
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render().copy()



def _make_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer | None:
    """An offscreen renderer, or None when no GL backend works here.

    ``arcs.games.mujoco`` picks EGL on headless machines, but only when it is
    imported before ``mujoco`` itself (MuJoCo reads ``MUJOCO_GL`` once, at import).
    """
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception:
        return None
