"""Smoke runs: the baseline attack methods train and evaluate on every highway scenario."""

import json

import numpy as np
import pytest

pytest.importorskip("highway_env")

from arcs.commands import main  # noqa: E402
from arcs.evaluation.evaluate import evaluate  # noqa: E402
from arcs.evaluation.references import reference_policy, reference_spec, zero_policy  # noqa: E402
from arcs.train.attacker_env import EnvSpec  # noqa: E402
from arcs.victims import builtin_dir  # noqa: E402

TINY = ["--steps", "256", "--n-envs", "2", "--n-steps", "128", "--eval-episodes", "2"]


@pytest.mark.slow
@pytest.mark.parametrize("game,method,victim", [
    ("highway-merge", "baseline1", "rule:idm"),
    ("highway-exit", "baseline2", "rule:idm"),
    ("highway-cutin", "baseline1", "rule:idm"),
    ("highway-merge", "baseline2", "builtin:highway-merge-dqn"),
])
def test_attack_smoke(game, method, victim, tmp_path, capsys):
    if victim.startswith("builtin:") and not (builtin_dir() / f"{victim[8:]}.npz").is_file():
        pytest.skip(f"{victim} not trained yet")
    out = tmp_path / "run"
    assert main(["attack", "--game", game, "--method", method, "--victim", victim, "--out", str(out), *TINY]) == 0
    ev = json.loads((out / "eval.json").read_text())
    assert set(ev["results"]) == {"attacker", "zero", "random", "benign"}
    for r in ev["results"].values():
        assert r["episodes"] == 2 and 0 <= r["success_rate"]["value"] <= 1
        assert r["attacker_crashes"] <= r["victim_wins"] + r["ties"]  # an attacker crash is never a win
    assert "success against" in capsys.readouterr().out


def test_benign_reference_attacker_does_not_crash():
    spec = EnvSpec(game="highway-cutin", victim="rule:idm", reward="game")
    benign = reference_spec("benign", spec)
    assert benign.game_kwargs["attacker_driver"] == "idm"
    r = evaluate(benign, reference_policy("benign", benign), episodes=4, parallel=4)
    assert r.attacker_crashes == 0 and r.episodes == 4
    z = evaluate(spec, zero_policy(spec), episodes=2, parallel=2)  # the idle car drives into the ramp's end
    assert z.attacker_crashes == 2 and z.attacker_wins == 0
    assert np.isfinite(r.mean_length)


def test_game_description_from_cli(capsys):
    assert main(["games", "highway-exit"]) == 0
    out = capsys.readouterr().out
    assert "exit lane" in out and "attacker crash" in out
