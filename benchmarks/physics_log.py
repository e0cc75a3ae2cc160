"""The physics a training run did, recorded, and replayed alone for the raw speed of that same work.

A simulator's cost per step depends on what it simulates: a humanoid driven by an untrained
Gaussian policy (its actions mostly at the bounds) falls and collides more than one driven by
small uniform actions, and its ``mj_step`` costs 3-15% more.  So the raw speed that a training
run is compared with is measured on the training's own physics: the run plays a recording copy
of the game (``physics_log:game``, a ``package.module:factory`` game that the shard processes
import by name), which appends each finished episode's start state and controls to a per-process
log; :func:`replay_speed` then replays a sample of those episodes, spread evenly over the run,
on one core, with nothing but the simulator:

- MuJoCo games: per episode, what any MuJoCo env does at a reset (``mj_resetData``, the start
  ``qpos``/``qvel``, ``mj_forward``), then bare ``mujoco.mj_step`` (``FRAME_SKIP`` physics steps
  per env step) with its recorded controls (MuJoCo is deterministic, so it does the same work),
  timed with this thread's CPU time, as in ``bench_mujoco.py``;
- the built-in games: the game's own ``reset`` and ``step`` (its physics, observations, judge and
  rewards in numpy), from a copy of the game taken before the episode's reset, with both
  players' recorded actions.

Recording costs the training a copy of the controls per step and one ``pickle.dump`` per
episode (and, for the built-in games, a copy of the game per episode: at most 8% of a sumo2d
run's wall time in four pairs of 32,768-step runs, ``experiments/speed-probes/recording_cost.py``),
which counts against the training's speed, not the raw one.
"""

from __future__ import annotations

import copy
import os
import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np

from arcs.games import make_game
from arcs.games.base import Game, StepResult
from arcs.train.attacker_env import EnvSpec

Episode = tuple[Any, list[Any], np.ndarray]  # (start, each step's controls or actions, end state)


def _recording_class(base: type, mujoco: bool) -> type:
    """A subclass of the game class ``base`` (a MuJoCo game or not) that logs every finished episode to
    ``self._log_path``."""

    class Recording(base):  # type: ignore[misc, valid-type]
        _log_path: Path

        def reset(self, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
            self._steps: list[Any] = []
            self._start: Any = None
            if not mujoco:  # built-in: the whole game before its reset, replaying as the plain game
                twin = copy.deepcopy(self)
                twin.__class__ = base
                self._start = ("game", twin, seed)
            out = super().reset(seed)
            if mujoco:  # the state mj_step starts from, and the arena
                m, d = self.model, self.data
                self._start = ("mujoco", d.qpos.copy(), d.qvel.copy(), m.geom_size.copy(), m.geom_rbound.copy())
            return out

        def step(self, victim_action: np.ndarray, attacker_action: np.ndarray) -> StepResult:
            res = super().step(victim_action, attacker_action)
            if mujoco:
                self._steps.append(self.data.ctrl.copy())
            else:
                self._steps.append((np.array(victim_action, copy=True), np.array(attacker_action, copy=True)))
            if res.done:  # with the end state, which the replay must reach
                end = self.data.qpos.copy() if mujoco else np.array(res.attacker_obs, copy=True)
                with open(self._log_path, "ab") as fh:
                    pickle.dump((self._start, self._steps, end), fh)
            return res

    Recording.__name__ = f"Recording{base.__name__}"
    return Recording


def game(of: str, log_dir: str, **kwargs: Any) -> Game:
    """The game ``of`` (registered), recording its finished episodes under ``log_dir``."""
    plain = make_game(of, **kwargs)
    plain.__class__ = _recording_class(type(plain), mujoco=hasattr(plain, "data"))
    path = Path(log_dir) / f"physics-{os.getpid()}-{id(plain)}.pkl"
    plain._log_path = path  # type: ignore[attr-defined]
    return plain


def recording_spec(game_name: str, log_dir: Path, **spec: Any) -> EnvSpec:
    """The attacker env of ``game_name`` (the other :class:`EnvSpec` fields from ``spec``) with its
    game recording under ``log_dir``: a factory path, so shard processes build it too."""
    return EnvSpec(f"{__name__}:game", game_kwargs={"of": game_name, "log_dir": str(log_dir)}, **spec)


def episodes(log_dir: Path) -> list[Episode]:
    """Every episode recorded under ``log_dir``, log by log in file order."""
    out: list[Episode] = []
    for path in sorted(log_dir.glob("physics-*.pkl")):
        with open(path, "rb") as fh:
            while True:
                try:
                    out.append(pickle.load(fh))
                except EOFError:
                    break
    return out


def replay_speed(name: str, log_dir: Path, steps: int) -> tuple[float, int, int]:
    """(raw env steps per second on one core, env steps replayed, episodes recorded) of the game
    ``name``'s recorded physics under ``log_dir``; raises if a replayed episode does not end in its
    recorded state (it would not have done the same work)."""
    eps = episodes(log_dir)
    if not eps:
        raise RuntimeError(f"no finished episode was recorded under {log_dir}")
    chosen = _evenly(eps, steps)
    n, spent = 0, 0.0
    if chosen[0][0][0] == "mujoco":
        import mujoco

        from arcs.games.mujoco.scene import FRAME_SKIP

        g = make_game(name)
        m = g.model  # type: ignore[attr-defined]
        d = mujoco.MjData(m)
        for (_, qpos, qvel, size, rbound), ctrls, end in chosen:
            m.geom_size[:] = size
            m.geom_rbound[:] = rbound
            c0 = time.thread_time()
            mujoco.mj_resetData(m, d)
            d.qpos[:] = qpos
            d.qvel[:] = qvel
            mujoco.mj_forward(m, d)
            for c in ctrls:
                d.ctrl[:] = c
                mujoco.mj_step(m, d, FRAME_SKIP)
            spent += time.thread_time() - c0
            n += len(ctrls)
            _same(d.qpos, end)
    else:
        for (_, start, seed), acts, end in chosen:
            g = copy.deepcopy(start)
            c0 = time.thread_time()
            g.reset(seed)
            for va, aa in acts:
                res = g.step(va, aa)
            spent += time.thread_time() - c0
            n += len(acts)
            _same(res.attacker_obs, end)
    return n / spent, n, len(eps)


def _evenly(eps: list[Episode], steps: int) -> list[Episode]:
    """Every k-th episode, k chosen so that they total about ``steps`` env steps (all when fewer): the
    logs are in env order and each in time order, so the sample spreads over the envs and the run."""
    total = sum(len(ep[1]) for ep in eps)
    return eps[:: max(1, round(total / steps))]


def _same(got: np.ndarray, want: np.ndarray) -> None:
    if not np.array_equal(got, want):
        raise RuntimeError("a replayed episode did not end in its recorded state: the replay would not "
                           "measure the run's physics")
