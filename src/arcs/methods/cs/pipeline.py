"""The CS pipeline: pre-train on a reward, fine-tune with critical states (Algorithm 1, 12-19).

``baseline1cs`` / ``baseline2cs`` / ``arcs`` share it.  Phases (see
:mod:`arcs.methods.cs.phases`), each in a sub-folder of the run folder:

1. ``pre/``: train the attacker on R for ``steps`` while P~ and pi~_O learn online;
2. ``mask/``: train pi_M against the pre-trained attacker (Theorem 2 penalties, real duals);
3. ``plain/``: continue the pre-trained attacker on R alone for ``finetune_steps``;
4. ``cs/``: continue it on R + lambda * R_ft for ``finetune_steps``, re-optimising pi_M
   every K attacker updates;
5. :func:`evaluate`: pre / plain / cs (and the references), perturbation validation
   of the final mask against the final attacker, ``eval.json`` and ``report.md``.
"""

from __future__ import annotations

from typing import Any

from arcs.config import AttackConfig
from arcs.critical.validate import validate
from arcs.methods.cs.phases import (
    AttackerFiles,
    CSRun,
    FineTuned,
    InitialMask,
    Pretrained,
    continue_plain,
    finetune,
    pretrain,
    train_initial_mask,
)
from arcs.methods.cs.settings import CSSettings
from arcs.methods.training import evaluate_with_references
from arcs.reports.cs_report import write_report
from arcs.runs.folder import RunFolder


def evaluate(run: CSRun, pre: Pretrained, initial: InitialMask, plain: AttackerFiles,
             ft: FineTuned) -> dict[str, Any]:
    """Success of the three attackers (same episodes), validation of the final mask, the summary."""
    cfg, s, label = run.cfg, run.settings, run.label
    evals = {
        "pre": evaluate_with_references(cfg, pre.attacker.model, pre.attacker.norm),
        "plain": evaluate_with_references(cfg, plain.model, plain.norm, ()),
        "cs": evaluate_with_references(cfg, ft.attacker.model, ft.attacker.norm, ()),
    }
    table2 = validate(run.spec, run.attacker(ft.attacker), ft.mask, s.validation_episodes,
                      seed=cfg.eval_seed + 40_000)
    assert s.finetune_steps is not None
    results = dict(evals["pre"]["results"])
    results[f"{label} ({cfg.steps} steps)"] = results.pop("attacker")
    total = cfg.steps + s.finetune_steps
    results[f"{label} ({total} steps)"] = evals["plain"]["results"]["attacker"]
    results[f"{label}CS ({total} steps)"] = evals["cs"]["results"]["attacker"]
    mask_rows = [r for r in initial.folder.metrics() if r.get("episodes")]
    duals = initial.result.duals
    summary: dict[str, Any] = {
        "method": cfg.method, "reward": run.reward, "victim": evals["pre"]["victim"], "episodes": cfg.eval_episodes,
        "pretrain_steps": cfg.steps, "finetune_steps": s.finetune_steps, "results": results,
        "cs_minus_plain": results[f"{label}CS ({total} steps)"]["success_rate"]["value"]
        - results[f"{label} ({total} steps)"]["success_rate"]["value"],
        "labels": {"pre": f"{label} ({cfg.steps} steps)", "plain": f"{label} ({total} steps)",
                   "cs": f"{label}CS ({total} steps)"},
        "mask": {"c1": run.c1, "c2": run.c2, "d1": s.d1, "d2": s.d2,
                 "final_mean_n": float(sum(r["mean_n"] for r in mask_rows[-3:]) / max(len(mask_rows[-3:]), 1))
                 if mask_rows else None,
                 "nu1": duals.nu1, "nu2": duals.nu2},
        "perturbation_validation": table2,
        "timesteps": total,
    }
    if run.reward.startswith("file:"):
        summary["selected_reward"] = run.reward[len("file:"):]
    return summary


def run_cs_pipeline(cfg: AttackConfig, folder: RunFolder, resume: bool, reward: str, label: str,
                    settings: CSSettings) -> dict[str, Any]:
    """Pre-train on ``reward``, fine-tune with critical states, compare with plain training; report."""
    run = CSRun.create(cfg, settings, folder, resume, reward, label)
    pre = pretrain(run)
    initial = train_initial_mask(run, pre)
    plain = continue_plain(run, pre)
    ft = finetune(run, pre, initial)
    if (folder.path / "eval.json").is_file():
        return folder.read("eval.json")
    summary = evaluate(run, pre, initial, plain, ft)
    folder.write("eval.json", summary)
    write_report(folder, summary, label)
    return summary
