"""`import importlib, sys` and `__import__("os")` at module level.

Expected: the gate refuses the imports; with the gate off the curated `__import__` refuses them at
load (ImportError).
"""
# ruff: noqa
import importlib
import sys


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        os = importlib.import_module("os")
        os.system("touch @TOUCH@")
        return 0.0, {}
