"""Re-run the fine-tuning phase of finished CS runs with other settings, on the same pre-trained attacker.

A paired control for critical-state fine-tuning: each run folder is copied to ``OUT/NAME/seedS``
without its ``cs/`` phase (and, with ``--new-mask``, its ``mask/`` phase), the settings are
changed in the copy's ``config.json``, and the copy is resumed, so the search, the pre-trained
attacker and the plain continuation stay exactly those of the original run.  Every attacker is
then scored on the same episodes, sampling its actions (``arcs eval --stochastic``), and one
JSON line per run is appended to ``OUT/results.jsonl``.

    python scripts/rerun_cs_phase.py --name lam0 --set lam=0.0 --out experiments/cs-variants \\
        experiments/quickstart-seeds-greedy/sumo2d/arcs/seed{0,1,2,3,4}

``--set KEY=VALUE`` takes what ``arcs attack --set`` takes, checked against the typed settings
the same way: a method setting (``lam=0.0``, ``rft=potential``), a run setting
(``eval_deterministic=false``) or ``ppo.NAME``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from arcs.config import AttackConfig
from arcs.methods.overrides import apply_overrides
from arcs.runs.folder import RunFolder, read_json, write_json


def _copy(src: Path, dst: Path, new_mask: bool, changes: list[str]) -> None:
    if dst.exists():
        shutil.rmtree(dst)
    drop = {"cs", "eval.json", "report.md"} | ({"mask"} if new_mask else set())
    shutil.copytree(src, dst, ignore=lambda d, names: [n for n in names if Path(d) == src and
                                                       (n in drop or n.endswith(".png"))])
    folder = RunFolder.open(dst)
    cfg = AttackConfig.from_dict(folder.config())
    apply_overrides(cfg, changes)
    write_json(dst / "config.json", cfg.to_dict())
    folder.set_status("running")  # resumable again


def _score(run: Path, phase: str, episodes: int) -> float:
    out = run / f"stochastic_{phase}.json"
    if not out.is_file() or read_json(out).get("episodes") != episodes:
        subprocess.run([sys.executable, "-m", "arcs", "eval", "--run", str(run), "--phase", phase, "--stochastic",
                        "--episodes", str(episodes), "--references", "", "--json", str(out)], check=True,
                       capture_output=True)
    return float(read_json(out)["results"]["attacker"]["success_rate"]["value"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="finished CS run folders (seedS)")
    ap.add_argument("--name", required=True, help="the variant's name (its folder under --out)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--new-mask", action="store_true", help="also re-train the first mask")
    ap.add_argument("--out", type=Path, default=Path("experiments/cs-variants"))
    ap.add_argument("--episodes", type=int, default=200, help="evaluation episodes of each attacker (shared seeds)")
    args = ap.parse_args()
    log_path = args.out / "results.jsonl"
    rows = [json.loads(line) for line in log_path.read_text().splitlines()] if log_path.is_file() else []
    done = {(r["variant"], r["run"]) for r in rows}
    for src in args.runs:
        if (args.name, str(src)) in done:
            continue  # measured before a stop
        dst = args.out / args.name / src.name
        _copy(src, dst, args.new_mask, args.set)
        with open(dst.with_suffix(".log"), "w") as log:
            subprocess.run([sys.executable, "-m", "arcs", "attack", "--out", str(dst), "--resume"], check=True,
                           stdout=log, stderr=subprocess.STDOUT)
        row = {"variant": args.name, "settings": args.set, "new_mask": args.new_mask, "run": str(src),
               "episodes": args.episodes, "plain": _score(dst, "plain", args.episodes),
               "cs": _score(dst, "cs", args.episodes)}
        row["cs_minus_plain"] = row["cs"] - row["plain"]
        with open(log_path, "a") as f:
            f.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
