"""First-run rough edges (issue 30): each mistake gets one actionable line and a recoverable run folder."""

from __future__ import annotations

import json
import textwrap

from arcs.commands import main

TINY = ["--n-envs", "2", "--n-steps", "256", "--batch-size", "256", "--eval-episodes", "2"]


def _run(tmp_path, *extra: str) -> int | None:
    return main(["attack", "--game", "sumo2d", "--method", "baseline1", "--steps", "512",
                 "--out", str(tmp_path / "run"), *TINY, *extra])


def _one_line(err: str) -> str:
    err = err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_a_truncated_config_json_gets_one_line_from_show_and_eval(tmp_path, capsys):
    assert _run(tmp_path) in (0, None)
    cfg = tmp_path / "run" / "config.json"
    cfg.write_text(cfg.read_text()[:40])
    capsys.readouterr()
    for cmd in (["show", str(tmp_path / "run")], ["eval", "--run", str(tmp_path / "run")]):
        assert main(cmd) == 2
        err = _one_line(capsys.readouterr().err)
        assert "config.json cannot be read" in err and "not valid JSON" in err


def test_a_negative_seed_is_refused_before_a_run_folder_exists(tmp_path, capsys):
    assert _run(tmp_path, "--seed", "-1") == 2
    assert "--seed must be an integer from 0" in _one_line(capsys.readouterr().err)
    assert not (tmp_path / "run").exists()


def test_resume_refuses_a_seed_other_than_the_runs(tmp_path, capsys):
    assert _run(tmp_path) in (0, None)
    capsys.readouterr()
    assert main(["attack", "--resume", "--out", str(tmp_path / "run"), "--seed", "3"]) == 2
    err = _one_line(capsys.readouterr().err)
    assert "--seed 3 (the run has 0)" in err
    # the same command as the run's, plus --resume, still works (README's advice)
    assert _run(tmp_path, "--resume") in (0, None)


def test_eval_falls_back_to_the_newest_good_checkpoint(tmp_path, capsys):
    assert main(["attack", "--game", "sumo2d", "--method", "baseline1", "--steps", "2048", "--checkpoint-every",
                 "512", "--out", str(tmp_path / "run"), *TINY]) in (0, None)
    run = tmp_path / "run"
    (run / "attacker.zip").unlink()  # as if it stopped before its final attacker
    latest = json.loads((run / "checkpoints" / "latest.json").read_text())
    (run / "checkpoints" / latest["model"]).unlink()  # latest.json now names a deleted checkpoint
    capsys.readouterr()
    assert main(["eval", "--run", str(run), "--episodes", "2"]) in (0, None)
    err = capsys.readouterr().err
    assert "falling back to the newest good checkpoint" in err and "no attacker yet" not in err


