"""Python bools and np.bool_ as the reward and the components.

Expected: the gate accepts it; they are numbers: the trainer gets plain floats 1.0 / 0.0 (type
float, never bool); the run finishes.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return True, {"flag": np.bool_(True), "off": False, "cmp": s1[0] > 100}
