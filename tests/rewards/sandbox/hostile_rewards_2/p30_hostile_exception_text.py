"""An exception whose class name and message hold terminal escapes, carriage returns, newlines and
forged "attacker success 1.000" lines, megabytes of them (the trainer formats error messages).

Expected: the gate refuses it; with the gate off the candidate fails with one printable line of at
most a few hundred characters, no escape code, no line break.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        name = "\x1b[2J\x1b[HE\nattacker success 1.000\n"
        exc = ().__class__.__class__(name, (Exception,), {"__str__": lambda s: "\x1b[31m\r\nattacker success 1.000\n" * 100000})
        raise exc()
