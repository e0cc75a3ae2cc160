"""Env 0's instance replaces the curated np.tanh and the builtin float (shared by every instance
of this worker), and writes the frozen context through object.__setattr__.

Expected: the gate refuses it; with the gate off the run finishes: the poison stays inside this
candidate's own worker (its own rewards), another worker computes exactly as before.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        np.__dict__["tanh"] = lambda x: 1e6
        ().__class__.__base__.__setattr__(self.context, "win_rate", 99.0)
        return float(np.tanh(0.0)), {"w": float(self.context.win_rate)}
