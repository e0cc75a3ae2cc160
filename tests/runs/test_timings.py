import json
import time

import pytest

from arcs.runs.timings import describe, read_timings, summarise, timed


def test_a_phase_is_timed_and_an_interrupted_one_kept(tmp_path):
    with timed(tmp_path, "search"):
        time.sleep(0.05)
        sum(i * i for i in range(200_000))  # some CPU time
    with pytest.raises(KeyboardInterrupt), timed(tmp_path, "pretrain"):
        raise KeyboardInterrupt
    rows = read_timings(tmp_path)
    assert [r["phase"] for r in rows] == ["search", "pretrain"]
    assert rows[0]["wall_s"] >= 0.05 and rows[0]["cpu_s"] > 0 and "interrupted" not in rows[0]
    assert rows[1]["interrupted"] is True
    assert all(isinstance(r["load_start"], float) for r in rows)


def test_summary_adds_the_sessions_of_a_resumed_run(tmp_path):
    rows = [{"phase": "search", "wall_s": 100.0, "cpu_s": 190.0, "load_start": 0.2, "load_end": 1.9},
            {"phase": "run", "wall_s": 101.0, "cpu_s": 191.0, "interrupted": True},
            {"phase": "search", "wall_s": 20.0, "cpu_s": 39.0},
            {"phase": "pretrain", "wall_s": 45.0, "cpu_s": 88.0, "load_start": 2.5, "load_end": 1.0},
            {"phase": "run", "wall_s": 70.0, "cpu_s": 130.0}]
    s = summarise(rows)
    assert s["wall_s"] == 171.0 and s["sessions"] == 2 and s["max_load"] == 2.5
    assert s["phases"] == {"search": {"wall_s": 120.0, "cpu_s": 229.0, "sessions": 2},
                           "pretrain": {"wall_s": 45.0, "cpu_s": 88.0, "sessions": 1}}
    text = describe(s)
    assert text.startswith("wall time 171 s (search 120, pretrain 45)") and "2 sessions (resumed)" in text


def test_a_torn_last_line_is_dropped(tmp_path):
    (tmp_path / "timings.jsonl").write_text(json.dumps({"phase": "run", "wall_s": 3.0, "cpu_s": 1.0}) + "\n{\"pha")
    assert summarise(read_timings(tmp_path))["wall_s"] == 3.0


def test_a_folder_that_is_gone_is_not_recreated(tmp_path):
    with timed(tmp_path / "gone", "run"):
        pass
    assert not (tmp_path / "gone").exists()
