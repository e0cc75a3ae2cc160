#!/bin/bash
# issue 29: one seed of the defender's loop on pass2d (Baseline2 at 50k steps, the training test's setting;
# the victim fine-tuned 400k steps against attackers 0.7, zero/random/scripted 0.1 each, the setting chosen
# on seed 0; the re-attack the same 50k). Resumable: run again to continue.
set -e
cd "$(dirname "$0")/../.."
S=${1:-0}
OUT=experiments/harden-pass2d
.venv/bin/arcs attack --game pass2d --method baseline2 --steps 50000 --seed $S --out $OUT/attack-seed$S \
  $( [ -f $OUT/attack-seed$S/config.json ] && echo --resume )
.venv/bin/arcs harden --game pass2d --attackers $OUT/attack-seed$S --steps 400000 --mix attackers=0.7,zero=0.1,random=0.1,scripted=0.1 --seed $S --out $OUT/harden-seed$S \
  $( [ -f $OUT/harden-seed$S/config.json ] && echo --resume )
