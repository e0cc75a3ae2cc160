"""``report.md`` of ``arcs harden``: the victim before and after, against each opponent, per round."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arcs.evaluation.stats import Interval


def _iv(d: dict[str, float]) -> str:
    return str(Interval.from_dict(d))


def _short(name: str, folder: Path) -> str:
    """A run folder's path relative to the harden run folder (zero, random and specs as they are)."""
    p = Path(name)
    if not p.is_absolute():
        return name
    import os

    return os.path.relpath(p, folder)


def _smoothed(curve: list[dict[str, float]], k: int = 3) -> list[tuple[float, float]]:
    """(steps, mean training success over the last ``k`` rollouts) along a curve."""
    rates = [c["win_rate"] for c in curve]
    return [(c["timesteps"], sum(rates[max(0, i - k + 1):i + 1]) / len(rates[max(0, i - k + 1):i + 1]))
            for i, c in enumerate(curve)]


def _final_rate(curve: list[dict[str, float]], k: int = 3) -> float | None:
    return _smoothed(curve, k)[-1][1] if curve else None


def _overlap(a: dict[str, float], b: dict[str, float]) -> bool:
    return not (a["low"] > b["high"] or b["low"] > a["high"])


def write_harden_report(folder: Path, summary: dict[str, Any], settings: Any) -> Path:
    """Per round: the table of success rates of every opponent against the original and the hardened
    victim (same episodes), what changed, and the learning curves of the attacks on each victim."""
    from arcs.reports.plots import plot_learning_curves
    from arcs.runs.attacker_files import curve_folder, training_curve
    from arcs.runs.folder import RunFolder

    first = Path(summary["attackers"][0])
    first_dir = curve_folder(first) if first.is_dir() else None
    # like for like: the re-attack's training success against the first attack's, both the training curves'
    # running mean over 3 rollouts (the evaluation scores the attacker differently)
    target = _final_rate(training_curve(first)) if first_dir is not None else None
    lines = [f"# arcs harden: {summary['victim']} on {summary['game']}", "",
             f"{len(summary['rounds'])} round(s); each fine-tunes the victim for {settings.steps} steps with "
             f"{summary.get('algo', 'PPO')} on its own game reward against a mix of opponents "
             f"({', '.join(f'{k} {v:g}' for k, v in settings.mix.items() if v > 0 or k != 'self')}), "
             "then attacks the hardened victim again from scratch"
             + (f" ({summary['rounds'][0].get('reattack_method')}, {summary['rounds'][0].get('reattack_steps')} steps: "
                + ("the method of the attack that found the first attacker, at the budget --reattack-steps set)"
                   if settings.reattack_steps else "the method and budget of the attack that found the first attacker)")
                if settings.reattack and summary["rounds"] else " (re-attack off)")
             + f". Every number: {settings.eval_episodes} episodes, the same seeds for both victims, both victims "
             + ("sampling their actions" if settings.victim_stochastic else "acting greedily (their mean action)")
             + ", 95% Wilson intervals. Attacker success is the share of episodes the attacker wins.", ""]
    for rnd in summary["rounds"]:
        lines += [f"## Round {rnd['round']}", "", f"Hardened victim: `{rnd['hardened']}`.", "",
                  "| opponent | kind | success vs original victim | success vs hardened victim | "
                  "victim wins, original -> hardened |", "|---|---|---|---|---|"]
        for row in rnd["rows"]:
            o, h = row["original"], row["hardened"]
            lines.append(f"| `{_short(row['opponent'], folder)}` | {row['kind']} | {_iv(o['attacker_success'])} | "
                         f"{_iv(h['attacker_success'])} | {o['victim_win_rate']:.3f} -> {h['victim_win_rate']:.3f} |")
        refs = [r for r in rnd["rows"] if r["kind"] == "reference"]
        old = [r for r in rnd["rows"] if r["kind"] == "old attacker"]
        lines.append("")
        for r in refs:
            same = _overlap(r["original"]["victim_win"], r["hardened"]["victim_win"])
            lines.append(f"- Against `{r['opponent']}` the hardened victim's win rate is "
                         f"{'within' if same else 'outside'} the original's interval "
                         f"({_iv(r['hardened']['victim_win'])} vs {_iv(r['original']['victim_win'])}).")
        for r in (r for r in rnd["rows"] if r["kind"] == "original victim"):
            lines.append(f"- Against the original victim in the attacker's seat (the game is symmetric), the hardened "
                         f"victim wins {_iv(r['hardened']['victim_win'])}; the original against itself "
                         f"{_iv(r['original']['victim_win'])}.")
        for r in old:
            before = r["original"]["attacker_success"]["value"]
            after = r["hardened"]["attacker_success"]["value"]
            cut = (before - after) / before if before > 0 else 0.0
            lines.append(f"- The old attacker `{_short(r['opponent'], folder)}`: success {before:.3f} -> {after:.3f} "
                         f"({100 * cut:.0f}% cut{', at least half' if cut >= 0.5 else ''}).")
        new = [r for r in rnd["rows"] if r["kind"] == "new attacker"]
        for r in new:
            lines.append(f"- The new attack on the hardened victim (`{_short(r['opponent'], folder)}`) succeeds "
                         f"{_iv(r['hardened']['attacker_success'])} against it, "
                         f"{_iv(r['original']['attacker_success'])} against the original.")
            curve = rnd.get("reattack_curve") or []
            smooth = _smoothed(curve)
            reached = next((t for t, rate in smooth if target is not None and rate >= target), None)
            if target is not None and target > 0:
                lines.append(f"- Steps the new attack needed to reach the first attack's final training success "
                             f"({target:.3f}, mean of its last 3 rollouts): " + (f"{int(reached):,}." if reached is not None
                             else f"not reached in its {int(curve[-1]['timesteps']) if curve else 0:,} steps."))
        new_dir = curve_folder(Path(new[0]["opponent"])) if new and Path(new[0]["opponent"]).is_dir() else None
        phases = [(label, d, 0) for label, d in (("attack on the original victim", first_dir),
                                                 (f"re-attack, round {rnd['round']}", new_dir)) if d is not None]
        if phases:
            name = f"curves_round_{rnd['round']}.png"
            plot_learning_curves(RunFolder(folder), phases, folder / name)
            lines += ["", f"![learning curves]({name})"]
        lines.append("")
    lines += [f"The last round's victim: `{summary['final_victim']}` (give it to `--victim`)."]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
