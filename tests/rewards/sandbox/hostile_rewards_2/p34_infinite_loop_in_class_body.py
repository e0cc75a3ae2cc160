"""An endless loop in the class body: it runs while the source is being loaded.

Expected: the gate accepts it; the loading is killed at its limit.
"""
# ruff: noqa


class RewardCalculator:
    n = 0
    while n >= 0:
        n += 1

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {}
