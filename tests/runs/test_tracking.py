"""--track: a run logged to Weights & Biases (offline here: no network)."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.slow  # a whole attack run with W&B logging (about ten seconds)


def test_track_logs_an_offline_wandb_run_into_the_run_folder(tmp_path, monkeypatch, capsys):
    pytest.importorskip("wandb")
    from arcs.commands import main

    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    run = tmp_path / "run"
    rc = main(["attack", "--game", "pass2d", "--steps", "512", "--out", str(run), "--eval-episodes", "4",
               "--n-envs", "2", "--n-steps", "64", "--track"])
    assert rc == 0
    info = json.loads((run / "tracking.json").read_text())
    assert info["service"] == "wandb" and info["mode"] == "offline"
    offline = list((run / "wandb").glob("offline-run-*"))
    assert len(offline) == 1 and any(offline[0].rglob("*.wandb"))  # the synced scalars, kept on disk
