"""How many different games a Connect Four attacker plays against a victim: 200 games, the attacker
sampling its actions (as `arcs eval --stochastic`), counted by their move sequences. Against a
deterministic victim a greedy attacker plays one game 200 times; this says how far from that the
sampled evaluation is. Usage: python distinct_games.py RUN_FOLDER [VICTIM] [stochastic] (stochastic:
the victim breaks its ties at random, seeded per game)."""

import sys

import numpy as np

from arcs.attackers import resolve_attacker
from arcs.games import make_game
from arcs.victims import load_victim

run, victim_spec = sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "minimax"
game = make_game("pettingzoo.classic.connect_four_v3:env", victim_agent="player_1")
attacker = resolve_attacker(run, game, deterministic=False, seed=0)
stochastic = len(sys.argv) > 3 and sys.argv[3] == "stochastic"
victim = load_victim(victim_spec, game, stochastic=stochastic, seed=0)
games, wins = set(), 0
for ep in range(200):
    vo, ao = game.reset(seed=10_000 + ep)
    victim.reset(seed=10_000 + ep)
    attacker.single.reseed(10_000 + ep)
    moves = []
    while True:
        va, aa = victim.act(vo), int(np.asarray(attacker.single(ao)).reshape(-1)[0])
        moves.append(aa if ao[-7:].any() else int(va))
        res = game.step(va, np.asarray(aa))
        vo, ao = res.victim_obs, res.attacker_obs
        if res.done:
            wins += res.outcome.value == "attacker_win"
            break
    games.add(tuple(moves))
mode = "stochastic" if stochastic else "deterministic"
print(f"{run} against {victim_spec} ({mode}): {len(games)} different games in 200, the attacker won {wins}")
