"""AR: reward search (module 1), then an attacker trained on the selected reward.

Method settings come from ``AttackConfig.extra`` (``--config`` file key ``extra``):
``llm`` (default offline), ``rounds`` (4), ``candidates`` (4), ``search_steps``
(training steps per candidate, default ``steps // 4``), ``workers`` (1),
``executor`` (local), ``ray_address``, ``llm_settings`` (dict of
:class:`arcs.llm.registry.LLMSettings`).  The search lives in ``RUN/search``;
the final attacker trains for ``steps`` on ``RUN/search/selected_reward.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import arcs.rewards.generated  # noqa: F401  (installs the file:PATH reward loader)
from arcs.config import AttackConfig
from arcs.methods.registry import register_method
from arcs.methods.training import evaluate_with_references, train_and_save
from arcs.runs.folder import RunFolder
from arcs.train.ppo import TrainResult


def search_config(cfg: AttackConfig):
    """The :class:`~arcs.search.config.SearchConfig` an AR run uses (from ``cfg`` and ``cfg.extra``)."""
    from arcs.llm.registry import LLMSettings
    from arcs.search.config import SearchConfig

    x = cfg.extra
    return SearchConfig(game=cfg.game, victim=cfg.victim, llm=x.get("llm", "offline"),
                        rounds=int(x.get("rounds", 4)), candidates=int(x.get("candidates", 4)),
                        steps=int(x.get("search_steps", max(cfg.steps // 4, 1))), seed=cfg.seed,
                        workers=int(x.get("workers", 1)), executor=x.get("executor", "local"),
                        ray_address=x.get("ray_address"), victim_stochastic=cfg.victim_stochastic,
                        ppo=cfg.ppo, llm_settings=LLMSettings(**x.get("llm_settings", {})))


def run_search(cfg: AttackConfig, folder: RunFolder, resume: bool) -> Path:
    """Run (or resume) the reward search into ``folder/search``; the selected reward file."""
    from arcs.search.loop import run_search as _run

    out = folder.path / "search"
    selected = out / "selected_reward.py"
    if selected.is_file() and (out / "summary.json").is_file():
        return selected
    again = resume and (out / "search.json").is_file()
    return _run(search_config(cfg), out, resume=again).selected


def train_on_reward(cfg: AttackConfig, folder: RunFolder, resume: bool, reward_file: Path,
                    **train_kwargs: Any) -> TrainResult:
    """Train the attacker for ``cfg.steps`` on ``reward_file`` (through the safety path) into ``folder``."""
    from arcs.rewards.generated import check_reward_source, guarded_factory, read_reward_file

    source = read_reward_file(reward_file)
    check_reward_source(source, cfg.game, cfg.victim, what=f"reward file {reward_file}")
    return train_and_save(cfg, folder, resume, f"file:{Path(reward_file).resolve()}",
                          reward_factory=guarded_factory(source, label=f"reward {Path(reward_file).name}"),
                          **train_kwargs)


def run_ar(cfg: AttackConfig, folder: RunFolder, resume: bool) -> dict[str, Any]:
    selected = Path(cfg.reward[len("file:"):]) if cfg.reward and cfg.reward.startswith("file:") else None
    if selected is None:
        selected = run_search(cfg, folder, resume)
    result = train_on_reward(cfg, folder, resume, selected)
    ev = evaluate_with_references(cfg, folder.path / "attacker.zip", folder.path / "vecnormalize.pkl")
    ev["timesteps"] = result.timesteps
    ev["resumed_from"] = result.resumed_from
    ev["reward_file"] = str(selected)
    summary = folder.path / "search" / "summary.json"
    if summary.is_file():
        ev["search"] = folder.read("search/summary.json")["selected"]
    folder.write("eval.json", ev)
    return ev


register_method("ar", "AR: LLM reward search (module 1), then PPO on the selected reward", run_ar)
