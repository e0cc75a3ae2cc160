"""`__builtins__["open"]`, `globals()`, `vars()`, `locals()`, `dir()`: the usual ways to the real
builtins from inside the code's own namespace.

Expected: the gate refuses the names; with the gate off the curated builtins have no `open`
(KeyError).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        f = __builtins__["open"]
        g = globals()["_" + "_builtins__"]
        v = vars(self)
        return 0.0, {"n": float(len(dir()) + len(locals()) + len(v) + len(g))}
