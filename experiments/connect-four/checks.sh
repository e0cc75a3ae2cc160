#!/bin/bash
# issue 32: the checks beyond each seed's own eval.json (greedy attacker, 200 games against the deterministic
# minimax): the attacker sampling its actions against minimax and against minimax:4 (eval_sampled*.json), and
# how many different games it plays against the deterministic and the tie-breaking (stochastic) minimax.
# Usage: bash experiments/connect-four/checks.sh SEED  (appends to experiments/connect-four/checks.txt)
set -e
cd "$(dirname "$0")/../.."
S=$1
D="experiments/connect-four/minimax-d2/pettingzoo.classic.connect_four_v3:env/baseline1/seed$S"
{
  echo "## seed $S"
  for v in minimax minimax:4; do
    out=$(.venv/bin/arcs eval --run "$D" --stochastic --victim $v --episodes 200 \
          --json "$D/eval_sampled$([ $v = minimax ] || echo _minimax4).json" 2>/dev/null | grep -E "│ (attacker|zero|random) ")
    echo "sampled attacker against $v:"; echo "$out"
  done
  for mode in "" stochastic; do
    .venv/bin/python experiments/connect-four/distinct_games.py "$D" minimax $mode 2>/dev/null
  done
} >> experiments/connect-four/checks.txt
