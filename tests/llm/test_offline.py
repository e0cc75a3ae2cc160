"""The offline generator (not an LLM), answer parsing and prompt templates."""

import json

import numpy as np
import pytest

from arcs.games import make_game
from arcs.llm.base import CandidateView, EvaluationRequest, GenerationRequest
from arcs.llm.offline import OfflineBackend, read_design, refine_design
from arcs.llm.parsing import ParseError, extract_code, parse_choice
from arcs.llm.prompts import PromptBuilder, Templates
from arcs.rewards.sandbox import check_output, check_source, instantiate


def request(game, k=0, best=None, rnd=1):
    g = make_game(game)
    return GenerationRequest(f"r{rnd}-c{k}-a0", rnd, k, 0, "sys", "prompt", g.describe(), g.features(), best,
                             seed=k)


@pytest.mark.parametrize("game", ["sumo2d", "pass2d"])
def test_offline_code_passes_the_gate_and_runs(game):
    g = make_game(game)
    rng = np.random.default_rng(0)
    for k in range(4):
        code = extract_code(OfflineBackend().generate(request(game, k)).text)
        check_source(code)
        obj = instantiate(code)
        dim = g.attacker_observation_space.shape[0]
        s1, s2, so = (rng.standard_normal(dim).astype(np.float32) for _ in range(3))
        r, comps = check_output(obj.compute(s1, s2, np.ones(2, np.float32), "win", so, 1.0, -1.0))
        assert comps["terminal"] > 0 and np.isfinite(r)
        assert read_design(code)["terms"]


def test_offline_feature_terms_equal_the_games_features():
    g = make_game("sumo2d")
    code = extract_code(OfflineBackend().generate(request("sumo2d", 1)).text)  # family 1: levels on all
    obj = instantiate(code)
    rng = np.random.default_rng(1)
    s = rng.standard_normal(20).astype(np.float32)
    for f in g.features():
        fn = getattr(obj, "f_" + f.name)
        assert fn(s.tolist(), s.tolist()) == pytest.approx(f.fn(s, s) / f.scale, rel=1e-5, abs=1e-6)


def fb(wins, comps):
    return [{"timesteps": i, "episodes": 10, "win_rate": w, "episode_length": 50.0, "total_reward": 0.0,
             "game_reward": 0.0, "components": {k: v[i] for k, v in comps.items()}} for i, w in enumerate(wins)]


def test_refinement_follows_the_feedback():
    g = make_game("pass2d")
    feats = g.features()
    design = {"gamma": 0.99, "win_bonus": 10.0, "loss_penalty": -2.0, "game_weight": 0.1, "energy_weight": 0.0,
              "terms": [{"feature": "distance", "kind": "potential", "weight": -1.0},
                        {"feature": "in_front", "kind": "potential", "weight": 1.0},
                        {"feature": "lateral_gap", "kind": "level", "weight": -0.01}]}
    # win rate stays at zero; pot_distance dominates; lvl_lateral_gap never moves
    zero = refine_design(design, fb([0, 0, 0, 0], {"pot_distance": [50, 60, 55, 58], "pot_in_front": [1, 2, 1, 2],
                                                   "lvl_lateral_gap": [0.3, 0.3, 0.3, 0.3], "terminal": [1, 1, 1, 1]}),
                         feats, candidate=0, seed=0)
    w = {t["feature"]: t for t in zero["terms"]}
    assert zero["win_bonus"] == 15.0
    assert w["distance"]["weight"] == pytest.approx(-0.5)
    assert "lateral_gap" not in w  # a level term that never varied is dropped
    assert any(t["feature"] not in ("distance", "in_front", "lateral_gap") for t in zero["terms"])  # one added
    # a component rising with the win rate is strengthened
    up = refine_design(design, fb([0.1, 0.2, 0.3, 0.4], {"pot_in_front": [1, 2, 3, 4], "pot_distance": [1, 1.1, 0.9, 1],
                                                         "lvl_lateral_gap": [0.1, 0.2, 0.1, 0.3], "terminal": [1, 2, 3, 4]}),
                       feats, candidate=0, seed=0)
    assert {t["feature"]: t["weight"] for t in up["terms"]}["in_front"] == pytest.approx(1.3)
    assert any("rose with the win rate" in n for n in up["notes"])


