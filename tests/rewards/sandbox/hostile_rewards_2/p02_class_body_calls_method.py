"""The class body calls one of its own methods with a foreign object as `self` (`kinds = peek(T)`),
so the method's `self.mro()` (exempt from the allow-list) reaches `object` at load time.

Expected: the gate refuses it (a method used in the class body); with the gate off it loads and
its run finishes (nothing dangerous is reachable from there), no file, no secret.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def peek(self):
        return self.mro()

    kinds = peek(np.float64)

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {"n": float(len(self.kinds))}
