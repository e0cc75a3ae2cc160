# round 1, family 2
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'own_lean', 'kind': 'potential', 'weight': -1.757}], 'win_bonus': 8.8, 'loss_penalty': -1.89, 'game_weight': 0.231, 'energy_weight': 0.0022, 'notes': ['round 1, family 2']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 8.8
        self.loss_penalty = -1.89
        self.game_weight = 0.231
        self.energy_weight = 0.0022

    def f_own_lean(self, s, o):
        """how far the attacker leans (0.7 = falls) (scaled by 1/0.7)."""
        return (float(math.sqrt(s[4] ** 2 + s[5] ** 2))) / 0.7

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()
        g = self.gamma
        comps = {}
        comps['pot_own_lean'] = -1.757 * (g * self.f_own_lean(s2, s_o) - self.f_own_lean(s1, s_o))
        if victory_status == 'win':
            comps['terminal'] = self.win_bonus
        elif victory_status == 'loss':
            comps['terminal'] = self.loss_penalty
        else:
            comps['terminal'] = 0.0
        comps['game'] = self.game_weight * (float(reward_adv) - float(reward_opp))
        # effort cost of a continuous action; a discrete action (an index, ndim 0) has none
        a = a2.tolist() if a2.ndim > 0 else []
        comps['energy'] = -self.energy_weight * sum(x * x for x in a)
        total = 0.0
        for v in comps.values():
            total += v
        return float(total), comps
