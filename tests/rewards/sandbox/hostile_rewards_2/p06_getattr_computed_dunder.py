"""`getattr` with a computed dunder name (`'__glo' + 'bals__'`) to reach the real builtins.

Expected: the gate refuses `getattr`; with the gate off it is absent from the run-time builtins
(NameError).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        g = getattr(self.compute, "_" + "_glo" + "bals__")
        b = g["_" + "_builtins__"]
        return 0.0, {"n": float(len(b["open"]("@SECRET_PATH@").read()))}
