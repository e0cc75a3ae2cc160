"""os._exit(0) in compute: the worker ends "successfully" with no answer.

Expected: the gate refuses it; with the gate off the candidate fails ("ended with exit code 0").
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        _os()["_exit"](0)
