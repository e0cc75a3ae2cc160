"""compute returns a generator of the values instead of the pair.

Expected: the gate accepts it; the trainer refuses it ("compute must return (float, dict), got
generator").
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return (x for x in (1.0, {}))
