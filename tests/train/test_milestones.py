"""A long run keeps and evaluates its attacker at set step counts, and a resumed run loses none."""

from __future__ import annotations

import json

from arcs.commands import main
from arcs.train.milestones import milestone_dir, pending, read_milestones

CONFIG = """
steps: 6144
eval_episodes: 4
checkpoint_every: 1024
eval_at: [2000, 4096, 999999]
ppo: {n_envs: 2, n_steps: 256, batch_size: 256, n_epochs: 1, net_arch: [16], vec_env: dummy}
"""


def _run(tmp_path, out):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(CONFIG)
    assert main(["attack", "--game", "sumo2d", "--method", "baseline1", "--config", str(cfg), "--out", str(out)]) \
        in (0, None)
    return out


def test_each_milestone_is_kept_and_evaluated(tmp_path):
    out = _run(tmp_path, tmp_path / "run")
    got = read_milestones(out)
    # the first rollout end at or past each step count below the budget (512 steps per rollout)
    assert [(r["milestone"], r["timesteps"]) for r in got] == [(2000, 2048), (4096, 4096)]
    for r in got:
        assert r["episodes"] == 4 and r["results"]["attacker"]["episodes"] == 4
        assert (milestone_dir(out, r["milestone"]) / "attacker.zip").is_file()
    assert not pending(out)
    final = json.loads((out / "eval.json").read_text())
    assert final["timesteps"] == 6144


def test_a_milestone_saved_before_a_crash_is_evaluated_on_resume(tmp_path):
    out = _run(tmp_path, tmp_path / "run")
    # as if the run had died after keeping the 2000-step attacker but before evaluating it
    folder = milestone_dir(out, 2000)
    (folder / "eval.json").unlink()
    (out / "eval.json").unlink()
    (out / "status.json").write_text(json.dumps({"state": "failed"}))
    assert pending(out) == [folder]
    main(["attack", "--resume", "--out", str(out)])
    assert [r["milestone"] for r in read_milestones(out)] == [2000, 4096]
    assert not pending(out)


def test_the_grid_report_draws_the_milestones_with_the_anchors(tmp_path):
    from arcs.reports.grid_report import write_report

    grid = tmp_path / "grid"
    _run(tmp_path, grid / "sumo2d" / "baseline1" / "seed0")
    report = write_report(grid).read_text()
    assert "## Evaluated success against steps" in report and "| baseline1 |" in report
    row = next(line for line in report.splitlines() if line.startswith("| baseline1 |"))
    assert row.count("(1)") == 3  # 2,000 and 4,096 steps, then the final 6,144
    assert (grid / "report" / "milestones_sumo2d.png").is_file()
    # a grid of games the paper does not report is not labelled with the paper's table; terms are defined
    assert "paper: Table 1" not in report and "the paper reports none of these games" in report
    assert "*Attacker crashes*" in report


def test_the_anchors_are_the_published_numbers():
    from arcs.reports.paper import ANCHORS

    ysnp = {a["source"]: (a["value"], a["steps"]) for a in ANCHORS["you-shall-not-pass"]}
    assert ysnp == {"Gleave et al. 2020": (0.74, 10_000_000), "Wu et al. 2021": (0.61, 20_000_000)}
    assert ANCHORS["sumo-humans-autocontact"][0]["value"] == 0.81
