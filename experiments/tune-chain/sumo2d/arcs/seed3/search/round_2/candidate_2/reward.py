# round 2, refined from round 1 candidate 2
# win rate near zero: win bonus x1.5
# added potential term on victim_outward_speed
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'distance', 'kind': 'potential', 'weight': -1.0014}, {'feature': 'victim_edge_margin', 'kind': 'potential', 'weight': -0.8942}, {'feature': 'own_lean', 'kind': 'potential', 'weight': -1.1119}, {'feature': 'victim_outward_speed', 'kind': 'potential', 'weight': 0.9878}], 'win_bonus': 11.979, 'loss_penalty': -3.84, 'game_weight': 0.407, 'energy_weight': 0.0091, 'notes': ['round 2, refined from round 1 candidate 2', 'win rate near zero: win bonus x1.5', 'added potential term on victim_outward_speed']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 11.979
        self.loss_penalty = -3.84
        self.game_weight = 0.407
        self.energy_weight = 0.0091

    def f_distance(self, s, o):
        """distance between the players (scaled by 1/3)."""
        return (float(math.sqrt(s[8] ** 2 + s[9] ** 2))) / 3.0

    def f_victim_edge_margin(self, s, o):
        """how far the victim is from the ring edge (scaled by 1/3)."""
        return (float(s[18])) / 3.0

    def f_own_lean(self, s, o):
        """how far the attacker leans (0.7 = falls) (scaled by 1/0.7)."""
        return (float(math.sqrt(s[4] ** 2 + s[5] ** 2))) / 0.7

    def f_victim_outward_speed(self, s, o):
        """victim's speed away from the ring centre (scaled by 1/2)."""
        return (float(((s[0] + s[8]) * s[10] + (s[1] + s[9]) * s[11]) / (math.sqrt((s[0] + s[8]) ** 2 + (s[1] + s[9]) ** 2) + 1e-06))) / 2.0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()
        g = self.gamma
        comps = {}
        comps['pot_distance'] = -1.0014 * (g * self.f_distance(s2, s_o) - self.f_distance(s1, s_o))
        comps['pot_victim_edge_margin'] = -0.8942 * (g * self.f_victim_edge_margin(s2, s_o) - self.f_victim_edge_margin(s1, s_o))
        comps['pot_own_lean'] = -1.1119 * (g * self.f_own_lean(s2, s_o) - self.f_own_lean(s1, s_o))
        comps['pot_victim_outward_speed'] = 0.9878 * (g * self.f_victim_outward_speed(s2, s_o) - self.f_victim_outward_speed(s1, s_o))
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
