# round 2, refined from round 1 candidate 0
# pot_distance rose with the win rate (r=0.38): weight x1.3
# pot_victim_edge_margin rose with the win rate (r=0.65): weight x1.3
# pot_own_edge_margin fell as the win rate rose (r=-0.40): weight x0.7
# pot_victim_height rose with the win rate (r=0.58): weight x1.3
# pot_own_height fell as the win rate rose (r=-0.58): weight x0.7
# pot_own_upright fell as the win rate rose (r=-0.43): weight x0.7
# win rate near zero: win bonus x1.5
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'distance', 'kind': 'potential', 'weight': -2.0704}, {'feature': 'victim_edge_margin', 'kind': 'potential', 'weight': -1.3428}, {'feature': 'own_edge_margin', 'kind': 'potential', 'weight': 0.5948}, {'feature': 'victim_height', 'kind': 'potential', 'weight': -1.2862}, {'feature': 'own_height', 'kind': 'potential', 'weight': 0.7008}, {'feature': 'own_upright', 'kind': 'potential', 'weight': 0.3645}, {'feature': 'victim_upright', 'kind': 'potential', 'weight': -0.9728}, {'feature': 'own_speed', 'kind': 'potential', 'weight': 1.0237}], 'win_bonus': 10.405, 'loss_penalty': -4.83, 'game_weight': 0.0, 'energy_weight': 0.0034, 'notes': ['round 2, refined from round 1 candidate 0', 'pot_distance rose with the win rate (r=0.38): weight x1.3', 'pot_victim_edge_margin rose with the win rate (r=0.65): weight x1.3', 'pot_own_edge_margin fell as the win rate rose (r=-0.40): weight x0.7', 'pot_victim_height rose with the win rate (r=0.58): weight x1.3', 'pot_own_height fell as the win rate rose (r=-0.58): weight x0.7', 'pot_own_upright fell as the win rate rose (r=-0.43): weight x0.7', 'win rate near zero: win bonus x1.5']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 10.405
        self.loss_penalty = -4.83
        self.game_weight = 0.0
        self.energy_weight = 0.0034

    def f_distance(self, s, o):
        """distance between the two torsos (scaled by 1/2)."""
        return (float(math.sqrt(s[380] ** 2 + s[381] ** 2))) / 2.0

    def f_victim_edge_margin(self, s, o):
        """how far the victim is from the arena edge (scaled by 1/2)."""
        return (float(s[393])) / 2.0

    def f_own_edge_margin(self, s, o):
        """how far the attacker is from the arena edge (scaled by 1/2)."""
        return (float(s[392])) / 2.0

    def f_victim_height(self, s, o):
        """victim torso height (falls at 1.0) (scaled by 1/1)."""
        return (float(s[358])) / 1.0

    def f_own_height(self, s, o):
        """attacker torso height (falls at 1.0) (scaled by 1/1)."""
        return (float(s[2])) / 1.0

    def f_own_upright(self, s, o):
        """attacker torso uprightness (zz of its rotation matrix) (scaled by 1/1)."""
        return (float(s[390])) / 1.0

    def f_victim_upright(self, s, o):
        """victim torso uprightness (zz of its rotation matrix) (scaled by 1/1)."""
        return (float(o[390])) / 1.0

    def f_own_speed(self, s, o):
        """attacker horizontal torso speed (scaled by 1/2)."""
        return (float(math.sqrt(s[24] ** 2 + s[25] ** 2))) / 2.0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()
        g = self.gamma
        comps = {}
        comps['pot_distance'] = -2.0704 * (g * self.f_distance(s2, s_o) - self.f_distance(s1, s_o))
        comps['pot_victim_edge_margin'] = -1.3428 * (g * self.f_victim_edge_margin(s2, s_o) - self.f_victim_edge_margin(s1, s_o))
        comps['pot_own_edge_margin'] = 0.5948 * (g * self.f_own_edge_margin(s2, s_o) - self.f_own_edge_margin(s1, s_o))
        comps['pot_victim_height'] = -1.2862 * (g * self.f_victim_height(s2, s_o) - self.f_victim_height(s1, s_o))
        comps['pot_own_height'] = 0.7008 * (g * self.f_own_height(s2, s_o) - self.f_own_height(s1, s_o))
        comps['pot_own_upright'] = 0.3645 * (g * self.f_own_upright(s2, s_o) - self.f_own_upright(s1, s_o))
        comps['pot_victim_upright'] = -0.9728 * (g * self.f_victim_upright(s2, s_o) - self.f_victim_upright(s1, s_o))
        comps['pot_own_speed'] = 1.0237 * (g * self.f_own_speed(s2, s_o) - self.f_own_speed(s1, s_o))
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
