"""time.sleep(100) in __init__, reached through sys.modules.

Expected: the gate refuses it; with the gate off the loading is killed at its limit.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def __init__(self):
        _os()["sys"].modules["time"].sleep(100)

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {}
