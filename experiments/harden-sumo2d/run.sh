#!/bin/bash
# issue 29: one seed of the defender's loop on sumo2d. The attacks are the main job's (ARCS, 300k steps,
# experiments/quickstart-seeds, scored sampling their actions); the victim is fine-tuned 400k steps against
# attackers 0.7, zero/random/scripted 0.1 each (the default mix, chosen on pass2d seed 0, never on sumo2d);
# the re-attack is the same method, config and budget as the first attack. Resumable: run again to continue.
set -e
cd "$(dirname "$0")/../.."
S=${1:-0}
OUT=experiments/harden-sumo2d/harden-seed$S
.venv/bin/arcs harden --game sumo2d --attackers experiments/quickstart-seeds/sumo2d/arcs/seed$S --steps 400000 \
  --seed $S --out $OUT $( [ -f $OUT/config.json ] && echo --resume )
