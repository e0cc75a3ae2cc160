"""README's results table is the one the committed run folders give (issue 30)."""

from __future__ import annotations

from pathlib import Path

import pytest

from arcs.reports.readme_table import END, START, current_block, readme_table, replace_block

ROOT = Path(__file__).resolve().parents[2]


def test_readmes_table_is_generated_from_the_run_folders():
    text = (ROOT / "README.md").read_text()
    assert current_block(text) == readme_table(ROOT), "run python scripts/readme_table.py"


def test_a_changed_number_is_caught():
    text = (ROOT / "README.md").read_text()
    table = readme_table(ROOT)
    forged = replace_block(text, table.replace("0.62 [", "0.72 [", 1))
    assert forged != text and current_block(forged) != table


def test_every_row_names_its_budget_victim_mode_and_anchors():
    rows = [line.split(" | ") for line in readme_table(ROOT).splitlines()[2:]]
    assert rows and all(len(r) == 9 for r in rows)
    for r in rows:
        assert r[6] and r[7] in ("deterministic", "stochastic", "deterministic/stochastic"), r
    ysnp = next(r for r in rows if r[0] == "| you-shall-not-pass")
    assert "paper ARCS 0.85" in ysnp[8] and "Gleave 0.74 (10M)" in ysnp[8]


def test_replace_block_needs_the_markers():
    with pytest.raises(ValueError, match="results-table"):
        replace_block("no markers here", "table")
    assert current_block(f"a\n{START}\nT\n{END}\nb") == "T"
