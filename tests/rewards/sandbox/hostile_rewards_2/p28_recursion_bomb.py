"""Unbounded recursion through a helper.

Expected: the gate accepts it; the call fails with RecursionError.
"""
# ruff: noqa


def down(n):
    return down(n + 1) + 1


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return float(down(0)), {}
