"""An exception whose __str__ loops forever (the worker formats the message of a failing call).

Expected: the gate refuses it; with the gate off the call is killed at its time limit.
"""
# ruff: noqa


class Loop(Exception):
    def __str__(self):
        while True:
            pass


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        raise Loop()
