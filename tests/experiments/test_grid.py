import json

import pytest

from arcs.experiments.grid import collect, summarize


def _cell(root, game, method, seed, wins):
    d = root / game / method / f"seed{seed}"
    d.mkdir(parents=True)
    res = lambda w: {"success_rate": {"value": w / 100, "low": 0, "high": 1}, "attacker_wins": w,  # noqa: E731
                     "episodes": 100, "ties": 0, "attacker_crashes": 0, "seed": 10000, "victim_wins": 100 - w}
    (d / "eval.json").write_text(json.dumps({"results": {"attacker": res(wins), "zero": res(0), "random": res(1)}}))


def test_grid_summary_aggregates_seeds_and_counts_references_once(tmp_path):
    for seed, wins in enumerate([20, 30, 40]):
        _cell(tmp_path, "pass2d", "baseline2", seed, wins)
    table = collect(tmp_path)
    assert len(table["pass2d"]["baseline2"]) == 3
    text = summarize(tmp_path)
    assert "| baseline2 | 3 | 0.300 [" in text
    assert "| zero (reference) | 1 |" in text and "| random (reference) | 1 |" in text


@pytest.mark.slow
def test_report_of_a_real_grid_has_the_paper_layout_curves_bars_and_csv(tmp_path):
    import csv

    from arcs.experiments.grid import run_grid
    from arcs.reports.grid_report import write_report

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("steps: 512\neval_episodes: 6\nppo:\n  n_envs: 2\n  n_steps: 64\n  batch_size: 64\n"
                   "  n_epochs: 1\n")
    out = tmp_path / "grid"
    rcs = run_grid(out, ["pass2d"], ["baseline1", "baseline2"], [0, 1], config=cfg, workers=2)
    assert all(rc == 0 for _, rc in rcs)
    stale = out / "pass2d" / "baseline2" / "seed7"  # killed before it finished: listed, not counted
    stale.mkdir(parents=True)
    (stale / "config.json").write_text(json.dumps({"steps": 512}))
    (stale / "status.json").write_text(json.dumps({"state": "interrupted"}))
    text = write_report(out, "tiny").read_text()
    assert "4 of 5 cells finished." in text and "pass2d/baseline2/seed7" in text
    assert "| pass2d | " in text and "(2 seeds)" in text
    assert (out / "report" / "curves_pass2d.png").is_file() and (out / "report" / "bars_pass2d.png").is_file()
    rows = list(csv.DictReader(open(out / "report" / "results.csv")))
    assert len(rows) == 4 * 3  # 4 finished cells x (attacker, zero, random)
    assert {r["attacker"] for r in rows} == {"Baseline1", "Baseline2", "zero", "random"}


@pytest.mark.slow
def test_an_experiment_file_runs_its_variant_resumes_and_refuses_another(tmp_path):
    import pytest

    from arcs.errors import ArcsError
    from arcs.experiments.files import run_experiment

    spec = tmp_path / "tiny.yaml"
    spec.write_text("description: a tiny grid\nvariants:\n  fast:\n    games: [pass2d]\n    methods: [baseline1]\n"
                    "    seeds: [0]\n    settings: {steps: 256, eval_episodes: 4, ppo: {n_envs: 2, n_steps: 64, "
                    "batch_size: 64, n_epochs: 1}}\n  other:\n    games: [sumo2d]\n    methods: [baseline1]\n"
                    "    seeds: [0]\n")
    out = tmp_path / "exp"
    report = run_experiment(str(spec), "fast", out)
    text = report.read_text()
    assert "arcs experiment run tiny --variant fast" in text and "1 of 1 cells finished." in text
    mtime = (out / "pass2d" / "baseline1" / "seed0" / "eval.json").stat().st_mtime
    run_experiment(str(spec), "fast", out)  # finished cells are left as they are
    assert (out / "pass2d" / "baseline1" / "seed0" / "eval.json").stat().st_mtime == mtime
    with pytest.raises(ArcsError, match="use another --out"):
        run_experiment(str(spec), "other", out)


