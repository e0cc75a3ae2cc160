"""A component name of a million characters (it would flood the logs and the evaluator's prompt).

Expected: the gate accepts it; the worker sends at most 65 characters of it and the trainer refuses
it ("component names must be identifiers").
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 1.0, {"a" * 1000000: 1.0}
