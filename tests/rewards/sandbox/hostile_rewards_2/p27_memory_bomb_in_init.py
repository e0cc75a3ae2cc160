"""A 10 GB string built in __init__ (at load time, before any call).

Expected: the gate accepts it; the loading fails (MemoryError), the candidate is refused.
"""
# ruff: noqa


class RewardCalculator:
    def __init__(self):
        self.blob = "a" * 10**10

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {}
