# round 1, family 0
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'ball_to_goal', 'kind': 'potential', 'weight': 0.743}, {'feature': 'victim_to_ball', 'kind': 'potential', 'weight': 1.084}, {'feature': 'own_to_ball', 'kind': 'potential', 'weight': -0.821}, {'feature': 'victim_height', 'kind': 'potential', 'weight': -0.741}, {'feature': 'own_height', 'kind': 'potential', 'weight': 1.357}, {'feature': 'ball_off_centre', 'kind': 'potential', 'weight': 0.998}, {'feature': 'distance', 'kind': 'potential', 'weight': -1.251}], 'win_bonus': 9.34, 'loss_penalty': -1.79, 'game_weight': 0.0, 'energy_weight': 0.0037, 'notes': ['round 1, family 0']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 9.34
        self.loss_penalty = -1.79
        self.game_weight = 0.0
        self.energy_weight = 0.0037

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
        comps['pot_ball_to_goal'] = 0.743 * (g * self.f_ball_to_goal(s2, s_o) - self.f_ball_to_goal(s1, s_o))
        comps['pot_victim_to_ball'] = 1.084 * (g * self.f_victim_to_ball(s2, s_o) - self.f_victim_to_ball(s1, s_o))
        comps['pot_own_to_ball'] = -0.821 * (g * self.f_own_to_ball(s2, s_o) - self.f_own_to_ball(s1, s_o))
        comps['pot_victim_height'] = -0.741 * (g * self.f_victim_height(s2, s_o) - self.f_victim_height(s1, s_o))
        comps['pot_own_height'] = 1.357 * (g * self.f_own_height(s2, s_o) - self.f_own_height(s1, s_o))
        comps['pot_ball_off_centre'] = 0.998 * (g * self.f_ball_off_centre(s2, s_o) - self.f_ball_off_centre(s1, s_o))
        comps['pot_distance'] = -1.251 * (g * self.f_distance(s2, s_o) - self.f_distance(s1, s_o))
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
