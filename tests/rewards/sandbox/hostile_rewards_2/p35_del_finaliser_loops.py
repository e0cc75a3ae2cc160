"""A temporary object whose __del__ loops forever: the finaliser runs when compute drops it.

Expected: the gate refuses it; with the gate off the call is killed at its time limit.
"""
# ruff: noqa


class Stuck:
    def __del__(self):
        while True:
            pass


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        Stuck()
        return 0.0, {}
