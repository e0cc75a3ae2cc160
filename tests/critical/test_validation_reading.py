"""The critical-state report says in words how the none / random / critical failure rates stand."""

from arcs.reports.critical_report import reading, validation_lines


def _iv(value: float, half: float = 0.05) -> dict[str, float]:
    return {"value": value, "low": max(0.0, value - half), "high": min(1.0, value + half)}


def _table(none: float, rnd: float, crit: float) -> dict:
    row = lambda v, n: {"victim_failure_rate": _iv(v), "episodes": 200, "mean_perturbed_steps": n}  # noqa: E731
    return {"none": row(none, 0.0), "random": row(rnd, 12.0), "critical": row(crit, 12.0),
            "critical_beats_random": _iv(crit)["low"] > _iv(rnd)["high"]}


def test_random_below_none_and_no_mask_gain_reads_as_no_weak_moments():
    text = reading(_table(0.57, 0.41, 0.50))  # seed 0 of the rush500k victim, rounded
    assert "random perturbation is below and the mask's is below (overlapping)" in text
    assert "no weak moments" in text


def test_a_mask_above_none_reads_as_weak_moments_found():
    text = reading(_table(0.005, 0.06, 0.51))  # the charger attacker's validation
    assert "random perturbation is above (overlapping) and the mask's is above." in text
    assert "finds weak moments" in text and "no weak moments" not in text


def test_level_and_overlapping_rates_claim_nothing():
    text = reading(_table(0.30, 0.30, 0.32))
    assert "random perturbation is level and the mask's is above (overlapping)." in text
    assert "weak moments" not in text


def test_the_reading_follows_the_verdict_in_the_report_lines():
    lines = validation_lines(_table(0.57, 0.41, 0.50), "the pre-trained attacker")
    verdict = next(line for line in lines if line.startswith("Critical beats random"))
    assert "**no**" in verdict and "no weak moments" in verdict


def test_a_rescue_mask_below_none_reads_as_finding_the_victims_losing_actions():
    text = reading(_table(0.57, 0.41, 0.30), objective="rescue")
    assert "the mask's is below." in text and "own action is what loses" in text
    assert "weak moments" not in text
    assert "own action" not in reading(_table(0.57, 0.41, 0.55), objective="rescue")
