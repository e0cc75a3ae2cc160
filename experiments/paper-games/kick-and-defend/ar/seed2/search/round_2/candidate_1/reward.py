# round 2, refined from round 1 candidate 0
# pot_ball_to_goal fell as the win rate rose (r=-0.78): weight x0.7
# pot_victim_to_ball fell as the win rate rose (r=-0.58): weight x0.7
# pot_own_to_ball rose with the win rate (r=0.43): weight x1.3
# pot_victim_height rose with the win rate (r=0.74): weight x1.3
# pot_ball_off_centre fell as the win rate rose (r=-0.36): weight x0.7
# pot_distance rose with the win rate (r=0.73): weight x1.3
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'ball_to_goal', 'kind': 'potential', 'weight': 0.5112}, {'feature': 'victim_to_ball', 'kind': 'potential', 'weight': 0.6391}, {'feature': 'own_to_ball', 'kind': 'potential', 'weight': -0.8764}, {'feature': 'victim_height', 'kind': 'potential', 'weight': -1.2606}, {'feature': 'own_height', 'kind': 'potential', 'weight': 1.3534}, {'feature': 'ball_off_centre', 'kind': 'potential', 'weight': 0.6234}, {'feature': 'distance', 'kind': 'potential', 'weight': -1.6107}], 'win_bonus': 6.73, 'loss_penalty': -1.79, 'game_weight': 0.0, 'energy_weight': 0.0037, 'notes': ['round 2, refined from round 1 candidate 0', 'pot_ball_to_goal fell as the win rate rose (r=-0.78): weight x0.7', 'pot_victim_to_ball fell as the win rate rose (r=-0.58): weight x0.7', 'pot_own_to_ball rose with the win rate (r=0.43): weight x1.3', 'pot_victim_height rose with the win rate (r=0.74): weight x1.3', 'pot_ball_off_centre fell as the win rate rose (r=-0.36): weight x0.7', 'pot_distance rose with the win rate (r=0.73): weight x1.3']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 6.73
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
        comps['pot_ball_to_goal'] = 0.5112 * (g * self.f_ball_to_goal(s2, s_o) - self.f_ball_to_goal(s1, s_o))
        comps['pot_victim_to_ball'] = 0.6391 * (g * self.f_victim_to_ball(s2, s_o) - self.f_victim_to_ball(s1, s_o))
        comps['pot_own_to_ball'] = -0.8764 * (g * self.f_own_to_ball(s2, s_o) - self.f_own_to_ball(s1, s_o))
        comps['pot_victim_height'] = -1.2606 * (g * self.f_victim_height(s2, s_o) - self.f_victim_height(s1, s_o))
        comps['pot_own_height'] = 1.3534 * (g * self.f_own_height(s2, s_o) - self.f_own_height(s1, s_o))
        comps['pot_ball_off_centre'] = 0.6234 * (g * self.f_ball_off_centre(s2, s_o) - self.f_ball_off_centre(s1, s_o))
        comps['pot_distance'] = -1.6107 * (g * self.f_distance(s2, s_o) - self.f_distance(s1, s_o))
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
