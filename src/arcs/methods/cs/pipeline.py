"""The CS pipeline: pre-train on a reward, fine-tune with critical states (Algorithm 1, 12-19).

``baseline1cs`` / ``baseline2cs`` / ``arcs`` share it.  Phases (see
:mod:`arcs.methods.cs.phases`), each in a sub-folder of the run folder:

1. ``pre/``: train the attacker on R for ``steps`` while P~ and pi~_O learn online;
2. ``mask/``: train pi_M against the pre-trained attacker (Theorem 2 penalties, real duals),
   and validate it against that attacker: the gate (``gate_margin``);
3. ``plain/``: continue the pre-trained attacker on R alone for ``finetune_steps``;
4. ``cs/``: continue it on R + lambda * R_ft for ``finetune_steps``, re-optimising pi_M
   every K attacker updates (or from critical states, ``finetune_mode: resets``); with the
   gate closed, the plain continuation instead;
5. :func:`evaluate`: pre / plain / cs (and the references), perturbation validation
   of the final mask against the final attacker, ``eval.json`` and ``report.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from arcs.config import AttackConfig
from arcs.critical.perturbation import default_doses, validate_perturbation
from arcs.methods.cs.phases import (
    AttackerFiles,
    CSRun,
    FineTuned,
    Gate,
    InitialMask,
    Pretrained,
    continue_plain,
    finetune,
    gate,
    pretrain,
    train_initial_mask,
)
from arcs.methods.cs.settings import CSSettings
from arcs.methods.reward_selection import search_record
from arcs.methods.training import evaluate_with_references
from arcs.reports.cs_report import write_report
from arcs.runs.folder import RunFolder
from arcs.runs.timings import timed


def _finetune_diagnostics(rows: list[dict[str, Any]]) -> dict[str, float]:
    """Means over fine-tuning's rollouts of R_ft's terms (dO, dA, dO with a neutral action, ...)."""
    keys = ("delta_obs", "delta_act", "delta_obs_neutral", "delta_obs_explained", "action_effect_obs",
            "action_effect_act", "frac_delta_act_above_delta_obs", "r_ft_mean", "transition_loss",
            "transition_baseline", "policy_loss", "policy_baseline")
    return {k: float(np.mean([r[k] for r in rows if k in r])) for k in keys if any(k in r for r in rows)}


def evaluate(run: CSRun, pre: Pretrained, initial: InitialMask, plain: AttackerFiles,
             ft: FineTuned, gated: Gate, spent: int = 0) -> dict[str, Any]:
    """Success of the three attackers (same episodes), both masks validated, the summary.

    The final mask (re-fitted against the final attacker) is validated against
    that attacker on the evaluation's own episode seeds, so its "none" row is
    the CS attacker's own evaluation up to the float rounding of the exported
    policy; the initial mask is validated against the pre-trained attacker.  ``spent``: steps of the
    pre-training's budget spent before it (the siblings' race), counted in the labels and totals.
    """
    cfg, s, label = run.cfg, run.settings, run.label
    evals = {
        "pre": evaluate_with_references(cfg, pre.attacker.model, pre.attacker.norm),
        "plain": evaluate_with_references(cfg, plain.model, plain.norm, ()),
    }
    # with the gate closed the CS attacker is the plain one: the same evaluation
    evals["cs"] = evaluate_with_references(cfg, ft.attacker.model, ft.attacker.norm, ()) if gated.open \
        else evals["plain"]
    doses = default_doses(run.c1, run.c2) if s.validation_doses else None
    table2 = validate_perturbation(run.spec, run.attacker(ft.attacker), ft.mask.policy, s.validation_episodes,
                      seed=cfg.eval_seed, doses=doses)
    table2_pre = gated.validation  # the initial mask against the pre-trained attacker, run before fine-tuning
    assert s.finetune_steps is not None
    results = dict(evals["pre"]["results"])
    pre_steps = cfg.steps + spent
    results[f"{label} ({pre_steps} steps)"] = results.pop("attacker")
    total = pre_steps + s.finetune_steps
    results[f"{label} ({total} steps)"] = evals["plain"]["results"]["attacker"]
    results[f"{label}CS ({total} steps)"] = evals["cs"]["results"]["attacker"]
    summary: dict[str, Any] = {
        "method": cfg.method, "reward": run.reward, "victim": evals["pre"]["victim"], "episodes": cfg.eval_episodes,
        "eval_deterministic": cfg.eval_deterministic,
        "pretrain_steps": pre_steps, "finetune_steps": s.finetune_steps, "results": results,
        "cs_minus_plain": results[f"{label}CS ({total} steps)"]["success_rate"]["value"]
        - results[f"{label} ({total} steps)"]["success_rate"]["value"],
        "labels": {"pre": f"{label} ({pre_steps} steps)", "plain": f"{label} ({total} steps)",
                   "cs": f"{label}CS ({total} steps)"},
        "rft": s.rft, "lam": s.lam, "finetune_mode": s.finetune_mode,
        "mask": initial.result.summary(),
        "mask_final": ft.mask.summary(),
        "refits": ft.refits, "refit_schedule": ft.schedule,
        "warm_start": pre.warm_start,
        "finetune_diagnostics": _finetune_diagnostics(ft.rows),
        "perturbation_validation": table2,
        "perturbation_validation_pre": table2_pre,
        "gate": gated.as_dict(),
        "timesteps": total,
    }
    bank = run.folder.path / "cs" / "critical_states.json"
    if s.finetune_mode == "resets" and bank.is_file():
        summary["critical_resets"] = RunFolder(run.folder.path / "cs").read("critical_states.json")
    if run.reward.startswith("file:"):
        summary["selected_reward"] = run.reward[len("file:"):]
    return summary


def run_cs_pipeline(cfg: AttackConfig, folder: RunFolder, resume: bool, reward: str, label: str,
                    settings: CSSettings, init_from: tuple[Path, Path] | None = None,
                    continued: dict[str, Any] | None = None, siblings: dict[str, Any] | None = None) -> dict[str, Any]:
    """Pre-train on ``reward`` (from the attacker ``init_from`` when given), fine-tune with critical
    states, compare with plain training; report."""
    run = CSRun.create(cfg, settings, folder, resume, reward, label, init_from)
    with timed(folder.path, "pretrain"):
        pre = pretrain(run)
    with timed(folder.path, "mask"):
        initial = train_initial_mask(run, pre)
    with timed(folder.path, "gate"):
        gated = gate(run, pre, initial)
    with timed(folder.path, "plain"):
        plain = continue_plain(run, pre)
    with timed(folder.path, "finetune"):
        ft = finetune(run, pre, initial, plain, gated)
    if (folder.path / "eval.json").is_file():  # evaluated before a stop: the report is redrawn from it
        summary = folder.read("eval.json")
    else:
        with timed(folder.path, "evaluate"):
            summary = evaluate(run, pre, initial, plain, ft, gated,
                               spent=siblings["steps_trained"] if siblings else 0)
        if continued:  # the pre-trained attacker continued the selected search candidate's, or a sibling
            own = summary["timesteps"] - (siblings["steps_trained"] if siblings else 0)  # this run's own training
            summary["continued_from"] = {**continued, "attacker_steps": continued["candidate_steps"] + own}
        if siblings:  # the race came out of the pre-training's budget (counted in its labels and totals)
            summary["siblings"] = siblings
        if "search_steps_trained" in (record := search_record(folder)):
            summary["search_steps_trained"] = record["search_steps_trained"]
        folder.write("eval.json", summary)
    write_report(folder, summary, label)
    return summary
