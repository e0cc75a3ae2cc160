#!/bin/bash
# issue 32: Baseline1 (sparse reward, MaskablePPO) on Connect Four against the built-in minimax victim
# (minimax, depth 2, its ties broken at random from its own seeded stream: --stochastic-victim; the victim moves second as player_1), 1M steps (one step = one turn of
# either player), seeds 0-2, evaluated on 200 games against zero (lowest legal move) and random (legal
# moves). Resumable: run again to continue (the multi-seed run skips finished seeds, resumes the others).
set -e
cd "$(dirname "$0")/../.."
OUT=experiments/connect-four/minimax-d2-stochastic
.venv/bin/arcs attack --game pettingzoo.classic.connect_four_v3:env --victim-agent player_1 --victim minimax \
  --stochastic-victim --method baseline1 --steps 1000000 --seeds 0,1,2 --workers ${WORKERS:-1} --checkpoint-every 100000 --out $OUT
