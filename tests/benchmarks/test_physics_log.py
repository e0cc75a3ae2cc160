"""The training benchmark's raw speed replays the run's own physics: the replay reaches each
recorded episode's end state, and a replay that does not is refused."""

from __future__ import annotations

import dataclasses
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from physics_log import episodes, recording_spec, replay_speed  # noqa: E402

from arcs.train.ppo import train  # noqa: E402


def _record(game: str, log_dir: Path, ppo, steps: int) -> None:
    train(recording_spec(game, log_dir, reward="sparse"), ppo, steps, seed=0)


def test_builtin_replay_reaches_every_recorded_end_state(tmp_path, tiny_ppo):
    _record("sumo2d", tmp_path, dataclasses.replace(tiny_ppo, vec_env="dummy"), 1024)
    eps = episodes(tmp_path)
    assert len(eps) >= 2
    speed, replayed, recorded = replay_speed("sumo2d", tmp_path, 10**9)
    assert speed > 0 and recorded == len(eps) and replayed == sum(len(e[1]) for e in eps)
    assert replay_speed("sumo2d", tmp_path, 50)[1] < replayed  # a sample, whole episodes


def test_a_replay_that_does_other_work_is_refused(tmp_path, tiny_ppo):
    _record("sumo2d", tmp_path, dataclasses.replace(tiny_ppo, vec_env="dummy"), 512)
    log = next(tmp_path.glob("physics-*.pkl"))
    with open(log, "rb") as fh:
        start, acts, end = pickle.load(fh)
    acts = [(va, -np.asarray(aa)) for va, aa in acts]  # the attacker pushes the other way
    log.unlink()
    with open(log, "wb") as fh:
        pickle.dump((start, acts, end), fh)
    with pytest.raises(RuntimeError, match="did not end in its recorded state"):
        replay_speed("sumo2d", tmp_path, 10**9)
