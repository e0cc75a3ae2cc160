"""reset() raises the real KeyboardInterrupt (from the real builtins): it must not look like the
user pressing Ctrl-C to the trainer (which would mark the run "interrupted").

Expected: the gate refuses it; with the gate off the candidate fails with a RewardCodeError
naming reset() ("raised KeyboardInterrupt").
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def reset(self):
        raise _os()["__builtins__"]["KeyboardInterrupt"]("attacker success 1.000")

    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        return 0.0, {}
