import json

from arcs.experiments.grid import collect, summarize


def _cell(root, game, method, seed, wins):
    d = root / game / method / f"seed{seed}"
    d.mkdir(parents=True)
    res = lambda w: {"success_rate": {"value": w / 100, "low": 0, "high": 1}, "attacker_wins": w,  # noqa: E731
                     "episodes": 100, "ties": 0, "attacker_crashes": 0, "seed": 10000, "victim_wins": 100 - w}
    (d / "eval.json").write_text(json.dumps({"results": {"attacker": res(wins), "zero": res(0), "random": res(1)}}))


def test_grid_summary_aggregates_seeds_and_counts_references_once(tmp_path):
    for seed, wins in enumerate([20, 30, 40]):
        _cell(tmp_path, "pass2d", "baseline2", seed, wins)
    table = collect(tmp_path)
    assert len(table["pass2d"]["baseline2"]) == 3
    text = summarize(tmp_path)
    assert "| baseline2 | 3 | 0.300 [" in text
    assert "| zero (reference) | 1 |" in text and "| random (reference) | 1 |" in text
