"""Every method runs end to end on every game family (tiny budgets: this checks plumbing, not results)."""

import json
import os
from pathlib import Path

import pytest

from arcs.commands import main

TINY_CONFIG = """
eval_episodes: 2
checkpoint_every: 100000
ppo:
  n_envs: 1
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  net_arch: [16]
extra:
  rounds: 1
  candidates: 1
  search_steps: SEARCH_STEPS
  workers: 1
  finetune_steps: 64
  mask_updates: 2
  mask_min_updates: 1
  mask_refit_updates: 1
  mask_n_steps: 64
  warm_start_epochs: 2
  refit_every: 1
  validation_episodes: 2
  gate_margin: null  # every phase runs, whatever the tiny mask's validation
"""


def _shared_zoo() -> Path | None:
    env = os.environ.get("ARCS_SHARED_DIR")
    d = (Path(env) if env else Path(__file__).resolve().parents[2] / ".." / "shared") / "zoo"
    return d.resolve() if (d / "SHA256SUMS").is_file() else None


MUJOCO_GAMES = ("you-shall-not-pass", "kick-and-defend", "sumo-humans")


def _require(game: str, monkeypatch) -> None:
    """Skip unless the game's family is installed (and, for MuJoCo, the zoo victims are at hand)."""
    if game.startswith("highway"):
        pytest.importorskip("highway_env")
    elif game in MUJOCO_GAMES:
        pytest.importorskip("mujoco")
        zoo = _shared_zoo()
        if zoo is None:
            pytest.skip("the MuJoCo games' zoo victims are not available (no ../shared/zoo)")
        monkeypatch.setenv("ARCS_ZOO_DIR", str(zoo))


CASES = [
    *[(g, m) for g in ("highway-merge", "highway-exit", "highway-cutin") for m in ("ar", "arcs", "baseline1cs")],
    ("highway-merge", "baseline2cs"),
    *[("you-shall-not-pass", m) for m in ("ar", "arcs", "baseline2cs")],
    ("kick-and-defend", "baseline1cs"),
    ("kick-and-defend", "arcs"),
    ("sumo-humans", "baseline2cs"),
    ("sumo-humans", "arcs"),
    ("sumo2d", "ar"),
]


@pytest.mark.slow
@pytest.mark.parametrize("game,method", CASES)
def test_method_runs_on_game(tmp_path, monkeypatch, game, method):
    _require(game, monkeypatch)
    cfg = tmp_path / "tiny.yaml"
    # a search candidate needs at least one finished episode for feedback (MuJoCo episodes: <= 500 steps)
    search_steps = 1100 if game in MUJOCO_GAMES else 128
    cfg.write_text(TINY_CONFIG.replace("SEARCH_STEPS", str(search_steps)))
    out = tmp_path / "run"
    assert main(["attack", "--game", game, "--method", method, "--steps", "64", "--config", str(cfg),
                 "--out", str(out)]) == 0
    summary = json.loads((out / "eval.json").read_text())
    assert "zero" in summary["results"] and "random" in summary["results"]
    if method.endswith("cs") or method == "arcs":
        assert (out / "report.md").is_file()
        assert {"none", "random", "critical"} <= set(summary["perturbation_validation"])
    if method in ("ar", "arcs"):
        assert list(out.rglob("selected_reward.py"))
    phases = {"ar": ["search", "train", "evaluate"],
              "arcs": ["search", "pretrain", "mask", "gate", "plain", "finetune", "evaluate"]}
    assert list(summary["timings"]["phases"]) == phases.get(method, phases["arcs"][1:])


@pytest.mark.parametrize("game", ["highway-cutin", "you-shall-not-pass"])
def test_critical_runs_on_game(tmp_path, monkeypatch, game):
    _require(game, monkeypatch)
    out = tmp_path / "crit"
    assert main(["critical", "--game", game, "--updates", "1", "--n-envs", "1", "--n-steps", "64",
                 "--batch-size", "64", "--episodes", "2", "--no-doses", "--out", str(out)]) == 0
    summary = json.loads((out / "critical.json").read_text())
    assert summary["mask"]["updates"] == 1 and summary["validation"]["none"]["episodes"] == 2
