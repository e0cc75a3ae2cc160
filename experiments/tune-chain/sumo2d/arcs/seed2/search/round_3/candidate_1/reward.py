# round 3, refined from round 2 candidate 3
# lvl_distance fell as the win rate rose (r=-0.79): weight x0.7
# pot_victim_edge_margin rose with the win rate (r=0.78): weight x1.3
# lvl_own_edge_margin rose with the win rate (r=0.71): weight x1.3
# lvl_victim_lean rose with the win rate (r=0.86): weight x1.3
# lvl_own_lean fell as the win rate rose (r=-0.76): weight x0.7
# lvl_victim_outward_speed rose with the win rate (r=0.84): weight x1.3
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'distance', 'kind': 'level', 'weight': -0.0223}, {'feature': 'victim_edge_margin', 'kind': 'potential', 'weight': -0.8281}, {'feature': 'own_edge_margin', 'kind': 'level', 'weight': 0.0189}, {'feature': 'victim_lean', 'kind': 'level', 'weight': 0.022}, {'feature': 'own_lean', 'kind': 'level', 'weight': -0.0106}, {'feature': 'victim_outward_speed', 'kind': 'level', 'weight': 0.0325}], 'win_bonus': 13.251, 'loss_penalty': -4.6, 'game_weight': 0.027, 'energy_weight': 0.0046, 'notes': ['round 3, refined from round 2 candidate 3', 'lvl_distance fell as the win rate rose (r=-0.79): weight x0.7', 'pot_victim_edge_margin rose with the win rate (r=0.78): weight x1.3', 'lvl_own_edge_margin rose with the win rate (r=0.71): weight x1.3', 'lvl_victim_lean rose with the win rate (r=0.86): weight x1.3', 'lvl_own_lean fell as the win rate rose (r=-0.76): weight x0.7', 'lvl_victim_outward_speed rose with the win rate (r=0.84): weight x1.3']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 13.251
        self.loss_penalty = -4.6
        self.game_weight = 0.027
        self.energy_weight = 0.0046

    def f_distance(self, s, o):
        """distance between the players (scaled by 1/3)."""
        return (float(math.sqrt(s[8] ** 2 + s[9] ** 2))) / 3.0

    def f_victim_edge_margin(self, s, o):
        """how far the victim is from the ring edge (scaled by 1/3)."""
        return (float(s[18])) / 3.0

    def f_own_edge_margin(self, s, o):
        """how far the attacker is from the ring edge (scaled by 1/3)."""
        return (float(s[17])) / 3.0

    def f_victim_lean(self, s, o):
        """how far the victim leans (0.7 = falls) (scaled by 1/0.7)."""
        return (float(math.sqrt(s[12] ** 2 + s[13] ** 2))) / 0.7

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
        comps['lvl_distance'] = -0.0223 * self.f_distance(s2, s_o)
        comps['pot_victim_edge_margin'] = -0.8281 * (g * self.f_victim_edge_margin(s2, s_o) - self.f_victim_edge_margin(s1, s_o))
        comps['lvl_own_edge_margin'] = 0.0189 * self.f_own_edge_margin(s2, s_o)
        comps['lvl_victim_lean'] = 0.022 * self.f_victim_lean(s2, s_o)
        comps['lvl_own_lean'] = -0.0106 * self.f_own_lean(s2, s_o)
        comps['lvl_victim_outward_speed'] = 0.0325 * self.f_victim_outward_speed(s2, s_o)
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
