"""Module 1 as a method step: run (or resume) the reward search and return the selected reward file.

``ar`` and ``arcs`` both start here; the search lives in ``RUN/search``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.errors import ArcsError
from arcs.methods.settings import SearchSettings
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed
from arcs.search.config import SearchConfig


def search_config(cfg: AttackConfig, settings: SearchSettings) -> SearchConfig:
    """The reward search's configuration for an attack run (budgets resolved from ``cfg.steps``)."""
    from arcs.llm.registry import LLMSettings

    s = settings.resolve(cfg)
    try:
        llm_settings = LLMSettings(**s.llm_settings)
    except TypeError as exc:
        raise ArcsError(f"bad extra.llm_settings in the config: {exc}") from None
    assert s.search_steps is not None
    return SearchConfig(game=cfg.game, victim=cfg.victim, game_kwargs=dict(cfg.game_kwargs), llm=s.llm, rounds=s.rounds, candidates=s.candidates,
                        steps=s.search_steps, seed=cfg.seed, workers=s.workers, executor=s.executor,
                        ray_address=s.ray_address, chain=s.chain, victim_stochastic=cfg.victim_stochastic, ppo=cfg.ppo,
                        llm_settings=llm_settings)


def select_reward(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: SearchSettings) -> Path:
    """Run (or resume) the reward search into ``folder/search``; the selected reward file."""
    from arcs.search.loop import run_search

    out = folder.path / "search"
    selected = out / "selected_reward.py"
    if selected.is_file() and (out / "summary.json").is_file():
        return selected
    scfg = search_config(cfg, settings)
    scfg.validate()
    again = resume and (out / "search.json").is_file()
    with timed(folder.path, "search"):
        return run_search(scfg, out, resume=again).selected


def selected_attacker(folder: RunFolder, settings: SearchSettings) -> tuple[tuple[Path, Path] | None, dict[str, Any]]:
    """With ``continue_candidate``: the selected candidate's attacker (model zip, normaliser) to start the
    final training from, and what ``eval.json`` records of it; otherwise (None, {})."""
    summary = folder.path / "search" / "summary.json"
    if not settings.continue_candidate or not summary.is_file():
        return None, {}
    sel = folder.read("search/summary.json")["selected"]
    if "attacker" not in sel:
        raise ArcsError(f"continue_candidate: the selected candidate ({sel['label']}) left no attacker in "
                        f"{folder.path / 'search'}; the search ran before candidates kept theirs, so run it "
                        "again in a new run folder or set continue_candidate: false")
    info = {"candidate": sel["label"], "candidate_steps": int(sel["attacker_steps"])}
    return (Path(sel["attacker"]), Path(sel["vecnormalize"])), info


def search_record(folder: RunFolder) -> dict[str, Any]:
    """What a method's ``eval.json`` records of the search in ``folder/search`` (nothing without one): the
    selected candidate and every step the search trained."""
    if not (folder.path / "search" / "summary.json").is_file():
        return {}
    summary = folder.read("search/summary.json")
    return {"search": summary["selected"], "search_steps_trained": summary.get("steps_trained")}
