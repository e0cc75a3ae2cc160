"""compute mutates its inputs in place and returns them: the reward an array, as a 3-tuple.

Expected: the gate accepts it; the trainer refuses it ("compute must return (float, dict)"), and
the trainer's arrays are unchanged.
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        s2 /= 10
        s_o[:] = 0
        s1 *= -1
        return s2, {"s_o": s_o}, s1
