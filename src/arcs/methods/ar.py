"""AR: reward search (module 1), then an attacker trained on the selected reward.

Settings: :class:`arcs.methods.settings.SearchSettings` (config key ``extra``).
The search lives in ``RUN/search``; the final attacker trains for ``steps`` on
``RUN/search/selected_reward.py``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from arcs.config import AttackConfig
from arcs.methods.registry import register_method
from arcs.methods.reward_selection import search_record, select_reward, selected_attacker
from arcs.methods.settings import SearchSettings
from arcs.methods.siblings import race_siblings
from arcs.methods.training import evaluate_with_references, train_and_save
from arcs.rewards.resolve import reward_file
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed
from arcs.train.ppo import TrainResult


def train_on_reward(cfg: AttackConfig, folder: RunFolder, resume: bool, reward_file: Path,
                    **train_kwargs: Any) -> TrainResult:
    """Train the attacker for ``cfg.steps`` on ``reward_file`` into ``folder`` (the reward is resolved, and
    validated against the configured victim, by :func:`arcs.rewards.resolve.resolve` like every other)."""
    return train_and_save(cfg, folder, resume, f"file:{Path(reward_file).resolve()}", **train_kwargs)


def run_ar(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: SearchSettings) -> dict[str, Any]:
    selected = reward_file(cfg.reward) if cfg.reward else None
    if selected is None:
        selected = select_reward(cfg, folder, resume, settings)
    init_from, continued = selected_attacker(folder, settings) if not cfg.reward else (None, {})
    reward = f"file:{Path(selected).resolve()}"
    init_from, race = race_siblings(cfg, folder, reward, settings, init_from)
    final = dataclasses.replace(cfg, steps=cfg.steps - race["steps_trained"]) if race else cfg
    result = train_on_reward(final, folder, resume, selected, init_from=init_from)
    with timed(folder.path, "evaluate"):
        ev = evaluate_with_references(cfg, folder.path / "attacker.zip", folder.path / "vecnormalize.pkl")
    ev["timesteps"] = result.timesteps + (race["steps_trained"] if race else 0)  # every step of the budget
    ev["resumed_from"] = result.resumed_from
    ev["reward_file"] = str(selected)
    ev.update(search_record(folder))
    if race:
        ev["siblings"] = race
    behind = (continued.get("candidate_steps", 0) if continued else 0) + (race["steps_each"] if race else 0)
    if continued or race:  # the attacker's own lineage: what it continued, then the final training
        ev["continued_from"] = {**continued, **({"sibling": race["rows"][race["chosen"]]["label"]} if race else {}),
                                "attacker_steps": behind + result.timesteps}
    folder.write("eval.json", ev)
    return ev


register_method("ar", "AR: LLM reward search (module 1), then PPO on the selected reward", run_ar,
                SearchSettings)
