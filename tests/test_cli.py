import subprocess
import sys

import pytest

from arcs.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "arcs.cli", *args], capture_output=True, text=True, timeout=120)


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
    import json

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
