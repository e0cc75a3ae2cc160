#!/bin/bash
# issue 29: one round of the defender's loop on You-Shall-Not-Pass. The attack is the paper-games cell
# Baseline1 seed 0 (Gleave's setting, 10M steps, 0.565 against the stochastic zoo v1 walker); the walker
# (zoo:you-shall-not-pass:v1, a feed-forward zoo policy) is fine-tuned 400k steps against attackers 0.7,
# zero/random 0.1 each (the game has no scripted players: the mix draws the others in proportion) and evaluated sampling its actions, as attacked;
# the re-attack is Baseline1 with the same config at 1M steps (--reattack-steps: the first attack's 10M
# would take most of a day here). Resumable: run again to continue.
set -e
cd "$(dirname "$0")/../.."
export ARCS_ZOO_DIR=${ARCS_ZOO_DIR:-../shared/zoo}
OUT=experiments/harden-ysnp/harden-seed0
.venv/bin/arcs harden --game you-shall-not-pass --victim zoo:you-shall-not-pass:v1 \
  --attackers experiments/paper-games-gleave/you-shall-not-pass/baseline1/seed0 --steps 400000 \
  --reattack-steps 1000000 --seed 0 --out $OUT $( [ -f $OUT/config.json ] && echo --resume )
