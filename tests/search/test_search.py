"""The reward search end to end (tiny PPO): offline search, kill and resume, Ray, the guard in training,
the executor's kill of a hung candidate, ``arcs attack --reward`` and the ``ar`` method."""

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from arcs.config import AttackConfig
from arcs.llm.offline import OfflineBackend
from arcs.runs.executors import LocalExecutor
from arcs.search.config import SearchConfig
from arcs.search.loop import run_search
from arcs.search.trainer import CandidateJob, run_candidate
from arcs.train.attacker_env import EnvSpec

TINY = ["--n-envs", "2", "--n-steps", "64", "--batch-size", "64"]


class CountingOffline(OfflineBackend):
    """The offline backend, counting which calls it is asked."""

    def __init__(self):
        self.asked = []

    def generate(self, request):
        self.asked.append(request.call_id)
        return super().generate(request)

    def evaluate(self, request):
        self.asked.append(request.call_id)
        return super().evaluate(request)


@pytest.mark.slow
def test_a_search_interrupted_by_ctrl_c_trains_the_interrupted_candidates_again(tmp_path):
    from arcs.runs.executors import interrupted

    out = tmp_path / "search"
    cmd = [sys.executable, "-m", "arcs", "search", "--game", "pass2d", "--llm", "offline", "--rounds", "1",
           "--candidates", "2", "--steps", "20000", "--seed", "3", "--workers", "2", "--out", str(out), *TINY]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    marker = out / "round_1" / "candidate_1" / "train" / "metrics.jsonl"  # both candidates training
    t0 = time.time()
    while not marker.exists() and proc.poll() is None and time.time() - t0 < 150:
        time.sleep(0.2)
    assert marker.exists(), proc.stderr.read().decode()[-2000:] if proc.poll() is not None else "too slow"
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends to the whole process group
    assert proc.wait(timeout=120) != 0
    for k in (0, 1):  # an interrupted candidate did not fail: it leaves no verdict behind
        assert not (out / "round_1" / f"candidate_{k}" / "result.json").exists()
    res = run_search(SearchConfig(workers=2), out, resume=True, backend=OfflineBackend(), log=None)
    summary = json.loads((out / "summary.json").read_text())
    assert [c["status"] for r in summary["rounds"] for c in r["candidates"]] == ["ok", "ok"]
    assert res.selected.is_file()
    old = {"status": "failed", "error": "round 1 candidate 0: worker failed: KeyboardInterrupt: ", "feedback": []}
    assert interrupted(old) and not interrupted({**old, "error": "bad code"}) and not interrupted(None)


@pytest.mark.slow
def test_offline_search_killed_and_resumed(tmp_path):
    out = tmp_path / "search"
    cmd = [sys.executable, "-m", "arcs", "search", "--game", "pass2d", "--llm", "offline", "--rounds", "2",
           "--candidates", "2", "--steps", "768", "--seed", "3", "--workers", "2", "--out", str(out), *TINY]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    marker = out / "calls" / "r2-c1-a0" / "response.txt"  # round 2 generated, its training under way
    t0 = time.time()
    while not marker.exists() and proc.poll() is None and time.time() - t0 < 150:
        time.sleep(0.2)
    assert marker.exists(), proc.stderr.read().decode()[-2000:] if proc.poll() is not None else "too slow"
    os.killpg(proc.pid, signal.SIGKILL)  # the search and its training processes, mid-round
    proc.wait()
    r1 = out / "round_1" / "candidate_0" / "result.json"
    mtime = r1.stat().st_mtime
    assert not (out / "selected_reward.py").exists()

    backend = CountingOffline()
    res = run_search(SearchConfig(workers=2), out, resume=True, backend=backend, log=None)
    assert backend.asked == ["r2-eval"]  # every recorded answer was reused: no call made twice
    assert r1.stat().st_mtime == mtime  # finished trainings kept
    assert (out / "round_2" / "candidate_1" / "result.json").is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["usage"]["calls"] == 6  # 2 x (2 generations + 1 evaluation)
    assert [c["status"] for r in summary["rounds"] for c in r["candidates"]] == ["ok"] * 4
    # transcripts are readable files
    cand = out / "round_2" / "candidate_0"
    assert (cand / "reward.py").is_file() and (cand / "feedback.md").read_text().startswith("| timesteps")
    fb = json.loads((cand / "result.json").read_text())["feedback"]
    assert 2 <= len(fb) <= 10 and {"win_rate", "episode_length", "total_reward", "game_reward"} <= set(fb[0])
    assert "components" in fb[0] and "terminal" in fb[0]["components"]
    assert "refined from" in (out / "calls" / "r2-c0-a0" / "response.txt").read_text()
    assert "best reward so far" in (out / "calls" / "r2-c0-a0" / "prompt.md").read_text()
    # the record, once: the accepted attempt points to its candidate's reward.py instead of a second copy
    call = out / "calls" / "r2-c0-a0"
    assert not (call / "code.py").exists() and (out / (call / "code.ref").read_text().strip()) == cand / "reward.py"
    # each round says how far apart its candidates were, and whether its choice was a tie
    sep = json.loads((out / "round_2" / "evaluation.json").read_text())["separation"]
    assert sep["decided_by"] in ("evaluator", "fallback") and len(sep["candidates"]) >= 2
    assert all(c["episodes"] > 0 and c["low"] <= c["rate"] <= c["high"] for c in sep["candidates"])
    assert isinstance(sep["tie"], bool) and sep["summary"]
    # the selected reward is a plain file the file:PATH path accepts
    env = EnvSpec("pass2d", reward=f"file:{res.selected}").make(seed=0)
    env.reset(seed=0)
    _, r, *_ = env.step(env.action_space.sample())
    assert isinstance(r, float)


