"""The training benchmark's raw MuJoCo speed replays the run's own controls with bare mj_step and
reaches each recorded episode's end state (so it does the run's physics, no more and no less)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))

from physics_log import episodes, recording_spec, replay_speed  # noqa: E402

from arcs.train.ppo import train  # noqa: E402


def test_mujoco_replay_reaches_every_recorded_end_state(with_zoo, tmp_path, tiny_ppo):
    train(recording_spec("sumo-humans", tmp_path, reward="sparse"), dataclasses.replace(tiny_ppo, vec_env="dummy", n_envs=1), 256, seed=0)
    eps = episodes(tmp_path)
    assert eps and all(ep[0][0] == "mujoco" for ep in eps)
    speed, replayed, recorded = replay_speed("sumo-humans", tmp_path, 10**9)
    assert speed > 0 and recorded == len(eps) and replayed == sum(len(e[1]) for e in eps)
