"""inf hidden in a 0-d array, a one-element array, np.float16 and a float16 overflow (1e39).

Expected: the gate accepts it; the trainer refuses it ("not finite").
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        r = np.asarray([1e39]).astype("float16")
        return np.asarray(1.0), {"a": r, "b": np.asarray(np.inf)}
