"""What recording a run's physics (benchmarks/physics_log.py) costs its training: pairs of one-process
32,768-step trainings, plain and recording, wall seconds (docs/results.md, physics_log's docstring).

    python experiments/speed-probes/recording_cost.py sumo2d
"""

import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from physics_log import recording_spec  # noqa: E402

from arcs.config import PPOConfig  # noqa: E402
from arcs.train.attacker_env import EnvSpec  # noqa: E402
from arcs.train.ppo import train  # noqa: E402

if __name__ == "__main__":
    torch.set_num_threads(1)
    game = sys.argv[1] if len(sys.argv) > 1 else "sumo2d"
    for _ in range(2):
        for rec in (False, True):
            spec = recording_spec(game, Path(tempfile.mkdtemp()), reward="sparse") if rec else \
                EnvSpec(game, reward="sparse")
            t = time.perf_counter()
            train(spec, PPOConfig(vec_env="dummy"), 32_768, seed=0)
            print(game, "recording" if rec else "plain", round(time.perf_counter() - t, 2), flush=True)
