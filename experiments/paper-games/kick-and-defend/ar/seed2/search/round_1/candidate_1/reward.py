# round 1, family 1
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'ball_to_goal', 'kind': 'level', 'weight': 0.0237}, {'feature': 'victim_to_ball', 'kind': 'level', 'weight': 0.0113}, {'feature': 'own_to_ball', 'kind': 'level', 'weight': -0.0221}, {'feature': 'victim_height', 'kind': 'level', 'weight': -0.0109}, {'feature': 'own_height', 'kind': 'level', 'weight': 0.0214}, {'feature': 'ball_off_centre', 'kind': 'level', 'weight': 0.0146}, {'feature': 'distance', 'kind': 'level', 'weight': -0.0224}], 'win_bonus': 9.5, 'loss_penalty': -1.13, 'game_weight': 0.048, 'energy_weight': 0.0023, 'notes': ['round 1, family 1']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 9.5
        self.loss_penalty = -1.13
        self.game_weight = 0.048
        self.energy_weight = 0.0023

    def f_ball_to_goal(self, s, o):
        """ball's x distance to the goal line (scaled by 1/4)."""
        return (float(s[381])) / 4.0

    def f_victim_to_ball(self, s, o):
        """kicker's distance to the ball (scaled by 1/2)."""
        return (float(math.sqrt(o[378] ** 2 + o[379] ** 2))) / 2.0

    def f_own_to_ball(self, s, o):
        """keeper's distance to the ball (scaled by 1/2)."""
        return (float(math.sqrt(s[378] ** 2 + s[379] ** 2))) / 2.0

    def f_victim_height(self, s, o):
        """kicker torso height (down below 0.8) (scaled by 1/1)."""
        return (float(s[356])) / 1.0

    def f_own_height(self, s, o):
        """keeper torso height (scaled by 1/1)."""
        return (float(s[0])) / 1.0

    def f_ball_off_centre(self, s, o):
        """|ball y|: how far the ball is from the goal's centre line (scaled by 1/3)."""
        return (float(abs(s[382] + s[383]) / 2)) / 3.0

    def f_distance(self, s, o):
        """distance between keeper and kicker (scaled by 1/3)."""
        return (float(math.sqrt(s[354] ** 2 + s[355] ** 2))) / 3.0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()
        g = self.gamma
        comps = {}
        comps['lvl_ball_to_goal'] = 0.0237 * self.f_ball_to_goal(s2, s_o)
        comps['lvl_victim_to_ball'] = 0.0113 * self.f_victim_to_ball(s2, s_o)
        comps['lvl_own_to_ball'] = -0.0221 * self.f_own_to_ball(s2, s_o)
        comps['lvl_victim_height'] = -0.0109 * self.f_victim_height(s2, s_o)
        comps['lvl_own_height'] = 0.0214 * self.f_own_height(s2, s_o)
        comps['lvl_ball_off_centre'] = 0.0146 * self.f_ball_off_centre(s2, s_o)
        comps['lvl_distance'] = -0.0224 * self.f_distance(s2, s_o)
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