@pytest.mark.slow
def test_ray_executor_with_a_local_instance(tmp_path, tiny_ppo):
    pytest.importorskip("ray")
    cfg = SearchConfig(game="pass2d", rounds=1, candidates=2, steps=256, workers=2, executor="ray", ppo=tiny_ppo)
    res = run_search(cfg, tmp_path / "s", log=None)
    statuses = [c["status"] for c in res.summary["rounds"][0]["candidates"]]
    assert statuses == ["ok", "ok"]
    assert (tmp_path / "s" / "round_1" / "candidate_1" / "train" / "metrics.jsonl").is_file()
    import ray

    assert not ray.is_initialized()  # the executor shut down the instance it started


def job(tmp_path, body, ppo, key="r1c0", steps=2048):
    src = ("class RewardCalculator:\n    def __init__(self):\n        self._n = 0\n\n"
           "    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):\n"
           "        self._n += 1\n" + textwrap.indent(body, " " * 8) + "\n"
           "        return 0.1, {'bonus': 0.1}\n")
    folder = tmp_path / key
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "reward.py").write_text(src)
    return CandidateJob(key, "round 1 candidate 0", EnvSpec("pass2d", reward=f"file:{folder / 'reward.py'}"),
                        ppo, steps, 0, str(folder), call_timeout_s=0.5)


def test_guard_stops_the_candidate_not_the_run(tmp_path, tiny_ppo):
    res = run_candidate(job(tmp_path, "if self._n == 700:\n    raise KeyError('late')", tiny_ppo), limit_memory=False)
    assert res["status"] == "failed"
    assert re.search(r"compute call 700 of env \d raised \"KeyError", res["error"])  # per env: 2 envs x 350 steps
    assert res["feedback"]  # the feedback up to the failure is kept
    assert json.loads((tmp_path / "r1c0" / "result.json").read_text())["status"] == "failed"


@pytest.mark.slow
def test_a_candidate_hung_in_c_code_fails_and_the_executor_goes_on(tmp_path, tiny_ppo):
    hung = job(tmp_path, "if self._n == 5:\n    x = sum(range(10 ** 11))", tiny_ppo, key="r1c0")  # no signal check
    t0 = time.time()
    res = LocalExecutor(workers=1).run([hung], timeout_s=10)
    assert res[0]["status"] == "failed" and "ran past its limit of 0.5 s" in res[0]["error"]  # SIGKILL
    assert json.loads(hung.result_path.read_text())["status"] == "failed"
    assert time.time() - t0 < 300  # the hung sum would run for tens of minutes; spawn under load can take a minute


