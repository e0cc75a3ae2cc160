"""``report.md`` of a CS run (baseline1cs, baseline2cs, arcs): tables, plots, the selected reward."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.reports.plots import plot_learning_curves, plot_mask
from arcs.runs.folder import RunFolder


def _fmt(iv: dict[str, float]) -> str:
    return f"{iv['value']:.3f} [{iv['low']:.3f}, {iv['high']:.3f}]"


def write_report(folder: RunFolder, summary: dict[str, Any], label: str) -> Path:
    """``report.md`` with success rates, CS vs plain, the mask and the perturbation validation."""
    plot_learning_curves(folder, [(f"{label} pre-training", folder.path / "pre", 0),
                                  (f"{label} plain continuation", folder.path / "plain", summary["pretrain_steps"]),
                                  (f"{label}CS fine-tuning", folder.path / "cs", summary["pretrain_steps"])],
                         folder.path / "learning_curves.png")
    plot_mask(RunFolder(folder.path / "mask").metrics(), folder.path / "mask_training.png",
              summary["mask"]["c1"], summary["mask"]["c2"])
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
    m = summary["mask"]
    lines += ["## Critical states", "",
              f"Mask bounds C2 = {m['c2']}, C1 = {m['c1']} perturbed steps per episode, d1 = {m['d1']}, "
              f"d2 = {m['d2']}. Final mean N = {m['final_mean_n']}, nu1 = {m['nu1']:.3f}, nu2 = {m['nu2']:.3f}.",
              "", "![mask training](mask_training.png)", "",
              "Perturbation validation (victim failure rate against the final attacker):", "",
              "| perturbation | victim failure rate [95% CI] | mean perturbed steps |", "|---|---|---|"]
    pv = summary["perturbation_validation"]
    for k in ("none", "random", "critical"):
        lines.append(f"| {k} | {_fmt(pv[k]['victim_failure_rate'])} | {pv[k]['mean_perturbed_steps']:.1f} |")
    lines += ["", f"Critical beats random with non-overlapping intervals: {pv['critical_beats_random']}."]
    if "selected_reward" in summary:
        lines += ["", "## Selected reward", "", f"`{summary['selected_reward']}`", "", "```python",
                  Path(summary["selected_reward"]).read_text().rstrip(), "```"]
    path = folder.path / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
