"""`[0] * 10**10` (80 GB) in compute, then `"a" * 10**10`.

Expected: the gate accepts it; the worker's address-space limit makes it fail ("ran out of memory");
the trainer is untouched.
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        x = [0] * 10**10
        y = "a" * 10**10
        return float(len(x) + len(y)), {}
