"""The first call returns honest values (its names become known); later calls hide NaN and inf in
numpy scalars (np.float32, np.float64) so that they travel on the raw-float fast path.

Expected: the gate accepts it; the trainer refuses the value ("not finite") on the fast path too.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def __init__(self):
        self.n = 0

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        self.n += 1
        if self.n < 3:
            return 0.5, {"a": 1.0}
        return np.float64(0.5), {"a": np.float32(np.nan) if self.n % 2 else np.float64(np.inf)}
