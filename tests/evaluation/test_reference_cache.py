"""The reference attackers' results are cached between runs, keyed by everything they depend on."""

from __future__ import annotations

import json

import pytest

from arcs.config import AttackConfig


def _eval(cfg: AttackConfig):
    from arcs.methods.training import evaluate_with_references

    return evaluate_with_references(cfg, None, None)


def test_a_second_run_reads_the_references_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ARCS_CACHE_DIR", str(tmp_path / "cache"))
    cfg = AttackConfig(game="pass2d", eval_episodes=12)
    first, second = _eval(cfg), _eval(cfg)
    assert first["references_from_cache"] == {"zero": False, "random": False}
    assert second["references_from_cache"] == {"zero": True, "random": True}
    assert first["results"] == second["results"]
    files = list((tmp_path / "cache" / "references").glob("*.json"))
    assert len(files) == 2
    # another episode count, seed or victim is another key
    assert _eval(AttackConfig(game="pass2d", eval_episodes=13))["references_from_cache"]["zero"] is False
    assert _eval(AttackConfig(game="pass2d", eval_episodes=12, eval_seed=1))["references_from_cache"]["zero"] is False
    # a damaged entry is recomputed, with the same result
    for f in (tmp_path / "cache" / "references").glob("*.json"):
        f.write_text("{not json")
    again = _eval(cfg)
    assert again["references_from_cache"] == {"zero": False, "random": False}
    assert again["results"] == first["results"]


def test_the_cache_can_be_turned_off(tmp_path, monkeypatch):
    monkeypatch.setenv("ARCS_CACHE_DIR", "off")
    cfg = AttackConfig(game="pass2d", eval_episodes=8)
    assert _eval(cfg)["references_from_cache"]["zero"] is False
    assert _eval(cfg)["references_from_cache"]["zero"] is False


def test_a_victim_file_that_changes_misses_the_cache(tmp_path, monkeypatch):
    from arcs.evaluation.cache import reference_key
    from arcs.train.attacker_env import EnvSpec

    victim = tmp_path / "victim.zip"
    victim.write_bytes(b"one")
    spec = EnvSpec("pass2d", victim=f"sb3:{victim}")
    k1 = reference_key(spec, "zero", 10, 0)
    victim.write_bytes(b"two!")
    k2 = reference_key(spec, "zero", 10, 0)
    assert json.dumps(k1) != json.dumps(k2) and k1["package"] == k2["package"]


@pytest.mark.slow
def test_chunked_evaluation_is_the_same_on_one_process_or_several(monkeypatch):
    import arcs.evaluation.parallel as par
    from arcs.evaluation.parallel import ReferenceRecipe, chunks, evaluate_chunked
    from arcs.train.attacker_env import EnvSpec

    assert chunks(120) == [(0, 50), (50, 50), (100, 20)]
    spec = EnvSpec("pass2d")
    monkeypatch.setattr(par, "POOL_START_S", 0.0)  # use the pool even for this cheap game
    serial = evaluate_chunked(spec, ReferenceRecipe("random", spec), 120, 7, workers=1)
    pooled = evaluate_chunked(spec, ReferenceRecipe("random", spec), 120, 7, workers=2)
    assert serial == pooled and serial.episodes == 120
    assert sum(serial.reasons.values()) == 120
