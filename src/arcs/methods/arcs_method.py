"""``arcs``: the whole of Algorithm 1 in one command.

1. reward iteration optimisation (module 1) in ``search/`` with the configured LLM
   backend (``offline`` by default: no API key needed);
2. the CS pipeline of :mod:`arcs.methods.critical_state` on the selected reward:
   AR pre-training, the mask, the plain continuation and ARCS fine-tuning,
   evaluation, perturbation validation and ``report.md``.

Search settings come from ``AttackConfig.extra``: ``llm`` (default "offline"),
``rounds`` (4), ``candidates`` (4), ``search_steps`` (per-candidate budget,
default ``steps // 4``), ``workers`` (2), ``executor`` ("local"), ``ray_address``
and ``llm_settings`` (a mapping of :class:`arcs.llm.registry.LLMSettings` fields:
``base_url``, ``api_key_env``, ``temperature``, ``timeout_s``, ...; an API key
itself is better left in the environment).
"""

from __future__ import annotations

from typing import Any

from arcs.config import AttackConfig
from arcs.methods.critical_state import run_cs_pipeline
from arcs.methods.registry import register_method
from arcs.runs.folder import RunFolder

SEARCH_KEYS = ("llm", "rounds", "candidates", "search_steps", "workers", "executor", "ray_address")


def search_config(cfg: AttackConfig) -> Any:
    """The reward search's settings derived from an attack config."""
    from arcs.errors import ArcsError
    from arcs.llm.registry import LLMSettings
    from arcs.search.config import SearchConfig

    extra = cfg.extra
    try:
        llm_settings = LLMSettings(**extra.get("llm_settings", {}))
    except TypeError as exc:
        raise ArcsError(f"bad extra.llm_settings in the config: {exc}") from None
    return SearchConfig(
        game=cfg.game, victim=cfg.victim, llm=extra.get("llm", "offline"), rounds=int(extra.get("rounds", 4)),
        candidates=int(extra.get("candidates", 4)), steps=int(extra.get("search_steps", max(cfg.steps // 4, 1))),
        seed=cfg.seed, workers=int(extra.get("workers", 2)), executor=extra.get("executor", "local"),
        ray_address=extra.get("ray_address"), victim_stochastic=cfg.victim_stochastic, ppo=cfg.ppo,
        llm_settings=llm_settings,
    )


def select_reward(cfg: AttackConfig, folder: RunFolder, resume: bool) -> str:
    """Run (or resume) the reward search in ``folder/search``; the selected reward as ``file:PATH``."""
    from arcs.search.loop import run_search

    search_dir = folder.path / "search"
    scfg = search_config(cfg)
    scfg.validate()
    result = run_search(scfg, search_dir, resume=resume and search_dir.exists())
    return f"file:{result.selected}"


def run_arcs(cfg: AttackConfig, folder: RunFolder, resume: bool) -> dict[str, Any]:
    reward = cfg.reward or select_reward(cfg, folder, resume)
    summary = run_cs_pipeline(cfg, folder, resume, reward, label="AR")
    return summary


register_method("arcs", "ARCS: LLM reward search, then pre-training and critical-state fine-tuning",
                run_arcs)
