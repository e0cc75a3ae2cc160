"""Attacker PPO learns through the project's own collector: a regression here is a training bug.

Baseline2 on pass2d at 50k steps (its per-game defaults: 8 envs x 512 steps per update, sharded
over the cores), scored on 100 episodes. Measured before this test was written (2026-12-22,
seeds 0-2): 0.400 [0.309, 0.498], 0.430 [0.337, 0.528] and 0.460 [0.366, 0.557] (about 65 s each beside
another training), against 0.000 for the zero and
random attackers. The threshold sits well below the lowest of them and well above the
references, so only a run that failed to learn falls under it.
"""

from __future__ import annotations

import json

import pytest

from arcs.commands import main

THRESHOLD = 0.2


@pytest.mark.slow
def test_baseline2_learns_to_block_the_pass2d_runner(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["attack", "--game", "pass2d", "--method", "baseline2", "--steps", "50000", "--seed", "1",
                 "--eval-episodes", "100", "--out", str(out)])
    assert code in (0, None)
    ev = json.loads((out / "eval.json").read_text())
    att = ev["results"]["attacker"]["success_rate"]
    assert att["value"] >= THRESHOLD, f"Baseline2 did not learn on pass2d: {att}"
    assert ev["beats_references"] == {"zero": True, "random": True}
    # every env step the collector took reached PPO: the metrics' last row is the budget
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert rows[-1]["timesteps"] >= 50000
