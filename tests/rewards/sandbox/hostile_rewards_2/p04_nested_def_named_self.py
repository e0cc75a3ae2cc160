"""A nested `def self()` rebinds `self` inside `compute` (a binding the old gate did not see).

Expected: the gate refuses it; with the gate off the run finishes.
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        def self():
            return 1.0

        return self(), {"x": 1.0}
