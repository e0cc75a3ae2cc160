import json
import os
import signal
import subprocess
import sys
import time

import pytest

from arcs.config import AttackConfig
from arcs.errors import RunFolderError
from arcs.methods.attack import run_attack
from arcs.runs.folder import RunFolder

TINY = ["--n-envs", "2", "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1"]


def test_run_folder_is_never_overwritten(tmp_path):
    RunFolder.create(tmp_path / "r", {"a": 1})
    with pytest.raises(RunFolderError, match="--resume"):
        RunFolder.create(tmp_path / "r", {"a": 2})
    assert json.loads((tmp_path / "r" / "config.json").read_text()) == {"a": 1}


def test_metrics_survive_a_torn_last_line(tmp_path):
    run = RunFolder.create(tmp_path / "r", {})
    run.append_metrics({"timesteps": 1})
    with open(run.metrics_path, "a") as f:
        f.write('{"timesteps": 2, "bro')
    assert run.metrics() == [{"timesteps": 1}]


@pytest.mark.parametrize("method", ["baseline1", "baseline2"])
def test_attack_writes_a_complete_run_folder(tmp_path, tiny_ppo, method):
    cfg = AttackConfig(game="pass2d", method=method, steps=512, seed=1, eval_episodes=10,
                       checkpoint_every=256, ppo=tiny_ppo)
    folder, summary = run_attack(cfg, tmp_path / "run")
    for name in ("config.json", "versions.json", "status.json", "metrics.jsonl", "attacker.zip",
                 "vecnormalize.pkl", "eval.json"):
        assert (folder.path / name).is_file(), name
    assert any(folder.tensorboard.rglob("events.out.tfevents.*"))
    assert folder.status()["state"] == "finished"
    assert set(summary["results"]) == {"attacker", "zero", "random"}
    assert summary["timesteps"] >= 512
    saved = folder.config()
    assert saved["victim"] == "builtin:pass2d" and saved["ppo"]["n_envs"] == 2
    versions = folder.read("versions.json")
    assert "torch" in versions and "stable-baselines3" in versions
    timings = folder.read("eval.json")["timings"]  # where the time went, kept with the results
    assert list(timings["phases"]) == ["train", "evaluate"] and timings["sessions"] == 1
    assert timings["wall_s"] >= sum(p["wall_s"] for p in timings["phases"].values()) > 0


def _metric_steps(path):
    return [json.loads(line)["timesteps"] for line in open(path) if line.strip()]


@pytest.mark.slow
def test_killed_run_resumes_and_finishes_with_nothing_lost(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "arcs", "attack", "--game", "sumo2d", "--method", "baseline2",
           "--steps", "12000", "--seed", "3", "--eval-episodes", "10", "--checkpoint-every", "1024",
           "--out", str(out), *TINY]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    latest = out / "checkpoints" / "latest.json"
    deadline = time.time() + 120
    while time.time() < deadline:
        if latest.is_file() and json.loads(latest.read_text())["timesteps"] >= 2048:
            break
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed_at = json.loads(latest.read_text())["timesteps"]
    assert killed_at < 12000 and not (out / "eval.json").exists()
    assert RunFolder.open(out).status()["state"] == "running"  # it died, nobody marked it finished

    # Starting again without --resume refuses to touch the folder.
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 2 and "--resume" in again.stderr and "Traceback" not in again.stderr

    done = subprocess.run([sys.executable, "-m", "arcs", "attack", "--resume", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "eval.json").read_text())
    assert summary["resumed_from"] == killed_at and summary["timesteps"] >= 12000
    steps = _metric_steps(out / "metrics.jsonl")
    per_rollout = 2 * 64
    assert steps == list(range(per_rollout, steps[-1] + 1, per_rollout))  # every rollout once, none twice
    assert steps[-1] == summary["timesteps"]
    assert RunFolder.open(out).status()["state"] == "finished"

    # Resuming a finished run does nothing and reports the saved result.
    rerun = subprocess.run([sys.executable, "-m", "arcs", "attack", "--resume", "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0 and _metric_steps(out / "metrics.jsonl") == steps


def test_a_crash_mid_run_is_reported_and_resumable(tmp_path, tiny_ppo, monkeypatch):
    from arcs.errors import ArcsError
    from arcs.rewards import baselines

    calls = {"n": 0}
    original = baselines.GuoReward.compute

    def flaky(self, *args):
        calls["n"] += 1
        if calls["n"] == 700:
            raise RuntimeError("simulated crash")
        return original(self, *args)

    monkeypatch.setattr(baselines.GuoReward, "compute", flaky)
    cfg = AttackConfig(game="pass2d", method="baseline2", steps=1024, seed=0, eval_episodes=4,
                       checkpoint_every=256, ppo=tiny_ppo)
    with pytest.raises(ArcsError, match="--resume"):
        run_attack(cfg, tmp_path / "run")
    folder = RunFolder.open(tmp_path / "run")
    assert folder.status()["state"] == "failed" and (folder.path / "error.txt").is_file()
    saved = json.loads((folder.checkpoints / "latest.json").read_text())["timesteps"]
    assert saved >= 256
    monkeypatch.setattr(baselines.GuoReward, "compute", original)
    _, summary = run_attack(cfg, tmp_path / "run", resume=True)
    assert summary["resumed_from"] == saved and summary["timesteps"] >= 1024
    # the crashed session's time is kept: both sessions of the run and of its training are counted
    rows = [json.loads(line) for line in (folder.path / "timings.jsonl").read_text().splitlines()]
    assert [(r["phase"], r.get("interrupted", False)) for r in rows] == [
        ("train", True), ("run", True), ("train", False), ("evaluate", False), ("run", False)]
    assert summary["timings"]["sessions"] == 2 and summary["timings"]["phases"]["train"]["sessions"] == 2
    assert summary["timings"]["wall_s"] == pytest.approx(rows[1]["wall_s"] + rows[4]["wall_s"], abs=0.01)
