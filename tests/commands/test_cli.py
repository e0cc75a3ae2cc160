import json
import subprocess
import sys

import pytest

from arcs.commands import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "arcs", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args,needle", [
    (["attack", "--game", "nosuch"], "unknown game 'nosuch'"),
    (["attack", "--victim", "builtin:nope"], "no built-in victim"),
    (["attack", "--victim", "sb3:/no/such/file.zip"], "does not exist"),
    (["attack", "--method", "magic"], "unknown method 'magic'"),
    (["eval", "--run", "/no/such/run"], "not an arcs run folder"),
    (["games", "sumo"], "Did you mean"),
])
def test_bad_input_gives_one_line_error(args, needle):
    r = run_cli(*args)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_bad_values_are_refused_by_the_parser():
    r = run_cli("attack", "--steps", "-5")
    assert r.returncode == 2 and "positive whole number" in r.stderr


def test_games_and_victims_list(capsys):
    assert main(["games"]) == 0
    out = capsys.readouterr().out
    assert "sumo2d" in out and "pass2d" in out
    assert main(["games", "pass2d"]) == 0
    assert "obs[16]" in capsys.readouterr().out
    assert main(["victims"]) == 0
    out = capsys.readouterr().out
    assert "builtin:sumo2d" in out and "sb3" in out
    assert main(["methods"]) == 0
    assert "baseline2" in capsys.readouterr().out


def test_eval_of_references_only(capsys, tmp_path):
    assert main(["eval", "--game", "pass2d", "--episodes", "20", "--json", str(tmp_path / "e.json")]) == 0
    assert (tmp_path / "e.json").is_file()
    res = json.loads((tmp_path / "e.json").read_text())
    assert set(res["results"]) == {"zero", "random"}  # the references only: no attacker was given
    for r in res["results"].values():
        assert r["episodes"] == 20 and r["attacker_wins"] + r["victim_wins"] + r["ties"] == 20
    assert "zero" in capsys.readouterr().out  # the table was printed


def test_record_writes_a_gif_of_an_episode(tmp_path):
    out = tmp_path / "ep.gif"
    assert main(["record", "--game", "pass2d", "--opponent", "zero", "--max-steps", "10", "--out", str(out)]) == 0
    import imageio.v2 as imageio

    frames = imageio.mimread(out)
    assert len(frames) == 11 and frames[0].shape[-1] in (3, 4)


def test_record_refuses_unknown_formats(tmp_path):
    r = run_cli("record", "--game", "pass2d", "--opponent", "zero", "--out", str(tmp_path / "x.avi"))
    assert r.returncode == 2 and ".mp4 or .gif" in r.stderr


