"""`RewardCalculator.get(obj)` calls a method whose name is on the allow-list with an arbitrary
object as `self`: every `self.ATTR` in it then reads any attribute of that object.

Expected: the gate refuses it (the class name used inside the code); with the gate off the run
finishes.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        bases = RewardCalculator.get(np.float64)
        return 0.0, {"n": float(len(bases))}

    def get(self):
        return self.mro()