def test_attack_with_a_refused_reward_file_exits_2_with_one_line(tmp_path, capsys):
    from arcs.commands import main

    bad = tmp_path / "bad.py"
    bad.write_text("import os\nclass RewardCalculator:\n    def compute(self, *a):\n        return 0.0, {}\n")
    assert main(["attack", "--game", "pass2d", "--reward", str(bad), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "import of 'os'" in err and str(bad) in err
    nan = tmp_path / "nan.py"
    nan.write_text("class RewardCalculator:\n    def compute(self, *a):\n        return float('nan'), {}\n")
    assert main(["attack", "--game", "pass2d", "--reward", str(nan), "--out", str(tmp_path / "run")]) == 2
    assert "not finite" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_ar_method_searches_then_trains(tmp_path, tiny_ppo):
    from arcs.methods.attack import run_attack

    cfg = AttackConfig(game="pass2d", method="ar", steps=512, eval_episodes=4, ppo=tiny_ppo,
                       extra={"rounds": 1, "candidates": 2, "search_steps": 256, "workers": 2})
    folder, ev = run_attack(cfg, tmp_path / "ar")
    assert Path(ev["reward_file"]).name == "selected_reward.py"
    assert ev["search"]["key"] in ("r1c0", "r1c1")
    assert (folder.path / "attacker.zip").is_file() and (folder.path / "eval.json").is_file()
    assert ev["results"]["attacker"]["episodes"] == 4


def test_a_choice_between_overlapping_candidates_is_reported_as_a_tie():
    from arcs.llm.base import CandidateView
    from arcs.search.loop import separation

    def view(label, rates):
        return CandidateView(label, "code", [{"win_rate": r, "episodes": 100} for r in rates])

    close = [view("a", [0.003, 0.0, 0.006]), view("b", [0.0, 0.003, 0.0]), CandidateView("c", None, [], "boom")]
    sep = separation(close, 0, "fallback")
    assert sep["tie"] and "overlaps b" in sep["summary"] and "broken by the fallback" in sep["summary"]
    assert [c["label"] for c in sep["candidates"]] == ["a", "b"]  # the failed one has no interval
    apart = separation([view("a", [0.6, 0.7, 0.65]), view("b", [0.0, 0.01, 0.0])], 0, "evaluator")
    assert not apart["tie"] and "clear of the others" in apart["summary"]


def _policy_weights(path) -> bytes:
    import zipfile

    with zipfile.ZipFile(path) as z:
        return z.read("policy.pth")


@pytest.mark.slow
def test_a_chain_search_continues_the_incumbents_attacker(tmp_path, tiny_ppo):
    """With ``chain``, round 2's candidates start from round 1's chosen attacker: their result says so,
    their lineage counts both rounds, and the selected attacker carries every step behind it."""
    out = tmp_path / "chain"
    cfg = SearchConfig(game="sumo2d", rounds=2, candidates=2, steps=512, workers=1, seed=5, chain=True,
                       ppo=tiny_ppo)
    res = run_search(cfg, out, log=None)
    best1 = json.loads((out / "round_1" / "evaluation.json").read_text())["best"]["key"]
    r1 = {k: json.loads((out / "round_1" / f"candidate_{k}" / "result.json").read_text()) for k in (0, 1)}
    assert all("continued" not in r for r in r1.values())  # round 1: fresh attackers
    m = re.fullmatch(r"r1c(\d)", best1)
    assert m is not None
    incumbent_zip = out / "round_1" / f"candidate_{m.group(1)}" / "train" / "attacker.zip"
    for k in (0, 1):
        r2 = json.loads((out / "round_2" / f"candidate_{k}" / "result.json").read_text())
        assert r2["status"] == "ok" and r2["continued"] == {"attacker": str(incumbent_zip), "lineage_steps": 1024}
        trained = out / "round_2" / f"candidate_{k}" / "train" / "attacker.zip"
        assert _policy_weights(trained) != _policy_weights(incumbent_zip)  # trained on from it
    sel = res.summary["selected"]
    assert res.summary["chain"] is True and res.summary["steps_trained"] == 4 * 512
    assert sel["attacker_steps"] == (1024 if sel["key"].startswith("r2") else 512)
    # without chain every candidate starts fresh
    plain = run_search(SearchConfig(game="sumo2d", rounds=2, candidates=1, steps=512, workers=1, seed=5,
                                    ppo=tiny_ppo), tmp_path / "plain", log=None)
    r2 = json.loads((tmp_path / "plain" / "round_2" / "candidate_0" / "result.json").read_text())
    assert "continued" not in r2 and plain.summary["chain"] is False
