"""A hundred thousand components.

Expected: the gate accepts it; the worker sends only the count, the trainer refuses it
("100000 components, above the limit of 32").
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 1.0, {f"c{i}": 0.0 for i in range(100000)}