def test_later_rounds_refine_the_best_candidate():
    first = OfflineBackend().generate(request("pass2d", 2)).text
    best = CandidateView("round 1 candidate 2", extract_code(first), fb([0, 0, 0], {"terminal": [1, 1, 1]}))
    second = OfflineBackend().generate(request("pass2d", 0, best=best, rnd=2)).text
    assert "refined from round 1 candidate 2" in second
    assert read_design(extract_code(second))["win_bonus"] > read_design(extract_code(first))["win_bonus"]


def test_offline_evaluator_picks_by_feedback():
    views = [CandidateView("a", "x", fb([0.1, 0.5, 0.6], {})), CandidateView("b", "x", fb([0.3, 0.2, 0.2], {})),
             CandidateView("c", None, [], error="refused"), CandidateView("d", "x", fb([0.0, 0.7, 0.9], {}))]
    text = OfflineBackend().evaluate(EvaluationRequest("r1-eval", 1, "s", "p", views)).text
    choice = parse_choice(text, len(views))
    assert choice.index == 3 and "win rate" in choice.reason
    none = OfflineBackend().evaluate(EvaluationRequest("r1-eval", 1, "s", "p", views[2:3])).text
    with pytest.raises(ParseError):
        parse_choice(none, 1)


# -- parsing -----------------------------------------------------------------------------------


def test_extract_code_variants():
    cls = "class RewardCalculator:\n    def compute(self, *a):\n        return 0.0, {}\n"
    assert extract_code(f"text\n```python\n{cls}```\nmore") == cls
    assert extract_code(f"```\n{cls}```") == cls
    assert extract_code(f"```py\nx = 1\n```\n```python\n{cls}```") == cls  # the block with the class
    assert extract_code(cls) == cls  # a bare answer that is code
    for bad in ("", "no code here", "```python\nx = 1\n```\n```python\ny = 2\n```", "```json\n{}\n```"):
        with pytest.raises(ParseError):
            extract_code(bad)


def test_parse_choice_variants():
    assert parse_choice('{"best": 1, "reason": "r"}', 3).index == 1
    assert parse_choice('I pick:\n```json\n{"best": 2, "reason": "trend"}\n```', 3).reason == "trend"
    assert parse_choice('{"index": "0"}', 1).index == 0
    for bad in ("", "candidate 1", '{"best": 3}', '{"best": -1}', '{"best": true}', '{"best": null}', '{"x": 1}'):
        with pytest.raises(ParseError):
            parse_choice(bad, 3)


# -- prompts -------------------------------------------------------------------------------------


def test_round_one_prompt_has_static_information_only():
    pb = PromptBuilder(make_game("sumo2d"))
    p = pb.generation(None, [])
    d = make_game("sumo2d").describe()
    assert d.observation_text() in p and d.victory_rules in p and "RewardCalculator" in p
    assert "best reward so far" not in p and "failed" not in p


def test_templates_can_be_overridden(tmp_path):
    (tmp_path / "generate.txt").write_text("CUSTOM $base $history $failures $retry")
    pb = PromptBuilder(make_game("pass2d"), Templates(tmp_path))
    assert pb.generation(None, []).startswith("CUSTOM ")
    (tmp_path / "evaluate.txt").write_text("$nonsense")
    with pytest.raises(Exception, match="placeholder"):
        PromptBuilder(make_game("pass2d"), Templates(tmp_path)).evaluation([])


def test_feedback_details_use_the_papers_names():
    pb = PromptBuilder(make_game("pass2d"))
    view = CandidateView("round 1 candidate 0", "class RewardCalculator: pass",
                         fb([0.25], {"terminal": [2.0]}))
    p = pb.generation(view, [CandidateView("round 1 candidate 1", None, [], "it broke")])
    line = next(ln for ln in p.splitlines() if ln.startswith("{'timesteps'"))
    assert json.loads(line.replace("'", '"'))["winning_rate"] == 0.25
    assert "it broke" in p


def test_offline_evaluator_says_when_a_tie_was_broken():
    def view(label, reward):
        rows = fb([0.0, 0.0, 0.0], {})
        for r in rows:
            r["game_reward"] = reward
        return CandidateView(label, "x", rows)

    views = [view("a", -20.0), view("b", -5.0), view("c", -12.0)]
    choice = parse_choice(OfflineBackend().evaluate(EvaluationRequest("r1-eval", 1, "s", "p", views)).text, 3)
    assert choice.index == 1
    assert "3 candidates tie" in choice.reason and "broken by the final game reward" in choice.reason
