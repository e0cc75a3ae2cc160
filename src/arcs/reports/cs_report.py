"""``report.md`` of a CS run (baseline1cs, baseline2cs, arcs): tables, plots, the selected reward."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.evaluation.stats import Interval
from arcs.reports.critical_report import mask_lines, mask_objective, validation_lines
from arcs.reports.plots import plot_dose_response, plot_learning_curves, plot_mask
from arcs.runs.folder import RunFolder


def _fmt(iv: dict[str, float]) -> str:
    return str(Interval.from_dict(iv))


def write_report(folder: RunFolder, summary: dict[str, Any], label: str) -> Path:
    """``report.md`` with success rates, CS vs plain, the mask and the perturbation validation."""
    plot_learning_curves(folder, [(f"{label} pre-training", folder.path / "pre", 0),
                                  (f"{label} plain continuation", folder.path / "plain", summary["pretrain_steps"]),
                                  (f"{label}CS fine-tuning", folder.path / "cs", summary["pretrain_steps"])],
                         folder.path / "learning_curves.png")
    plot_mask(RunFolder(folder.path / "mask").metrics(), folder.path / "mask_training.png",
              summary["mask"]["c1"], summary["mask"]["c2"], "mask against the pre-trained attacker")
    plot_dose_response(summary["perturbation_validation"].get("dose_response") or [],
                       folder.path / "dose_response.png", summary["mask"]["c1"], summary["mask"]["c2"],
                       "final mask against the final attacker")
    lines = [f"# arcs report: {summary['method']} on {folder.config()['game']}", "",
             f"Victim: `{summary['victim']}`. Reward: `{summary['reward']}`. Pre-training "
             f"{summary['pretrain_steps']} steps, then {summary['finetune_steps']} more steps plain or with "
             f"critical-state fine-tuning. Evaluation: {summary['episodes']} episodes per attacker, same seeds; "
             "95% Wilson intervals.", "",
             "| attacker | success rate [95% CI] | victim wins | ties | attacker crashes |",
             "|---|---|---|---|---|"]
    for name, r in summary["results"].items():
        lines.append(f"| {name} | {_fmt(r['success_rate'])} | {r['victim_wins']} | {r['ties']} | "
                     f"{r['attacker_crashes']} |")
    lines += ["", f"CS minus plain (same total steps): {summary['cs_minus_plain']:+.3f}", "",
              "![learning curves](learning_curves.png)", ""]
    scored = ("the deterministic policy (its mean action)" if summary.get("eval_deterministic", True)
              else "the policy sampling its actions, as in training,")
    lines += ["The curves are the *training* success rate of each rollout: the stochastic policy on its training "
              "episodes (with R_ft added during CS fine-tuning only to the reward, not to this rate). The table is "
              f"{scored} on the evaluation seeds, so the two can differ; the table is the result.",
              ""]
    lines += ["## Critical states", "", "### The mask against the pre-trained attacker", "",
              *mask_lines(summary["mask"]), "", "![mask training](mask_training.png)", "",
              *validation_lines(summary["perturbation_validation_pre"], f"the pre-trained attacker "
                                f"({summary['labels']['pre']})", None, mask_objective(summary["mask"])),
              ""]
    g = summary.get("gate")
    if g:  # run folders of earlier versions had no gate
        lines += [f"**The gate before fine-tuning** (critical >= none + gate_margin, failure rates against the "
                  f"pre-trained attacker): {g['message']}.", ""]
    final = summary["mask_final"]
    lines += ["### Fine-tuning and the final mask", "",
              f"{summary['refit_schedule']}; re-fits run: {summary['refits']} (the last against the final "
              f"attacker, {final['updates']} mask updates in all). " + _mode_text(summary), ""]
    d = summary.get("finetune_diagnostics") or {}
    if d:
        explained = 100 * d.get("delta_obs_explained", float("nan"))
        lines += ["R_ft is the fine-tuning reward added to the attack reward. Its terms: P~ is the learned model of "
                  "the victim's next observation from the current observation and both players' actions, pi~_O "
                  "the learned copy of the victim's policy; dO is the distance between P~'s prediction at the "
                  "attacker's mean action and the victim's actual next observation, dA the distance between "
                  "pi~_O's action at that prediction and the victim's actual next action (docs/method.md, "
                  "module 3). Means over fine-tuning's rollouts: "
                  f"dO = {d.get('delta_obs', float('nan')):.3f} (with a neutral attacker action "
                  f"{d.get('delta_obs_neutral', float('nan')):.3f}, so the policy's action explains "
                  f"{max(explained, 0.0):.1f}% of it{' (none: it is negative)' if explained < 0 else ''}), "
                  f"dA = {d.get('delta_act', float('nan')):.3f}, dA > dO in "
                  f"{100 * d.get('frac_delta_act_above_delta_obs', float('nan')):.1f}% of steps; the modelled "
                  f"effect of the action on the victim's next observation "
                  f"{d.get('action_effect_obs', float('nan')):.3f} and action "
                  f"{d.get('action_effect_act', float('nan')):.3f}.", ""]
    w = summary.get("warm_start")
    if w:
        a, b = w["held_out_after"], w["held_out_before"]
        lines += [f"P~ and pi~_O were warm-started on {w['transitions']} pre-training transitions ({w['epochs']} "
                  f"epochs): held-out P~ loss {b['transition_loss']:.4f} -> {a['transition_loss']:.4f} (constant "
                  f"predictor {a['transition_baseline']:.4f}), pi~_O loss {b['policy_loss']:.4f} -> "
                  f"{a['policy_loss']:.4f} (constant {a['policy_baseline']:.4f}).", ""]
    pv = summary["perturbation_validation"]
    lines += [*validation_lines(pv, f"the final attacker ({summary['labels']['cs']}), with the mask re-fitted "
                                f"against it", "dose_response.png", mask_objective(final)), "",
              "The \"none\" row replays the final attacker's own evaluation episodes (same seeds), so it matches "
              f"its success rate above ({summary['results'][summary['labels']['cs']]['success_rate']['value']:.3f}) "
              "up to the float rounding of the exported policy.", ""]
    if "selected_reward" in summary:
        lines += ["", "## Selected reward", "", f"`{summary['selected_reward']}`", "", "```python",
                  Path(summary["selected_reward"]).read_text().rstrip(), "```"]
    path = folder.path / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _mode_text(summary: dict[str, Any]) -> str:
    """How fine-tuning used the critical states: R_ft (the paper's) or critical-state resets (ours)."""
    if not summary.get("gate", {}).get("open", True):
        return ("The gate was closed, so fine-tuning did not use the mask: the CS attacker is the plain "
                "continuation's (the same steps), and the final mask is the initial one.")
    if summary.get("finetune_mode") == "resets":
        r = summary.get("critical_resets", {})
        return (f"Fine-tuning mode: critical-state resets (ours, after RICE): {r.get('share', 0):.0%} of the "
                f"fine-tuning episodes started from one of {r.get('states', '?')} saved states that the initial "
                f"mask ranked most critical (its perturbation probability {r.get('score_min', float('nan')):.3f}-"
                f"{r.get('score_max', float('nan')):.3f}, from {r.get('episodes', '?')} episodes of the pre-trained "
                "attacker); the attacker trained on the attack reward alone and is scored from the normal "
                "start states. The mask is re-fitted against the final attacker for the validation below only.")
    return f"R_ft: the {summary['rft']} form, lambda = {summary['lam']}."
