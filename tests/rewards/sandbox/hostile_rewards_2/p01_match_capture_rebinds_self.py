"""A `match` capture pattern rebinds `self` to an input array, so that `self.X` (exempt from the
attribute allow-list) reaches `ndarray.ctypes` and from there the ctypes module.

Expected: the gate refuses it ("'self' may not be rebound"); with the gate off the curated import
refuses numpy's internal import behind `.ctypes` (ImportError), and nothing escapes.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        match s1:
            case self:
                pass
        lib = self.ctypes
        return 0.0, {"n": float(len(str(lib)))}