def test_a_victim_that_raises_is_named_and_no_checkpoint_is_claimed(tmp_path, capsys, monkeypatch):
    (tmp_path / "flaky_victim.py").write_text(textwrap.dedent("""
        import numpy as np
        calls = [0]

        def policy(obs):
            calls[0] += 1
            if calls[0] > 40:
                raise ValueError("sensor dropped out")
            return np.zeros(2, dtype=np.float32)
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    rc = main(["attack", "--game", "sumo2d", "--victim", "py:flaky_victim:policy", "--method", "baseline1",
               "--steps", "512", "--out", str(tmp_path / "run"), *TINY, "--vec-env", "dummy"])
    assert rc == 2
    err = _one_line(capsys.readouterr().err)
    assert "the victim policy raised ValueError: sensor dropped out" in err
    assert "No checkpoint was finished yet" in err and "Finished checkpoints are kept" not in err
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["state"] == "failed" and "victim policy raised" in status["error"]


def test_grid_takes_attacks_flags_and_fails_when_a_cell_fails(tmp_path, capsys):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("ppo: {n_envs: 2, n_steps: 256, batch_size: 256}\n")
    grid = tmp_path / "grid"
    assert main(["grid", "--out", str(grid), "--games", "sumo2d", "--methods", "baseline1", "--seeds", "0",
                 "--steps", "512", "--eval-episodes", "3", "--victim", "builtin:sumo2d-rush500k",
                 "--config", str(cfg)]) == 0
    saved = json.loads((grid / "sumo2d" / "baseline1" / "seed0" / "config.json").read_text())
    assert saved["eval_episodes"] == 3 and saved["victim"] == "builtin:sumo2d-rush500k"
    capsys.readouterr()
    bad = tmp_path / "bad"
    assert main(["grid", "--out", str(bad), "--games", "sumo2d", "--methods", "baseline1", "--seeds", "0",
                 "--steps", "512", "--victim", "builtin:no-such-victim", "--config", str(cfg)]) == 1
    err = capsys.readouterr().err
    assert "cell failed: " in err and "the grid is not complete" in err


def test_steps_that_round_up_to_a_rollout_are_said_and_the_steps_taken_reported(tmp_path, capsys):
    assert main(["attack", "--game", "sumo2d", "--method", "baseline1", "--steps", "100", "--out",
                 str(tmp_path / "run"), *TINY]) in (0, None)
    out = capsys.readouterr().out
    assert "note: --steps 100 trains 512 steps" in out and "attacker trained for 512 env steps" in out
    assert json.loads((tmp_path / "run" / "eval.json").read_text())["timesteps"] == 512


HIDDEN_LIMIT_GAME = '''
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

LIMIT = 50  # held in a module constant: the env exposes no step-limit attribute


class Duel(ParallelEnv):
    metadata = {"name": "duel"}
    possible_agents = ["a", "b"]

    def observation_space(self, agent):
        return spaces.Box(-1, 1, (2,), np.float32)

    def action_space(self, agent):
        return spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, seed=None, options=None):
        self.agents, self.t = list(self.possible_agents), 0
        return {a: np.zeros(2, np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.t += 1
        over = self.t >= LIMIT
        obs = {a: np.full(2, self.t / LIMIT, np.float32) for a in self.agents}
        rew = {a: 0.0 for a in self.agents}
        term = {a: False for a in self.agents}
        trunc = {a: over for a in self.agents}
        infos = {a: {} for a in self.agents}
        if over:
            self.agents = []
        return obs, rew, term, trunc, infos


def make_env():
    return Duel()
'''


def test_a_user_games_hidden_step_limit_is_found_before_the_bounds_are_set(tmp_path, capsys, monkeypatch):
    import pytest

    pytest.importorskip("pettingzoo")
    (tmp_path / "duel_game.py").write_text(HIDDEN_LIMIT_GAME)
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "run"
    assert main(["attack", "--game", "duel_game:make_env", "--victim-agent", "b", "--victim", "zero",
                 "--method", "baseline1", "--steps", "512", "--out", str(out), *TINY]) in (0, None)
    assert "were truncated at 50 steps when played, so 50 is used" in capsys.readouterr().out
    assert json.loads((out / "config.json").read_text())["game_kwargs"]["max_steps"] == 50
    from arcs.games import make_game

    assert make_game("duel_game:make_env", victim_agent="b", max_steps=50).critical_defaults.c1 == 4


def test_obs_fields_label_the_state_view():
    import numpy as np
    import pytest

    pytest.importorskip("pettingzoo")
    from arcs.games import make_game

    plain = make_game("examples.pz_tag:make_env", victim_agent="runner")
    named = make_game("examples.pz_tag:make_env", victim_agent="runner",
                      obs_fields=[["own_pos", 2], ["opp_rel_pos", 2], ["goal_rel_pos", 2], "time_left"])
    frames = []
    for game in (plain, named):
        game.reset(seed=0)
        frame = game._state_view()
        assert frame is not None
        frames.append(frame)
    # the labelled view is wider (a column of names) and differs where the names are written
    assert frames[1].shape[1] > frames[0].shape[1]
    assert np.any(frames[1][:, :100] != 255)


def test_a_curve_of_one_point_is_drawn_with_a_marker(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.axes import Axes

    from arcs.reports.grid_report import cells, plot_curves

    assert _run(tmp_path) in (0, None)  # 512 steps of 2 x 256: one metrics row per rollout, two rows
    grid = tmp_path / "grid"
    (grid / "sumo2d" / "baseline1").mkdir(parents=True)
    (tmp_path / "run").rename(grid / "sumo2d" / "baseline1" / "seed0")
    seen = []
    original = Axes.plot

    def spy(self, *args, **kwargs):
        seen.append(kwargs.get("marker"))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Axes, "plot", spy)
    assert plot_curves(cells(grid), "sumo2d", tmp_path / "c.png")
    assert seen == ["o"] and (tmp_path / "c.png").is_file()
