"""``arcs``: the whole of Algorithm 1 in one command.

1. reward iteration optimisation (module 1), as ``ar`` runs it
   (:func:`arcs.methods.reward_selection.select_reward`, ``offline`` generator by
   default: no API key needed);
2. the CS pipeline of :mod:`arcs.methods.cs` on the selected reward: AR
   pre-training, the mask, the plain continuation and ARCS fine-tuning,
   evaluation, perturbation validation and ``report.md``.

Settings: :class:`arcs.methods.cs.settings.ARCSSettings` (the search's and the CS pipeline's).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from arcs.config import AttackConfig
from arcs.methods.cs import ARCSSettings, run_cs_pipeline
from arcs.methods.registry import register_method
from arcs.methods.reward_selection import select_reward, selected_attacker
from arcs.methods.siblings import race_siblings
from arcs.runs.folder import RunFolder


def run_arcs(cfg: AttackConfig, folder: RunFolder, resume: bool, settings: ARCSSettings) -> dict[str, Any]:
    reward = cfg.reward or f"file:{select_reward(cfg, folder, resume, settings)}"
    init_from, continued = selected_attacker(folder, settings) if not cfg.reward else (None, {})
    init_from, race = race_siblings(cfg, folder, reward, settings, init_from)
    if race:  # the pre-training continues the best sibling for the rest of its budget
        chosen = race["rows"][race["chosen"]]
        continued = {**continued, "sibling": chosen["label"],
                     "candidate_steps": continued.get("candidate_steps", 0) + race["steps_each"]}
        cfg = dataclasses.replace(cfg, steps=cfg.steps - race["steps_trained"])
    return run_cs_pipeline(cfg, folder, resume, reward, "AR", settings, init_from=init_from, continued=continued,
                           siblings=race)


register_method("arcs", "ARCS: LLM reward search, then pre-training and critical-state fine-tuning",
                run_arcs, ARCSSettings)
