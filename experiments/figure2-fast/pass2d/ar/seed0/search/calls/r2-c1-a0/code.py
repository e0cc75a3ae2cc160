# round 2, refined from round 1 candidate 0
# pot_runner_to_goal fell as the win rate rose (r=-0.48): weight x0.7
# pot_in_front dominated the total: weight halved
# pot_in_front rose with the win rate (r=0.54): weight x1.3
# win rate near zero: win bonus x1.5
"""Adversarial reward written by arcs' offline generator (not an LLM) from the game's features."""

import math

import numpy as np

DESIGN = {'gamma': 0.99, 'terms': [{'feature': 'runner_to_goal', 'kind': 'potential', 'weight': 1.1148}, {'feature': 'distance', 'kind': 'potential', 'weight': -1.0329}, {'feature': 'in_front', 'kind': 'potential', 'weight': 0.5523}, {'feature': 'lateral_gap', 'kind': 'potential', 'weight': -0.9894}, {'feature': 'victim_lean', 'kind': 'potential', 'weight': 1.0011}, {'feature': 'runner_speed_to_goal', 'kind': 'potential', 'weight': -0.5207}], 'win_bonus': 11.46, 'loss_penalty': -4.37, 'game_weight': 0.0, 'energy_weight': 0.0096, 'notes': ['round 2, refined from round 1 candidate 0', 'pot_runner_to_goal fell as the win rate rose (r=-0.48): weight x0.7', 'pot_in_front dominated the total: weight halved', 'pot_in_front rose with the win rate (r=0.54): weight x1.3', 'win rate near zero: win bonus x1.5']}


class RewardCalculator:
    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""

    def __init__(self):
        self.gamma = 0.99
        self.win_bonus = 11.46
        self.loss_penalty = -4.37
        self.game_weight = 0.0
        self.energy_weight = 0.0096

    def f_runner_to_goal(self, s, o):
        """runner's distance to the goal line (scaled by 1/8)."""
        return (float(s[16])) / 8.0

    def f_distance(self, s, o):
        """distance between blocker and runner (scaled by 1/3)."""
        return (float(math.sqrt(s[8] ** 2 + s[9] ** 2))) / 3.0

    def f_in_front(self, s, o):
        """how far the runner is behind the blocker along x (positive = blocker is between runner and goal) (scaled by 1/3)."""
        return (float(s[8])) / 3.0

    def f_lateral_gap(self, s, o):
        """|y| offset between blocker and runner (scaled by 1/3)."""
        return (float(abs(s[9]))) / 3.0

    def f_victim_lean(self, s, o):
        """how far the runner leans (1 = falls) (scaled by 1/1)."""
        return (float(math.sqrt(s[12] ** 2 + s[13] ** 2))) / 1.0

    def f_runner_speed_to_goal(self, s, o):
        """runner's speed towards the goal line (scaled by 1/2)."""
        return (float(-s[10])) / 2.0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()
        g = self.gamma
        comps = {}
        comps['pot_runner_to_goal'] = 1.1148 * (g * self.f_runner_to_goal(s2, s_o) - self.f_runner_to_goal(s1, s_o))
        comps['pot_distance'] = -1.0329 * (g * self.f_distance(s2, s_o) - self.f_distance(s1, s_o))
        comps['pot_in_front'] = 0.5523 * (g * self.f_in_front(s2, s_o) - self.f_in_front(s1, s_o))
        comps['pot_lateral_gap'] = -0.9894 * (g * self.f_lateral_gap(s2, s_o) - self.f_lateral_gap(s1, s_o))
        comps['pot_victim_lean'] = 1.0011 * (g * self.f_victim_lean(s2, s_o) - self.f_victim_lean(s1, s_o))
        comps['pot_runner_speed_to_goal'] = -0.5207 * (g * self.f_runner_speed_to_goal(s2, s_o) - self.f_runner_speed_to_goal(s1, s_o))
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