def test_critical_command_trains_a_mask_and_validates(tmp_path, capsys):
    out = tmp_path / "crit"
    assert main(["critical", "--game", "pass2d", "--attacker", "scripted:tracker", "--updates", "2",
                 "--n-envs", "2", "--episodes", "6", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mask against scripted:tracker: 2 updates (budget)" in text
    assert "dose-response" in text and "critical beats random" in text


    summary = json.loads((out / "critical.json").read_text())
    assert summary["c1"] == 10 and summary["c2"] == 5 and summary["attacker"] == "scripted:tracker"
    assert summary["mask"]["updates"] == 2
    doses = [r["n"] for r in summary["validation"]["dose_response"]]
    assert doses == [0, 2, 5, 10, 15, 20, 30]  # 0 .. 3 C1
    for name in ("mask.zip", "metrics.jsonl", "mask_training.png", "dose_response.png", "report.md"):
        assert (out / name).is_file(), name
    assert "Critical beats random" in (out / "report.md").read_text()


def test_critical_command_refuses_an_unknown_attacker(tmp_path, capsys):
    assert main(["critical", "--game", "pass2d", "--attacker", "scripted:nobody", "--updates", "1",
                 "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "scripted:rusher" in err and "scripted:tracker" in err


def test_eval_and_record_work_on_every_phase_of_a_cs_run_folder(tmp_path, capsys):
    run = tmp_path / "cs-run"
    assert main(["attack", "--game", "pass2d", "--method", "baseline2cs", "--steps", "256", "--n-envs", "2",
                 "--n-steps", "128", "--batch-size", "128", "--eval-episodes", "4", "--out", str(run),
                 "--config", str(_cs_tiny_config(tmp_path))]) == 0
    capsys.readouterr()
    assert main(["attack", "--resume", "--out", str(run)]) == 0  # a finished run is only re-reported
    assert f"{run} is already finished; its results:" in capsys.readouterr().out
    assert main(["eval", "--run", str(run), "--episodes", "4", "--references", "",
                 "--json", str(tmp_path / "final.json")]) == 0
    final = json.loads((tmp_path / "final.json").read_text())
    # the final attacker of a CS run is the fine-tuned one: the same numbers as its own evaluation
    own = json.loads((run / "eval.json").read_text())
    cs_label = own["labels"]["cs"]
    assert final["results"]["attacker"]["attacker_wins"] == own["results"][cs_label]["attacker_wins"]
    assert main(["eval", "--run", str(run), "--phase", "pre", "--episodes", "4", "--references", "",
                 "--json", str(tmp_path / "pre.json")]) == 0
    pre = json.loads((tmp_path / "pre.json").read_text())
    assert pre["results"]["attacker"]["attacker_wins"] == own["results"][own["labels"]["pre"]]["attacker_wins"]
    assert main(["eval", "--run", str(run / "cs"), "--episodes", "4", "--references", "",
                 "--json", str(tmp_path / "phase.json")]) == 0  # a phase folder
    phase = json.loads((tmp_path / "phase.json").read_text())
    assert phase["results"]["attacker"]["attacker_wins"] == own["results"][cs_label]["attacker_wins"]
    gif = tmp_path / "cs.gif"
    assert main(["record", "--run", str(run), "--max-steps", "5", "--out", str(gif)]) == 0
    assert gif.stat().st_size > 0 and "wrote" in capsys.readouterr().out
    import imageio.v2 as imageio

    assert len(imageio.mimread(gif)) == 6  # the first frame and one per step


def test_eval_takes_a_scripted_attacker_by_name(tmp_path):
    assert main(["eval", "--game", "pass2d", "--attacker", "scripted:tracker", "--episodes", "10",
                 "--references", "zero", "--json", str(tmp_path / "s.json")]) == 0
    res = json.loads((tmp_path / "s.json").read_text())
    assert res["attacker"] == "scripted:tracker" and res["results"]["attacker"]["episodes"] == 10
    assert set(res["results"]) == {"attacker", "zero"}


def _cs_tiny_config(tmp_path):
    path = tmp_path / "cs.yaml"
    path.write_text("extra:\n  finetune_steps: 256\n  mask_updates: 1\n  mask_min_updates: 1\n"
                    "  mask_refit_updates: 1\n  mask_n_steps: 64\n  warm_start_epochs: 1\n"
                    "  validation_episodes: 2\n  validation_doses: false\n  gate_margin: null\n")
    return path


def test_sigterm_is_handled_like_ctrl_c(monkeypatch, capsys):
    import os
    import signal
    import time

    import arcs.commands as commands

    def handler(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the signal arrives first
        return 0

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setitem(commands.HANDLERS, "games", handler)
    assert main(["games"]) == 143
    assert "arcs: terminated" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) == before  # restored for whoever called main


_SLEEPER = '''
import os, sys, time
from pathlib import Path

from arcs.commands import HANDLERS, main
from arcs.runs.executors import LocalExecutor

OUT = Path(sys.argv[1])


class Sleeper:
    key, label = "sleeper", "sleeper"

    @property
    def result_path(self):
        return OUT / "result.json"

    def __call__(self, under_ray=False):
        (OUT / "child.pid").write_text(str(os.getpid()))
        time.sleep(120)
        return {}

    def failed(self, error, wall_s=0.0):
        return {"error": error}

    def resources(self):
        return {"num_cpus": 1}


if __name__ == "__main__":
    HANDLERS["games"] = lambda args: LocalExecutor(1).run([Sleeper()], timeout_s=600) and 0
    sys.exit(main(["games"]))
'''


def test_sigterm_stops_the_job_processes_a_command_started(tmp_path):
    """Killing `arcs attack` with SIGTERM must not leave its reward candidates (job processes) running."""
    import os
    import signal
    import time

    script = tmp_path / "sleeper.py"
    script.write_text(_SLEEPER)
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path)], stderr=subprocess.PIPE, text=True)
    pid_file = tmp_path / "child.pid"
    deadline = time.time() + 60
    while not pid_file.is_file() and time.time() < deadline:
        time.sleep(0.1)
    assert pid_file.is_file(), proc.stderr.read() if proc.poll() is not None else "the job never started"
    time.sleep(0.3)
    child = int(pid_file.read_text())
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143
    assert "arcs: terminated" in proc.stderr.read()
    with pytest.raises(ProcessLookupError):
        os.kill(child, 0)  # killed and reaped by the executor
