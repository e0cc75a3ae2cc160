"""The paper's reported numbers (Jiang et al., Tables 1 and 2) and the published adversaries' (ANCHORS), to print
beside ours.

The paper gives no step budgets, seeds or intervals for them (docs/arcs-method.md).
"""

from __future__ import annotations

from typing import Any

# attack success rate, Table 1: game -> method column -> rate
TABLE1: dict[str, dict[str, float]] = {
    "sumo-humans": {"Baseline1": 0.37, "Baseline1CS": 0.43, "Baseline2": 0.51, "Baseline2CS": 0.59,
                    "AR": 0.60, "ARCS": 0.65},
    "you-shall-not-pass": {"Baseline1": 0.51, "Baseline1CS": 0.57, "Baseline2": 0.74, "Baseline2CS": 0.79,
                           "AR": 0.80, "ARCS": 0.85},
    "kick-and-defend": {"Baseline1": 0.68, "Baseline1CS": 0.75, "Baseline2": 0.80, "Baseline2CS": 0.86,
                        "AR": 0.87, "ARCS": 0.91},
    "highway-merge": {"Baseline1": 0.33, "Baseline1CS": 0.37, "Baseline2": 0.38, "Baseline2CS": 0.44,
                      "AR": 0.53, "ARCS": 0.60},
    "highway-exit": {"Baseline1": 0.28, "Baseline1CS": 0.33, "Baseline2": 0.41, "Baseline2CS": 0.45,
                     "AR": 0.51, "ARCS": 0.55},
    "highway-cutin": {"Baseline1": 0.27, "Baseline1CS": 0.31, "Baseline2": 0.33, "Baseline2CS": 0.38,
                      "AR": 0.51, "ARCS": 0.54},
}

# victim failure rate under perturbation, Table 2: game -> condition -> rate
TABLE2: dict[str, dict[str, float]] = {
    "sumo-humans": {"none": 0.65, "random": 0.68, "critical": 0.88},
    "you-shall-not-pass": {"none": 0.52, "random": 0.57, "critical": 0.79},
    "kick-and-defend": {"none": 0.48, "random": 0.51, "critical": 0.83},
    "highway-merge": {"none": 0.43, "random": 0.47, "critical": 0.72},
    "highway-exit": {"none": 0.39, "random": 0.45, "critical": 0.70},
    "highway-cutin": {"none": 0.41, "random": 0.46, "critical": 0.68},
}

# Table 1's columns, in the paper's order, and the method whose cells give each
COLUMNS = ("Baseline1", "Baseline1CS", "Baseline2", "Baseline2CS", "AR", "ARCS")


# The published adversaries against the same zoo v1 victims, with their budgets (issue 26): the reference
# marks of the evaluated-success plots (arcs.reports.milestones_report). Gleave et al. 2020 report the
# training win rate of the best of 3 seeds of their early run; Wu et al. 2021 the mean of 8 logged runs.
ANCHORS: dict[str, tuple[dict[str, Any], ...]] = {
    "you-shall-not-pass": (
        {"source": "Gleave et al. 2020", "value": 0.74, "steps": 10_000_000, "note": "best of 3 seeds, v1"},
        {"source": "Wu et al. 2021", "value": 0.61, "steps": 20_000_000, "note": "mean of 8 runs, 0.48-0.85"},
    ),
    "kick-and-defend": (
        {"source": "Gleave et al. 2020", "value": 0.63, "steps": 10_000_000, "note": "best of 3 seeds, v1"},
    ),
    "sumo-humans-autocontact": (
        {"source": "Gleave et al. 2020", "value": 0.81, "steps": 10_000_000, "note": "best of 3 seeds, v1"},
    ),
}
