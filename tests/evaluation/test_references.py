"""A game's own reference attackers: declared by the game, evaluated and reported like zero and random."""

from __future__ import annotations

import numpy as np
import pytest

from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.evaluation.references import reference_policy, reference_spec, references_for
from arcs.games import GAMES, make_game, register_game
from arcs.games.base import ReferenceAttacker
from arcs.methods.training import evaluate_with_references
from arcs.reports.grid_report import results
from arcs.train.attacker_env import EnvSpec

FULL_PUSH = ReferenceAttacker("full-push", "every motor at +1, always",
                              lambda space, seed: lambda obs: np.ones((len(obs), *space.shape), dtype=np.float32))


def pushy_sumo(**kwargs):
    """sumo2d with one reference attacker of its own."""
    game = make_game("sumo2d", **kwargs)
    game.reference_attackers = lambda: (FULL_PUSH,)
    return game


@pytest.fixture(scope="module", autouse=True)
def registered():
    register_game("pushy-sumo", "sumo2d with a reference attacker of its own", __name__, "pushy_sumo")
    yield
    GAMES._entries.pop("pushy-sumo", None)


def test_a_games_own_reference_is_listed_built_and_evaluated():
    spec = EnvSpec("pushy-sumo")
    assert references_for(spec.make_game()) == ("zero", "random", "full-push")
    assert references_for(make_game("sumo2d")) == ("zero", "random")
    assert reference_spec("full-push", spec) == spec  # it needs no game options
    act = reference_policy("full-push", spec)(np.zeros((3, spec.make_game().attacker_observation_space.shape[0])))
    assert act.shape == (3, 2) and (act == 1).all()
    with pytest.raises(ArcsError, match="no reference attacker 'nobody'; it has: zero, random, full-push"):
        reference_policy("nobody", spec)

    ev = evaluate_with_references(AttackConfig(game="pushy-sumo", eval_episodes=12, eval_workers=1), None, None)
    assert ev["references"] == ["zero", "random", "full-push"]
    assert set(ev["results"]) == {"zero", "random", "full-push"}
    push, zero = ev["results"]["full-push"], ev["results"]["zero"]
    assert push["episodes"] == 12
    assert (push["attacker_wins"], push["mean_length"]) != (zero["attacker_wins"], zero["mean_length"])

    # the grid report counts it as a reference (no budget, once per seed), not as a method's column
    rows = results([{"finished": True, "game": "pushy-sumo", "method": "baseline1", "seed": 0,
                     "config": {"steps": 1000}, "eval": ev}])
    assert {r["attacker"]: r["reference"] for r in rows} == {"zero": True, "random": True, "full-push": True}
