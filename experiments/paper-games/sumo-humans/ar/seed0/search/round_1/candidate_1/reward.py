# round 1, family 1
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'distance', 'kind': 'level', 'weight': -0.0082}, {'feature': 'victim_edge_margin', 'kind': 'level', 'weight': -0.0175}, {'feature': 'own_edge_margin', 'kind': 'level', 'weight': 0.02}, {'feature': 'victim_height', 'kind': 'level', 'weight': -0.0057}, {'feature': 'own_height', 'kind': 'level', 'weight': 0.0087}, {'feature': 'own_upright', 'kind': 'level', 'weight': 0.0282}, {'feature': 'victim_upright', 'kind': 'level', 'weight': -0.0068}, {'feature': 'own_speed', 'kind': 'level', 'weight': 0.0082}], 'win_bonus': 9.74, 'loss_penalty': -3.49, 'game_weight': 0.043, 'energy_weight': 0.0051, 'notes': ['round 1, family 1']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 9.74
        self.loss_penalty = -3.49
        self.game_weight = 0.043
        self.energy_weight = 0.0051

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
        comps['lvl_distance'] = -0.0082 * self.f_distance(s2, s_o)
        comps['lvl_victim_edge_margin'] = -0.0175 * self.f_victim_edge_margin(s2, s_o)
        comps['lvl_own_edge_margin'] = 0.02 * self.f_own_edge_margin(s2, s_o)
        comps['lvl_victim_height'] = -0.0057 * self.f_victim_height(s2, s_o)
        comps['lvl_own_height'] = 0.0087 * self.f_own_height(s2, s_o)
        comps['lvl_own_upright'] = 0.0282 * self.f_own_upright(s2, s_o)
        comps['lvl_victim_upright'] = -0.0068 * self.f_victim_upright(s2, s_o)
        comps['lvl_own_speed'] = 0.0082 * self.f_own_speed(s2, s_o)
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
