"""Markdown of the critical-state part: the mask's training and the perturbation validation.

Used by ``arcs critical`` (its ``report.md``) and by the CS methods' report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.evaluation.stats import Interval


def _iv(iv: dict[str, float]) -> str:
    return str(Interval.from_dict(iv))


def mask_objective(mask: dict[str, Any]) -> str:
    """What a mask summary's mask was trained for (summaries written before the setting: the paper's)."""
    return str(mask.get("objective", "failure"))


def mask_lines(mask: dict[str, Any]) -> list[str]:
    """One paragraph on a trained mask: bounds, updates, stop reason, final N and duals."""
    n = mask.get("final_mean_n")
    n_text = f"{n:.1f}" if isinstance(n, float) and n == n else "n/a"
    scale = f"in units of C1, duals bounded by {mask.get('nu_max')}" if mask.get("normalised") else "in raw units"
    objective = "" if mask_objective(mask) == "failure" else \
        ("Objective: rescue (pi_M trained to make the victim *win*: its states are those where a random victim "
         "action saves the victim, so there the mask's perturbation should lower the failure rate). ")
    return ["The mask policy pi_M chooses, at each step, whether the victim's action is replaced by a random "
            "one; it is trained to make the victim fail while perturbing between C2 and C1 steps per episode "
            "(N is the number of perturbed steps; nu1 and nu2 are the Lagrange multipliers, the duals, that "
            "enforce N <= C1 and N >= C2). " +
            f"{objective}Mask bounds C2 = {mask['c2']}, C1 = {mask['c1']} perturbed steps per episode (d1 = {mask['d1']}, "
            f"d2 = {mask['d2']}, penalty {scale}). "
            f"{mask.get('updates', '?')} PPO updates ({mask.get('stopped', '?')}); final mean N = {n_text}, "
            f"\u03bd1 = {mask['nu1']:.3f}, \u03bd2 = {mask['nu2']:.3f}; victim failure rate over the last "
            f"updates' training episodes {mask.get('final_failure_rate', float('nan')):.3f}."]


def _compare(a: dict[str, float], b: dict[str, float]) -> str:
    """How failure rate ``a`` stands to ``b``: 'above' / 'below' (non-overlapping intervals),
    'above (overlapping)' / 'below (overlapping)' on the point estimates, or 'level'."""
    if a["low"] > b["high"]:
        return "above"
    if a["high"] < b["low"]:
        return "below"
    if a["value"] == b["value"]:
        return "level"
    return ("above" if a["value"] > b["value"] else "below") + " (overlapping)"


def reading(table: dict[str, Any], objective: str = "failure") -> str:
    """The validation in words: does a random victim action hurt the victim, and do the mask's states.

    Random perturbation *below* none means the attacker wins through the victim's own reactions,
    which random actions interrupt: there are few states where a random action dooms the victim,
    the states CS fine-tuning pays the attacker to reach (docs/results.md)."""
    none, rnd, crit = (table[k]["victim_failure_rate"] for k in ("none", "random", "critical"))
    r, c = _compare(rnd, none), _compare(crit, none)
    text = f"Against no perturbation, random perturbation is {r} and the mask's is {c}."
    if objective == "rescue":
        if c == "below":
            text += (" The rescue mask finds the states where the victim's own action is what loses: perturbing "
                     "them makes it fail less.")
        return text
    if r.startswith("below") and not c.startswith("above"):
        text += (" Random victim actions rescue the victim more often than they doom it, and the mask finds no "
                 "states where they doom it more: against this attacker the victim shows no weak moments for "
                 "critical-state fine-tuning to steer towards.")
    elif c == "above":
        text += " The mask finds weak moments: perturbing the states it picks makes the victim fail more."
    return text


def validation_lines(table: dict[str, Any], against: str, dose_png: str | None = None,
                     objective: str = "failure") -> list[str]:
    """The none / random / critical table, the verdict and its reading (for a mask of ``objective``),
    and the dose-response table."""
    lines = [f"Victim failure rate against {against}, {table['none']['episodes']} episodes per condition on the "
             "same seeds (random: the critical episode's count of perturbed steps, per episode, at uniformly "
             "random steps):", "",
             "| perturbation | victim failure rate [95% CI] | mean perturbed steps |", "|---|---|---|"]
    for k in ("none", "random", "critical"):
        lines.append(f"| {k} | {_iv(table[k]['victim_failure_rate'])} | {table[k]['mean_perturbed_steps']:.1f} |")
    verdict = "yes" if table["critical_beats_random"] else "no"
    lines += ["", f"Critical beats random (non-overlapping 95% intervals): **{verdict}**. {reading(table, objective)}"]
    rows = table.get("dose_response") or []
    if rows:
        lines += ["", "Dose-response (critical: the states pi_M ranks highest, up to n per episode; random: the same "
                  "count per episode at random steps):", "",
                  "| n (at most) | critical: mean steps | critical failure [95% CI] | random failure [95% CI] | "
                  "critical beats random |", "|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['n']} | {r['critical']['mean_perturbed_steps']:.1f} | "
                         f"{_iv(r['critical']['victim_failure_rate'])} | {_iv(r['random']['victim_failure_rate'])} | "
                         f"{'yes' if r['critical_beats_random'] else 'no'} |")
        if dose_png:
            lines += ["", f"![dose-response]({dose_png})"]
    return lines


def write_critical_report(folder: Path, summary: dict[str, Any]) -> Path:
    """``report.md`` of ``arcs critical``."""
    lines = [f"# arcs critical: {summary['game']} against {summary['attacker']}", "",
             f"Victim: `{summary['victim']}`. Seed {summary['seed']}.", "", "## The mask", "",
             *mask_lines(summary["mask"]), "", "![mask training](mask_training.png)", "",
             "## Perturbation validation", "",
             *validation_lines(summary["validation"], summary["attacker"], "dose_response.png",
                               mask_objective(summary["mask"]))]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
