"""What a new user meets first: game descriptions without the extras, the search's reasons."""

from __future__ import annotations

import pytest

from arcs.errors import ArcsError
from arcs.games import GAMES


@pytest.mark.parametrize("name", [e.name for e in GAMES if e.extra])
def test_stored_descriptions_match_the_live_games(name):
    from arcs.games import make_game
    from arcs.games.static import stored_description

    try:
        live = make_game(name).describe().as_text()
    except ArcsError:
        pytest.skip(f"the {GAMES.entry(name).extra} extra is not installed")
    assert stored_description(name) == live + "\n", "re-run scripts/write_game_descriptions.py"


def test_a_game_is_described_without_its_extra(monkeypatch, capsys):
    import arcs.games
    from arcs.commands import main

    def missing(name, **kwargs):
        raise ArcsError("this game needs the optional 'mujoco' dependencies (mujoco is missing)")

    monkeypatch.setattr(arcs.games, "make_game", missing)
    assert main(["games", "sumo-humans"]) == 0
    out = capsys.readouterr().out
    assert "Sumo" in out and "pip install 'arcs[mujoco]'" in out
    assert main(["games", "nosuchgame"]) == 2


@pytest.mark.slow
def test_the_search_says_why_it_picked_its_best(tmp_path, capsys):
    from arcs.commands import main

    rc = main(["search", "--game", "sumo2d", "--llm", "offline", "--rounds", "1", "--candidates", "2",
               "--steps", "256", "--workers", "1", "--out", str(tmp_path / "s"), "--n-envs", "2", "--n-steps", "64"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "best after round 1:" in out and "final training win rate" in out and "why:" in out


def test_recorded_frames_carry_a_caption_with_the_colour_key(tmp_path):
    import imageio.v2 as imageio
    import numpy as np

    from arcs.evaluation.record import caption, record
    from arcs.evaluation.references import zero_policy
    from arcs.train.attacker_env import EnvSpec

    spec = EnvSpec("sumo2d")
    out = record(spec, zero_policy(spec), tmp_path / "ep.gif", max_steps=3)
    frames = imageio.mimread(tmp_path / "ep.gif")
    raw = spec.make(seed=0).render()
    assert out["frames"] == 4 and frames[0].shape[0] == raw.shape[0] + 30
    plain = caption(raw, "", "")
    keyed = caption(raw, spec.make().game.render_legend, "episode 0")
    assert not np.array_equal(plain[raw.shape[0]:], keyed[raw.shape[0]:])  # the key is drawn below the frame


def test_long_phases_show_a_progress_bar_on_a_terminal(monkeypatch, capsys):
    import sys

    from arcs.evaluation.parallel import ReferenceRecipe, evaluate_chunked
    from arcs.train.attacker_env import EnvSpec

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    spec = EnvSpec("pass2d")
    res = evaluate_chunked(spec, ReferenceRecipe("zero", spec), 60, 0, workers=1)
    assert res.episodes == 60
    assert "evaluating on pass2d" in capsys.readouterr().err  # the bar was drawn on stderr
