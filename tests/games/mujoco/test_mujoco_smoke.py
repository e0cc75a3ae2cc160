"""``arcs attack`` runs on each MuJoCo game against its zoo victim (a tiny budget: it runs, no more)."""

import json

import pytest

from arcs.commands import main


@pytest.mark.parametrize("method", ["baseline1", "baseline2"])
@pytest.mark.parametrize("game", ["sumo-humans", "sumo-humans-autocontact", "you-shall-not-pass",
                                  "kick-and-defend"])
def test_attack_runs_against_the_zoo_victim(with_zoo, tmp_path, game, method):
    out = tmp_path / "run"
    rc = main(["attack", "--game", game, "--method", method, "--steps", "128", "--n-envs", "1",
               "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "1", "--out", str(out)])
    assert rc == 0
    assert (out / "attacker.zip").is_file()
    assert "zoo:" in json.dumps(json.loads((out / "eval.json").read_text()))