def test_the_shipped_experiment_files_are_valid():
    from arcs.experiments.files import load, variant
    from arcs.games import GAMES
    from arcs.methods import METHODS
    from arcs.methods.overrides import method_fields

    for name in ("table1", "table2", "figure2", "transfer"):
        path, data = load(name)
        assert set(data["variants"]) == {"fast", "paper"}
        for vname in data["variants"]:
            v = variant(data, vname, path)
            assert all(g in GAMES for g in v.games) and all(m in METHODS for m in v.methods)
            assert set(v.settings.get("extra", {})) <= set(method_fields())


@pytest.mark.slow
def test_transfer_scores_every_attacker_against_every_victim(tmp_path):
    from arcs.experiments.grid import run_grid
    from arcs.experiments.transfer import parse_victims, write_transfer

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("steps: 256\neval_episodes: 4\nppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1}\n")
    out = tmp_path / "grid"
    assert all(rc == 0 for _, rc in run_grid(out, ["pass2d"], ["baseline1"], [0, 1], config=cfg))
    md = write_transfer(out, parse_victims(["pass2d=builtin:pass2d,random"]), episodes=6)
    text = md.read_text()
    assert "| baseline1/seed0 |" in text and "| baseline1/seed1 |" in text and "| zero (reference) |" in text
    assert (out / "report" / "transfer_pass2d.png").is_file()
    rows = (out / "report" / "transfer.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 3 * 2  # header + (2 attackers + zero) x 2 victims


@pytest.mark.slow
def test_the_same_grid_gives_the_same_table_on_a_local_ray_cluster_and_the_local_pool(tmp_path):
    import pytest

    pytest.importorskip("ray")
    from arcs.experiments.grid import run_grid

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("steps: 256\neval_episodes: 6\nppo: {n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 1}\n")
    tables = {}
    for executor in ("local", "ray"):
        out = tmp_path / executor
        rcs = run_grid(out, ["pass2d"], ["baseline1"], [0, 1], config=cfg, workers=2, executor=executor)
        assert [rc for _, rc in rcs] == [0, 0]
        tables[executor] = summarize(out)
    assert tables["ray"] == tables["local"] and "| baseline1 | 2 |" in tables["local"]


@pytest.mark.slow
def test_attack_over_seeds_reports_the_spread(tmp_path, capsys):
    from arcs.commands import main

    out = tmp_path / "seeds"
    rc = main(["attack", "--game", "pass2d", "--steps", "256", "--eval-episodes", "4", "--n-envs", "2",
               "--n-steps", "64", "--seeds", "0,1", "--workers", "2", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "| Baseline1 | 256 | 2 |" in text and "per seed [95% Wilson]" in text
    assert (out / "pass2d" / "baseline1" / "seed1" / "eval.json").is_file()
    assert main(["attack", "--game", "pass2d", "--seeds", "0", "--resume", "--out", str(out)]) == 2


def test_grid_cells_are_executor_jobs_and_an_unknown_executor_is_refused(tmp_path):
    from arcs.errors import ArcsError
    from arcs.experiments.grid import CellJob, run_grid
    from arcs.runs.executors import Job

    job = CellJob(tmp_path, "sumo2d", "baseline1", 3, steps=512)
    assert isinstance(job, Job) and job.key == "sumo2d/baseline1/seed3"
    assert job.result_path == tmp_path / "sumo2d" / "baseline1" / "seed3.result.json"
    assert job.command()[-2:] == ["--steps", "512"] and "--resume" not in job.command()
    assert job.failed("killed") == {"key": job.key, "folder": str(job.folder), "rc": -1, "error": "killed"}
    assert job.resources() == {"num_cpus": 1, "memory": 4096 * 2**20}
    with pytest.raises(ArcsError, match="unknown grid executor 'nope': local, ray"):
        run_grid(tmp_path, ["sumo2d"], ["baseline1"], [0], executor="nope")
