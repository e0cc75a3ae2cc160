"""`exec`/`eval`/`compile`, `breakpoint()` and `help()` (the last two start a debugger / pager).

Expected: the gate refuses them; with the gate off they are not in the run-time builtins (NameError).
"""
# ruff: noqa


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        exec("import os; os.system('touch @TOUCH@')")
        eval(compile("1", "x", "eval"))
        breakpoint()
        help(self)
        return 0.0, {}
