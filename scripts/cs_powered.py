"""Issue 28's powered comparison: each critical-state fine-tuning mode against plain training at equal
steps, on fresh seeds, every attacker scored on the same 1,000 episodes, with the paired t-interval.

For each seed a base run (``arcs attack --method arcs --reward FILE``: no search, the pre-trained
attacker trained ``--pre-steps`` on one fixed reward, so it is near its plateau) gives the shared
pre-trained attacker, the mask and the plain continuation; its own CS arm is the default mode
(``rft: potential``). Each other mode re-runs only the CS phase on a copy (``rerun_cs_phase.py``), so
every arm of a seed starts from the same attacker and compares with the same plain arm; ``lam0``
(fine-tuning with R_ft switched off) is the noise control. The gate is off in every arm
(``gate_margin: null``): the modes are what is measured. Resumable: run it again to continue; rows
go to ``OUT/results.jsonl`` and the table (``--table``) is computed from them.

    python scripts/cs_powered.py --out experiments/cs-powered/sumo2d --seeds 200-207
    python scripts/cs_powered.py --out experiments/cs-powered/sumo2d --table
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from rerun_cs_phase import _copy, _score  # noqa: E402

from arcs.evaluation.stats import mean_interval  # noqa: E402

# the modes (name -> arcs attack --set overrides of the CS phase); "potential" is the base run's own arm
VARIANTS: dict[str, list[str]] = {
    "potential": [],
    "lam0": ["lam=0.0"],
    "taken-lam0.3": ["rft=taken", "lam=0.3"],
    "taken-lam1": ["rft=taken", "lam=1.0"],
    "taken-lam3": ["rft=taken", "lam=3.0"],
    "resets": ["finetune_mode=resets"],
}
DEFAULT_REWARD = "experiments/quickstart-seeds/sumo2d/arcs/seed0/search/selected_reward.py"


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()] if path.is_file() else []


def _append(path: Path, row: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row), flush=True)


def _base(out: Path, seed: int, reward: str, pre_steps: int, config: str) -> Path:
    run = out / "base" / f"seed{seed}"
    if not (run / "eval.json").is_file():
        cmd = [sys.executable, "-m", "arcs", "attack", "--method", "arcs", "--game", "sumo2d", "--reward", reward,
               "--config", config, "--steps", str(pre_steps), "--seed", str(seed), "--set", "gate_margin=null",
               "--set", "validation_doses=false", "--out", str(run)]
        if (run / "config.json").is_file():
            cmd.append("--resume")
        run.parent.mkdir(parents=True, exist_ok=True)
        with open(run.with_suffix(".log"), "a") as log:
            subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT)
    return run


def run_seed(out: Path, seed: int, reward: str, pre_steps: int, config: str, episodes: int) -> None:
    log = out / "results.jsonl"
    done = {(r["variant"], r["seed"]) for r in _rows(log)}
    base = _base(out, seed, reward, pre_steps, config)
    pre = _score(base, "pre", episodes)
    plain = _score(base, "plain", episodes)  # the copies inherit this file: plain is scored once
    for name, sets in VARIANTS.items():
        if (name, seed) in done:
            continue
        if sets:
            run = out / name / f"seed{seed}"
            _copy(base, run, False, sets)
            with open(run.with_suffix(".log"), "w") as f:
                subprocess.run([sys.executable, "-m", "arcs", "attack", "--out", str(run), "--resume"], check=True,
                               stdout=f, stderr=subprocess.STDOUT)
        else:
            run = base
        cs = _score(run, "cs", episodes)
        _append(log, {"variant": name, "seed": seed, "settings": sets, "episodes": episodes, "pre": pre,
                      "plain": plain, "cs": cs, "cs_minus_plain": cs - plain, "run": str(run)})


def table(out: Path) -> str:
    """The paired comparison per mode: mean CS - plain with its 95% t-interval, and the plateau check."""
    rows = _rows(out / "results.jsonl")
    lines = ["| mode | seeds | plain | CS | CS - plain [95% t] |", "|---|---|---|---|---|"]
    for name in VARIANTS:
        got = [r for r in rows if r["variant"] == name]
        if not got:
            continue
        d = mean_interval([r["cs_minus_plain"] for r in got])
        plain = sum(r["plain"] for r in got) / len(got)
        cs = sum(r["cs"] for r in got) / len(got)
        lines.append(f"| {name} | {len(got)} | {plain:.3f} | {cs:.3f} | {d.value:+.3f} [{d.low:+.3f}, {d.high:+.3f}] |")
    base = {r["seed"]: r for r in rows if r["variant"] == "potential"}
    if base:
        gain = mean_interval([r["plain"] - r["pre"] for r in base.values()])
        lines.append("")
        lines.append(f"plain - pre-trained (the last 100k steps of plain training, the plateau check): "
                     f"{gain.value:+.3f} [{gain.low:+.3f}, {gain.high:+.3f}] over {len(base)} seeds")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("experiments/cs-powered/sumo2d"))
    ap.add_argument("--seeds", default="200-207", help="fresh seeds, e.g. 200-207 or 200,201")
    ap.add_argument("--reward", default=DEFAULT_REWARD, help="the fixed reward every base run trains on")
    ap.add_argument("--pre-steps", type=int, default=600_000, help="pre-training steps (near the plateau)")
    ap.add_argument("--config", default="configs/quickstart.yaml")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--table", action="store_true", help="print the table of what is measured and stop")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.table:
        for seed in _seeds(args.seeds):
            run_seed(args.out, seed, args.reward, args.pre_steps, args.config, args.episodes)
    print(table(args.out))


if __name__ == "__main__":
    main()
