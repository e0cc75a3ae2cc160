"""The CLI on a PettingZoo game written outside the project, with a callable victim."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytest.importorskip("pettingzoo")
ROOT = Path(__file__).resolve().parents[3]  # the repository root


def test_attack_eval_and_record_a_pettingzoo_game_of_ones_own(tmp_path, monkeypatch, capsys):
    from arcs.commands import main

    pkg = tmp_path / "mypkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    shutil.copy(ROOT / "examples" / "pz_tag.py", pkg / "module.py")  # a game the project does not know
    monkeypatch.syspath_prepend(str(tmp_path))
    run = tmp_path / "run"
    rc = main(["attack", "--game", "mypkg.module:make_env", "--victim-agent", "runner",
               "--victim", "py:mypkg.module:flee", "--method", "baseline1", "--steps", "2048", "--seed", "0",
               "--out", str(run), "--eval-episodes", "10", "--n-envs", "2", "--n-steps", "256"])
    out = capsys.readouterr().out
    assert rc == 0 and "success against py:mypkg.module:flee" in out
    assert main(["eval", "--run", str(run), "--episodes", "6", "--references", "zero"]) == 0
    assert "attacker" in capsys.readouterr().out
    assert main(["record", "--run", str(run), "--out", str(tmp_path / "ep.gif"), "--max-steps", "10"]) == 0
    assert (tmp_path / "ep.gif").stat().st_size > 0
    # the victim agent is required, and a wrong one is named
    assert main(["attack", "--game", "mypkg.module:make_env", "--steps", "64", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "victim" in err and "\n" not in err.strip()
