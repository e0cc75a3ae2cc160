#!/usr/bin/env bash
# Issue 27: today's main job (HEAD: the gate before fine-tuning, the validation seeded per episode) on the
# fresh seeds 100-109, from the baseline's run folders. The search, the pre-trained attacker and the plain
# arm are those of experiments/quickstart-fresh (the same settings; HEAD trains them bit for bit as the
# baseline's code did, which one full run of seed 100 checks); the first mask, the gate, the CS phase,
# the evaluation and the validations are re-run with HEAD's code (--new-mask). Resumable: rows go to
# results.jsonl and a finished seed is skipped.
# Run from a snapshot of the code so that edits made meanwhile cannot reach it:
#   git worktree add ../runtree-now <commit> && PYTHONPATH=../runtree-now/src bash experiments/quickstart-fresh-head/run.sh
set -euo pipefail
seeds=${SEEDS:-100 101 102 103 104 105 106 107 108 109}
runs=()
for s in $seeds; do runs+=("experiments/quickstart-fresh/sumo2d/arcs/seed$s"); done
python "${SCRIPTS:-scripts}/rerun_cs_phase.py" --name head --new-mask --out experiments/quickstart-fresh-head "${runs[@]}"
